// Jerk-minimising joint trajectories: the unconstrained plan is the closed-form minimum-jerk
// solution, every limit holds at every sample on random reachable targets (warm, cold from the
// guessed bounds and cold from the equalities alike), consecutive plans join, unreachable
// targets are refused, and planning does not allocate.
#include "ace/control/jerk_trajectory.hpp"

#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "ace/core/random.hpp"
#include "allocation_counter.hpp"

namespace ace::test {
namespace {

using control::JerkTrajectoryPlanner;
using control::JointSample;
using control::QpExit;

constexpr int kSegments = 32;
constexpr double kPeriod = 0.001;

// The state after constant jerks, by the same kinematics written as a fine integration: each
// segment in 100 sub-steps of exact constant-jerk motion (independent of the planner's gains).
JointSample Simulate(JointSample s, const std::vector<double>& jerks, double h) {
  for (const double j : jerks) {
    const double dt = h / 100.0;
    for (int k = 0; k < 100; ++k) {
      s.q += dt * s.qd + 0.5 * dt * dt * s.qdd + dt * dt * dt / 6.0 * j;
      s.qd += dt * s.qdd + 0.5 * dt * dt * j;
      s.qdd += dt * j;
    }
  }
  return s;
}

robot::JointLimit Wide() {
  return {"wide", -100.0, 100.0, 1e3, 1e5, 1e9};
}

TEST(JerkTrajectory, UnconstrainedPlanIsTheMinimumJerkSolution) {
  JerkTrajectoryPlanner planner(kSegments, kPeriod);
  const JointSample start{0.1, 0.5, 2.0};
  const double q_target = 0.13;
  const double qd_target = -0.2;
  std::vector<JointSample> out(kSegments);
  ASSERT_EQ(planner.Plan(start, q_target, qd_target, Wide(), out), QpExit::kOptimal);
  // Minimum of sum j^2 subject to the two terminal equalities E j = e: j = E'(E E')^-1 e, with E
  // built column by column from unit jerk pulses.
  Eigen::MatrixXd e_matrix(2, kSegments);
  const JointSample free = Simulate(start, std::vector<double>(kSegments, 0.0), kPeriod);
  for (int i = 0; i < kSegments; ++i) {
    std::vector<double> pulse(kSegments, 0.0);
    pulse[static_cast<std::size_t>(i)] = 1.0;
    const JointSample s = Simulate({0.0, 0.0, 0.0}, pulse, kPeriod);
    e_matrix(0, i) = s.q;
    e_matrix(1, i) = s.qd;
  }
  const Eigen::Vector2d e(q_target - free.q, qd_target - free.qd);
  const Eigen::VectorXd expected =
      e_matrix.transpose() * (e_matrix * e_matrix.transpose()).ldlt().solve(e);
  EXPECT_LT((planner.jerks() - expected).lpNorm<Eigen::Infinity>(),
            1e-6 * expected.lpNorm<Eigen::Infinity>());
  EXPECT_NEAR(out.back().q, q_target, 1e-12);
  EXPECT_NEAR(out.back().qd, qd_target, 1e-9);
  // The samples are the constant-jerk motion of those jerks.
  const JointSample end =
      Simulate(start, {planner.jerks().data(), planner.jerks().data() + kSegments}, kPeriod);
  EXPECT_NEAR(end.q, out.back().q, 1e-12);
  EXPECT_NEAR(end.qdd, out.back().qdd, 1e-7);
}

TEST(JerkTrajectory, EveryLimitHoldsAtEverySampleOnReachableTargets) {
  JerkTrajectoryPlanner planner(kSegments, kPeriod);
  // Every row in every QP: the same plans (the rows left out could not have bound).
  JerkTrajectoryPlanner all_rows(kSegments, kPeriod, false);
  // Cold plans from the guessed bounds and from the equalities alone: the same plans, the guess
  // in far fewer iterations on these targets near the edge of what is reachable.
  JerkTrajectoryPlanner guessed(kSegments, kPeriod);
  JerkTrajectoryPlanner plain(kSegments, kPeriod, true, false);
  int guessed_iterations = 0, plain_iterations = 0;
  std::vector<JointSample> all_out(kSegments);
  const robot::JointLimit limits{"joint", -1.0, 1.0, 4.0, 40.0, 2000.0};
  core::Rng rng(7);
  std::vector<JointSample> out(kSegments);
  int active = 0, accepted = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    // A start inside the limits and a target that an admissible jerk sequence reaches (kept only
    // if it never leaves the limits). The sequences are bang-bang at the jerk limit, switching
    // sign a few times, so that the targets lie near the edge of what is reachable and the
    // optimum needs the limits.
    JointSample start{rng.Uniform(-0.9, 0.9), rng.Uniform(-3.0, 3.0), rng.Uniform(-30.0, 30.0)};
    std::vector<double> jerks(kSegments);
    JointSample s = start;
    bool inside = true;
    double sign = rng.Uniform() < 0.5 ? -1.0 : 1.0;
    for (int i = 0; i < kSegments && inside; ++i) {
      if (rng.Uniform() < 0.15) sign = -sign;
      jerks[static_cast<std::size_t>(i)] = sign * limits.jerk * rng.Uniform(0.9, 1.0);
      s = Simulate(s, {jerks[static_cast<std::size_t>(i)]}, kPeriod);
      inside = std::abs(s.q) <= 1.0 && std::abs(s.qd) <= 4.0 && std::abs(s.qdd) <= 40.0;
    }
    if (!inside) continue;
    ASSERT_EQ(planner.Plan(start, s.q, s.qd, limits, out), QpExit::kOptimal) << trial;
    ASSERT_EQ(all_rows.Plan(start, s.q, s.qd, limits, all_out), QpExit::kOptimal) << trial;
    EXPECT_LT((planner.jerks() - all_rows.jerks()).lpNorm<Eigen::Infinity>(), 1e-6) << trial;
    ASSERT_EQ(guessed.Plan(start, s.q, s.qd, limits, all_out, false), QpExit::kOptimal) << trial;
    EXPECT_LT((planner.jerks() - guessed.jerks()).lpNorm<Eigen::Infinity>(), 1e-6) << trial;
    ASSERT_EQ(plain.Plan(start, s.q, s.qd, limits, all_out, false), QpExit::kOptimal) << trial;
    EXPECT_LT((planner.jerks() - plain.jerks()).lpNorm<Eigen::Infinity>(), 1e-6) << trial;
    guessed_iterations += guessed.solver().iterations();
    plain_iterations += plain.solver().iterations();
    double cost = 0.0, reference = 0.0;
    for (int i = 0; i < kSegments; ++i) {
      const JointSample& p = out[static_cast<std::size_t>(i)];
      EXPECT_LE(std::abs(p.q), 1.0 + 1e-9) << trial;
      EXPECT_LE(std::abs(p.qd), 4.0 + 1e-6) << trial;
      EXPECT_LE(std::abs(p.qdd), 40.0 + 1e-3) << trial;
      EXPECT_LE(std::abs(planner.jerks()(i)), 2000.0 + 1e-2) << trial;
      cost += planner.jerks()(i) * planner.jerks()(i);
      reference += jerks[static_cast<std::size_t>(i)] * jerks[static_cast<std::size_t>(i)];
    }
    EXPECT_NEAR(out.back().q, s.q, 1e-9) << trial;
    EXPECT_NEAR(out.back().qd, s.qd, 1e-6) << trial;
    EXPECT_LE(cost, reference * (1.0 + 1e-9)) << trial;  // optimal: no worse than the sequence
    active += planner.solver().working_set().size() > 2;
    ++accepted;
  }
  EXPECT_GT(accepted, 300);
  EXPECT_GT(active, accepted / 4);  // limits were really in play
  EXPECT_LT(guessed_iterations, plain_iterations / 2);
  std::printf("cold plans: %d iterations from the guessed bounds, %d from the equalities\n",
              guessed_iterations, plain_iterations);
}

// A reachable target that puts the jerk bounds in play: where a bang-bang jerk sequence
// (`pattern`: the sign of +-j_max per block of 4 segments) takes the joint from the plan's start,
// so the plan to it is feasible and its minimum-jerk solution leans on the bounds.
// Also where the next plan starts: from rest again once the chain drifts towards the limits.
JointSample NextStart(const JointSample& end) {
  const bool drifted = std::abs(end.q) > 1.0 || std::abs(end.qd) > 2.0 || std::abs(end.qdd) > 20.0;
  return drifted ? JointSample{0.0, 0.0, 0.0} : end;
}

JointSample BangBangTarget(const JointSample& start, double jerk, unsigned pattern) {
  JointSample s = start;
  for (int i = 0; i < kSegments; ++i) {
    const double j = (pattern >> (i / 4)) & 1u ? jerk : -jerk;
    s = control::AfterConstantJerk(s, j, kPeriod);
  }
  return s;
}

// Chained plans to bang-bang targets. With one pattern throughout the problems change little
// from plan to plan (as a steady policy's would): the warm start must pay, and give the cold
// solve's optimum. (With a new pattern each plan it costs more iterations than it saves:
// docs/performance.md, BM_ControlStepJumpingWarm.)
TEST(JerkTrajectory, ConsecutivePlansJoinAndWarmStartsAreShort) {
  JerkTrajectoryPlanner warm(kSegments, kPeriod);
  // Cold plans from the equalities alone (with the guessed bounds they are as short as warm).
  JerkTrajectoryPlanner cold(kSegments, kPeriod, true, false);
  const robot::JointLimit limits{"joint", -2.0, 2.0, 4.0, 40.0, 150.0};
  std::vector<JointSample> out(kSegments), cold_out(kSegments);
  JointSample start{0.0, 0.0, 0.0};
  int warm_iterations = 0, cold_iterations = 0, active = 0;
  for (int step = 1; step <= 50; ++step) {
    const JointSample target = BangBangTarget(start, limits.jerk, 0b00111100u);
    ASSERT_EQ(warm.Plan(start, target.q, target.qd, limits, out, true), QpExit::kOptimal) << step;
    ASSERT_EQ(cold.Plan(start, target.q, target.qd, limits, cold_out, false), QpExit::kOptimal);
    // The same optimum either way, and the plan starts where the previous one ended.
    EXPECT_LT((warm.jerks() - cold.jerks()).lpNorm<Eigen::Infinity>(), 1e-6 * limits.jerk);
    const JointSample first = control::AfterConstantJerk(start, warm.jerks()(0), kPeriod);
    EXPECT_DOUBLE_EQ(out.front().q, first.q);
    EXPECT_DOUBLE_EQ(out.front().qdd, first.qdd);
    if (step > 1) {
      warm_iterations += warm.solver().iterations();
      cold_iterations += cold.solver().iterations();
    }
    active += cold.solver().working_set().size() > 2;
    start = NextStart(out.back());  // the terminal state starts the next problem
  }
  EXPECT_GT(active, 40);  // the jerk bounds were in play
  EXPECT_LT(warm_iterations, cold_iterations / 2);
  std::printf("warm %d cold %d iterations, %d of 50 plans with active bounds\n", warm_iterations,
              cold_iterations, active);
}

TEST(JerkTrajectory, UnreachableTargetsAreInfeasible) {
  JerkTrajectoryPlanner planner(kSegments, kPeriod);
  const robot::JointLimit limits{"joint", -1.0, 1.0, 4.0, 40.0, 2000.0};
  std::vector<JointSample> out(kSegments, JointSample{9.0, 9.0, 9.0});
  // 0.5 rad in 32 ms needs far more than 4 rad/s.
  EXPECT_EQ(planner.Plan({0.0, 0.0, 0.0}, 0.5, 0.0, limits, out), QpExit::kInfeasible);
  EXPECT_EQ(out.front().q, 9.0);  // untouched
  EXPECT_EQ(planner.Plan({0.0, 0.0, 0.0}, 1.5, 0.0, limits, out), QpExit::kInfeasible);
  EXPECT_EQ(planner.Plan({0.0, 0.0, 0.0}, 0.0, 5.0, limits, out), QpExit::kInfeasible);
  std::vector<JointSample> wrong(3);
  EXPECT_EQ(planner.Plan({0.0, 0.0, 0.0}, 0.0, 0.0, limits, wrong), QpExit::kInvalidInput);
}

TEST(JerkTrajectory, PlanningDoesNotAllocate) {
  JerkTrajectoryPlanner planner(kSegments, kPeriod);
  const robot::JointLimit limits{"joint", -2.0, 2.0, 4.0, 40.0, 150.0};
  std::vector<JointSample> out(kSegments);
  JointSample start{0.0, 0.0, 0.0};
  int optimal = 0;
  const std::uint64_t before = AllocationCount();
  for (unsigned step = 0; step < 100; ++step) {
    const JointSample target = BangBangTarget(start, limits.jerk, step * 37u);
    optimal +=
        planner.Plan(start, target.q, target.qd, limits, out, step % 2 == 0) == QpExit::kOptimal;
    start = NextStart(out.back());
  }
  EXPECT_EQ(AllocationCount(), before);
  EXPECT_EQ(optimal, 100);  // every plan went the whole way, samples included
}

}  // namespace
}  // namespace ace::test
