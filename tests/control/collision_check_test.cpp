// The collision check of planned paths on the default robot: a path into the table is refused
// before it gets there, a path the check clears keeps the margin everywhere (dense sampling,
// independent of the certificate), far from everything one query suffices; and the step
// planner with the check accepts only plans whose setpoints and reset keep the margin.
#include "ace/control/collision_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "ace/control/step_planner.hpp"
#include "ace/core/config.hpp"
#include "ace/core/random.hpp"
#include "allocation_counter.hpp"
#include "control_test_support.hpp"
#include "test_scale.hpp"

namespace ace::test {
namespace {

using control::CollisionVerdict;
using control::JointSample;
using control::PathCollisionChecker;

const std::string kUrdf = std::string(ACE_SOURCE_DIR) + "/config/robot/ace.urdf";
const std::string kGeometry = std::string(ACE_SOURCE_DIR) + "/config/robot/collision.yaml";

// The default ready pose (config/default.yaml, sim.robot.ready).
const std::vector<double> kReady = {0.0, 0.4, -0.06, 0.0, 1.5708, 1.5708, 0.0, 3.0816};

std::vector<double> Lower() {
  std::vector<double> v;
  for (const auto& j : DefaultLimits().joints)
    v.push_back(j.position_min);
  return v;
}
std::vector<double> Upper() {
  std::vector<double> v;
  for (const auto& j : DefaultLimits().joints)
    v.push_back(j.position_max);
  return v;
}

// A straight joint-space path from a to b in `knots` knots; between knots the path stays within
// the step of each joint.
void StraightPath(const std::vector<double>& a, const std::vector<double>& b, int knots,
                  std::vector<double>& positions, std::vector<double>& excursions) {
  const std::size_t n = a.size();
  positions.assign(static_cast<std::size_t>(knots) * n, 0.0);
  excursions.assign(positions.size(), 0.0);
  for (int k = 0; k < knots; ++k) {
    const double s = static_cast<double>(k) / (knots - 1);
    for (std::size_t j = 0; j < n; ++j) {
      positions[static_cast<std::size_t>(k) * n + j] = a[j] + s * (b[j] - a[j]);
      excursions[static_cast<std::size_t>(k) * n + j] =
          k + 1 < knots ? std::abs(b[j] - a[j]) / (knots - 1) : 0.0;
    }
  }
}

// The smallest distance along the straight path, sampled 10 times per knot interval.
double DenseMinimum(const robot::CollisionModel& model, const std::vector<double>& a,
                    const std::vector<double>& b, int knots, int up_to_knot) {
  double lowest = 1e300;
  Eigen::VectorXd q(static_cast<Eigen::Index>(a.size()));
  const int samples = 10 * (knots - 1);
  for (int i = 0; i <= samples && i <= 10 * up_to_knot; ++i) {
    const double s = static_cast<double>(i) / samples;
    for (std::size_t j = 0; j < a.size(); ++j)
      q(static_cast<Eigen::Index>(j)) = a[j] + s * (b[j] - a[j]);
    lowest = std::min(lowest, model.MinimumDistance(q).distance);
  }
  return lowest;
}

TEST(PathCollisionCheck, PathIntoTheTableIsRefusedBeforeItGetsThere) {
  const robot::CollisionModel model(kUrdf, kGeometry);
  const PathCollisionChecker checker(model, Lower(), Upper(), 0.005);
  // Towards the pose of CollisionModelTest.RacketDrivenIntoTheTableTopIsPenetration.
  const std::vector<double> table = {0.0, 0.78, 0.0, 0.5, 1.3, 3.14159265358979 - 1.8, 0.0, 0.0};
  std::vector<double> positions, excursions;
  StraightPath(kReady, table, 100, positions, excursions);
  const control::CollisionCheckResult r = checker.Check(positions, excursions, 100);
  ASSERT_NE(r.verdict, CollisionVerdict::kClear);
  // Everything before the knot where it stopped keeps the margin.
  EXPECT_GT(DenseMinimum(model, kReady, table, 100, r.knot), 0.005);
  EXPECT_GT(r.queries, 1);
}

TEST(PathCollisionCheck, ClearedPathsKeepTheMarginEverywhere) {
  const robot::CollisionModel model(kUrdf, kGeometry);
  const double margin = 0.005;
  const PathCollisionChecker checker(model, Lower(), Upper(), margin);
  core::Rng rng(41);
  int clear = 0;
  int refused = 0;
  std::vector<double> positions, excursions;
  for (int trial = 0; trial < 40; ++trial) {
    // From the ready pose to a random pose around it.
    std::vector<double> b = kReady;
    for (std::size_t j = 0; j < b.size(); ++j) {
      const auto& l = DefaultLimits().joints[j];
      b[j] = std::clamp(b[j] + rng.Uniform(-0.8, 0.8), l.position_min, l.position_max);
    }
    StraightPath(kReady, b, 40, positions, excursions);
    const control::CollisionCheckResult r = checker.Check(positions, excursions, 40);
    if (r.verdict == CollisionVerdict::kClear) {
      EXPECT_GT(DenseMinimum(model, kReady, b, 40, 40), margin) << trial;
      ++clear;
    } else {
      ++refused;
    }
  }
  EXPECT_GT(clear, 10);
  EXPECT_GT(refused, 3);
}

TEST(PathCollisionCheck, OneQuerySufficesFarFromEverything) {
  const robot::CollisionModel model(kUrdf, kGeometry);
  const PathCollisionChecker checker(model, Lower(), Upper(), 0.005);
  std::vector<double> b = kReady;
  b[2] += 0.002;  // the shoulder a little
  std::vector<double> positions, excursions;
  StraightPath(kReady, b, 33, positions, excursions);
  const control::CollisionCheckResult r = checker.Check(positions, excursions, 33);
  EXPECT_EQ(r.verdict, CollisionVerdict::kClear);
  EXPECT_EQ(r.queries, 1);
}

// Pairs moved by at most two joints are certified from tables: the racket's shapes against the
// wrist_1 link (wrist_2, wrist_3) and the pedestal against the table, net and floor (the rails). At
// the ready pose the handle's end sits 20 mm below the wrist_1 capsule's end sphere, whose centre
// is on the wrist_2 axis, so turning wrist_2 by half a radian leaves that distance unchanged: one
// query, where the lever arm alone (0.215 m) would have certified 15 mm / 0.215 m = 0.07 rad per
// query. Turning it on to pi swings the handle into the capsule: refused, and everything before the
// knot where it stops keeps the margin.
TEST(PathCollisionCheck, TablesCertifyTheWristPairsAlongWrist2) {
  const robot::CollisionModel model(kUrdf, kGeometry);
  const double margin = 0.005;
  const PathCollisionChecker checker(model, Lower(), Upper(), margin);
  EXPECT_EQ(checker.tabled_pairs(), 5u);
  std::vector<double> turned = kReady;
  turned[6] = 0.5;
  std::vector<double> positions, excursions;
  StraightPath(kReady, turned, 100, positions, excursions);
  control::CollisionCheckResult r = checker.Check(positions, excursions, 100);
  EXPECT_EQ(r.verdict, CollisionVerdict::kClear);
  EXPECT_EQ(r.queries, 1);
  EXPECT_GT(DenseMinimum(model, kReady, turned, 100, 100), margin);

  turned[6] = 3.14159265358979;
  StraightPath(kReady, turned, 100, positions, excursions);
  r = checker.Check(positions, excursions, 100);
  ASSERT_NE(r.verdict, CollisionVerdict::kClear);
  EXPECT_GT(DenseMinimum(model, kReady, turned, 100, r.knot), margin);
  EXPECT_LT(DenseMinimum(model, kReady, turned, 100, 100), 0.0);  // it does collide
}

// Every table's bound at random configurations against the pair's exact distance: never above
// it, and within twice the cells' allowance (8 mm; tables that are clear everywhere use cells
// 4 or 16 times coarser) below it.
TEST(PathCollisionCheck, PairTablesBoundTheirPairsDistances) {
  const robot::CollisionModel model(kUrdf, kGeometry);
  const PathCollisionChecker checker(model, Lower(), Upper(), 0.005);
  const std::vector<double> lower = Lower(), upper = Upper();
  core::Rng rng(45);
  std::vector<double> exact(model.pair_count());
  Eigen::VectorXd q(static_cast<Eigen::Index>(lower.size()));
  int checked = 0;
  double worst_fine = 0.0;
  const int trials = 20000 / kSweepDivisor;
  for (int trial = 0; trial < trials; ++trial) {
    std::vector<double> v(lower.size());
    for (std::size_t j = 0; j < v.size(); ++j) {
      v[j] = rng.Uniform(lower[j], upper[j]);
      q(static_cast<Eigen::Index>(j)) = v[j];
    }
    model.PairDistances(q, exact);
    for (std::size_t p = 0; p < model.pair_count(); ++p) {
      const control::PathCollisionChecker::TableBound bound = checker.TableLowerBound(p, v);
      if (!bound.tabled) continue;
      ASSERT_LE(bound.lower, exact[p] + 1e-12) << "pair " << p << " trial " << trial;
      ASSERT_GE(bound.lower, exact[p] - 2.0 * bound.cell_slack - 1e-12) << "pair " << p;
      if (bound.cell_slack < 0.01) worst_fine = std::max(worst_fine, exact[p] - bound.lower);
      ++checked;
    }
  }
  EXPECT_EQ(checked, trials * 5);
  EXPECT_GT(worst_fine, 0.0005);  // the cells' allowance is really taken
}

// Chained plans from the ready pose with random actions: every accepted plan's setpoints and
// reset to the ready pose keep the margin at every 1 ms sample (checked densely, query by
// query); plans that would not are refused, and the run ends (the robot would reset).
TEST(StepPlannerCollision, AcceptedPlansAndTheirResetsKeepTheMargin) {
  const robot::CollisionModel model(kUrdf, kGeometry);
  const double margin = 0.005;
  control::StepPlanner planner(DefaultLimits(), 32, 0.001, model, margin);
  ASSERT_TRUE(planner.SetResetConfiguration(kReady));
  const int n = planner.joints();
  core::Rng rng(43);
  std::vector<JointSample> state(static_cast<std::size_t>(n));
  std::vector<double> action(static_cast<std::size_t>(2 * n));
  Eigen::VectorXd q(n);
  int accepted = 0;
  int refused = 0;
  for (int run = 0; run < 8 / (kSweepDivisor > 1 ? 4 : 1); ++run) {
    for (int j = 0; j < n; ++j)
      state[static_cast<std::size_t>(j)] = {kReady[static_cast<std::size_t>(j)], 0.0, 0.0};
    for (int step = 0; step < 40; ++step) {
      for (double& a : action)
        a = rng.Uniform(-1.0, 1.0);
      const control::StepStatus status = planner.Plan(state, action);
      if (status == control::StepStatus::kCollision) {
        ++refused;
        break;  // the robot would reset; start the next run
      }
      ASSERT_EQ(status, control::StepStatus::kOk);
      ++accepted;
      for (int k = 1; k <= 32; ++k) {
        for (int j = 0; j < n; ++j)
          q(j) = planner.setpoint(k, j).q;
        ASSERT_GT(model.MinimumDistance(q).distance, margin) << run << " step " << step;
      }
      const double reset_end = planner.reset().duration();
      for (double t = 0.001; t < reset_end + 0.001; t += 0.001) {
        for (int j = 0; j < n; ++j)
          q(j) = planner.reset().joint(static_cast<std::size_t>(j)).At(t).q;
        ASSERT_GT(model.MinimumDistance(q).distance, margin) << run << " reset at " << t;
      }
      for (int j = 0; j < n; ++j)
        state[static_cast<std::size_t>(j)] = planner.terminal()[static_cast<std::size_t>(j)];
    }
  }
  EXPECT_GT(accepted, kSweepDivisor > 1 ? 10 : 60);
  EXPECT_GT(refused, 0);
}

}  // namespace
}  // namespace ace::test

namespace ace::test {
namespace {

TEST(StepPlannerCollision, PlanWithTheCollisionCheckDoesNotAllocate) {
  const robot::CollisionModel model(kUrdf, kGeometry);
  control::StepPlanner planner(DefaultLimits(), 32, 0.001, model, 0.005);
  std::vector<JointSample> start;
  for (const double q : kReady)
    start.push_back({q, 0.0, 0.0});
  std::vector<double> action(16, 0.2);
  ASSERT_EQ(planner.Plan(start, action), control::StepStatus::kOk);  // warm-up
  const std::uint64_t before = AllocationCount();
  const control::StepStatus status = planner.Plan(start, action);
  EXPECT_EQ(AllocationCount(), before);
  EXPECT_EQ(status, control::StepStatus::kOk);
  EXPECT_GE(planner.collision_check().queries, 1);
}

}  // namespace
}  // namespace ace::test
