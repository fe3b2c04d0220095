// Reset trajectories: from rest they are the known time-optimal jerk-limited moves; from every
// state of the safe set S (1e5 seeded states and goals, states on S's boundary included) they
// stay within every limit at every 1 kHz sample, end at rest at the goal and last no longer
// than MaxResetDuration; sampling in one pass agrees with At(); starts outside S and goals
// outside the range are refused.
#include "ace/control/reset_trajectory.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "ace/core/random.hpp"
#include "control_test_support.hpp"
#include "test_scale.hpp"

namespace ace::test {
namespace {

using control::JointActionMapper;
using control::JointReset;
using control::JointSample;

constexpr double kPeriod = 0.001;

const robot::JointLimit& RailY() {
  return DefaultLimits().joints[0];
}

TEST(JointReset, FromRestIsTheTimeOptimalSCurve) {
  const robot::JointLimit& l = RailY();  // v 2.5, a 20, j 1000: a^2 / j = 0.4 < v
  JointReset reset;
  // Long enough to cruise: D / v + v / a + a / j.
  ASSERT_TRUE(reset.Plan({-0.7, 0.0, 0.0}, 0.7, l, kPeriod));
  EXPECT_NEAR(reset.duration(), 1.4 / 2.5 + 2.5 / 20.0 + 20.0 / 1000.0, 1e-12);
  EXPECT_EQ(reset.pieces().size(), 7u);
  // Short enough that neither a nor v is reached: 4 (D / (2 j))^(1/3).
  const double d = 1e-4;
  ASSERT_TRUE(reset.Plan({0.1, 0.0, 0.0}, 0.1 - d, l, kPeriod));
  EXPECT_NEAR(reset.duration(), 4.0 * std::cbrt(d / (2.0 * l.jerk)), 1e-9);
  EXPECT_EQ(reset.pieces().size(), 4u);
  EXPECT_NEAR(End(reset).q, 0.1 - d, 1e-12);
  // At the goal already: nothing to do.
  ASSERT_TRUE(reset.Plan({0.3, 0.0, 0.0}, 0.3, l, kPeriod));
  EXPECT_LT(reset.duration(), 1e-8);
  EXPECT_EQ(reset.At(0.5).q, 0.3);
}

// From full speed with the goal 18.75 mm beyond the least-time stop (0.18125 m = v^2 / (2a) +
// v a / (2j)): cruise the rest at v, then that stop. (Decelerating to some v_p < v first and
// again from there also stops at the goal, later: the search must not take that branch.)
TEST(JointReset, TakesTheFastestBranchFromAMovingStart) {
  const robot::JointLimit& l = RailY();
  JointReset reset;
  ASSERT_TRUE(reset.Plan({0.0, l.velocity, 0.0}, 0.2, l, kPeriod));
  EXPECT_NEAR(reset.duration(), 0.01875 / 2.5 + (2.5 / 20.0 + 20.0 / 1000.0), 1e-9);
  EXPECT_NEAR(End(reset).q, 0.2, 1e-12);
  // Short of the least-time stop from a lower speed behind the goal: the branch behind (v_p < 0)
  // is monotone too; the stop overshoots and comes back.
  ASSERT_TRUE(reset.Plan({0.0, 1.0, 0.0}, 0.0, l, kPeriod));
  EXPECT_NEAR(End(reset).q, 0.0, 1e-12);
  EXPECT_LT(reset.At(0.5 * reset.duration()).qd, 0.0);
}

TEST(JointReset, RefusesGoalsOutsideTheRangeAndStartsThatCannotStop) {
  const robot::JointLimit& l = RailY();
  JointReset reset;
  EXPECT_FALSE(reset.Plan({0.0, 0.0, 0.0}, l.position_max + 1e-3, l, kPeriod));
  EXPECT_FALSE(reset.Plan({0.0, 0.0, 0.0}, std::nan(""), l, kPeriod));
  // At the upper limit at full speed outwards: no admissible stop.
  EXPECT_FALSE(reset.Plan({l.position_max - 1e-3, l.velocity, 0.0}, 0.0, l, kPeriod));
  // A refused plan keeps the previous reset.
  ASSERT_TRUE(reset.Plan({0.0, 0.0, 0.0}, 0.5, l, kPeriod));
  EXPECT_FALSE(reset.Plan({l.position_max - 1e-3, l.velocity, 0.0}, 0.0, l, kPeriod));
  EXPECT_EQ(reset.goal(), 0.5);
}

TEST(JointReset, BrakesFirstFromStatesOfSWhoseLimitsHoldOnlyAtTheSamples) {
  const robot::JointLimit& l = RailY();
  const JointActionMapper mapper(l, 32, kPeriod);
  // At full speed, still accelerating: S admits it (its braking law is within the limits at
  // every sample) but any continuous stop first exceeds v by a^2 / (2 j) = 5e-6 m/s.
  const JointSample start{0.0, l.velocity, 0.1};
  ASSERT_TRUE(mapper.InSafeSet(start));
  JointReset reset;
  ASSERT_TRUE(reset.Plan(start, -0.5, l, kPeriod));
  EXPECT_GT(reset.pieces().size(), 7u);  // the least-excursion stop, then rest to rest
  std::vector<JointSample> samples(static_cast<std::size_t>(reset.duration() / kPeriod) + 2);
  reset.Sample(kPeriod, samples);
  for (const auto& s : samples)
    ASSERT_LE(std::abs(s.qd), l.velocity * (1.0 + 1e-12));
  EXPECT_NEAR(End(reset).q, -0.5, 1e-12);
  // Between the samples it is over by what the start makes inevitable, no more.
  EXPECT_NEAR(reset.At(0.1 / l.jerk).qd, l.velocity + 0.1 * 0.1 / (2.0 * l.jerk), 1e-12);
}

// The property test of deliverable 5 for every default joint.
TEST(JointReset, FromEverySafeStateWithinTheLimitsToRestAtTheGoal) {
  core::Rng rng(20261213);
  const int runs = 100000 / kSweepDivisor;
  std::vector<JointActionMapper> mappers;
  for (const auto& joint : DefaultLimits().joints)
    mappers.emplace_back(joint, 32, kPeriod);
  std::vector<JointSample> samples;
  JointReset reset;
  for (int run = 0; run < runs; ++run) {
    const JointActionMapper& mapper = mappers[static_cast<std::size_t>(run) % mappers.size()];
    const robot::JointLimit& l = mapper.limits();
    const JointSample start = RandomSafeState(mapper, rng, run % 2 == 1);
    const double goal = run % 10 == 0 ? (run % 20 == 0 ? l.position_min : l.position_max)
                                      : rng.Uniform(l.position_min, l.position_max);
    ASSERT_TRUE(reset.Plan(start, goal, l, kPeriod))
        << run << " " << l.name << " " << start.q << " " << start.qd << " " << start.qdd << " goal "
        << goal;
    ASSERT_LE(reset.duration(), control::MaxResetDuration(l)) << run;
    const JointSample end = End(reset);
    ASSERT_NEAR(end.q, goal, 1e-9) << run;
    ASSERT_NEAR(end.qd, 0.0, 1e-9 * l.velocity) << run;
    ASSERT_NEAR(end.qdd, 0.0, 1e-9 * l.acceleration) << run;
    samples.resize(static_cast<std::size_t>(std::ceil(reset.duration() / kPeriod)) + 1);
    reset.Sample(kPeriod, samples);
    const double range = l.position_max - l.position_min;
    JointSample previous = start;
    for (std::size_t k = 0; k < samples.size(); ++k) {
      const JointSample& s = samples[k];
      ASSERT_GE(s.q, l.position_min - 1e-6 * range) << run << " sample " << k;
      ASSERT_LE(s.q, l.position_max + 1e-6 * range) << run << " sample " << k;
      ASSERT_LE(std::abs(s.qd), l.velocity * (1 + 1e-6)) << run << " sample " << k;
      ASSERT_LE(std::abs(s.qdd), l.acceleration * (1 + 1e-6)) << run << " sample " << k;
      ASSERT_LE(std::abs(s.qdd - previous.qdd), l.jerk * kPeriod * (1 + 1e-9)) << run;
      previous = s;
    }
    if (run % 97 == 0) {  // one pass and random access agree
      for (std::size_t k = 0; k < samples.size(); ++k) {
        const JointSample s = reset.At(static_cast<double>(k + 1) * kPeriod);
        ASSERT_NEAR(s.q, samples[k].q, 1e-12) << run;
        ASSERT_NEAR(s.qd, samples[k].qd, 1e-12) << run;
      }
    }
  }
}

TEST(ResetTrajectory, EveryJointToItsGoalTheConfigurationAtTheLongest) {
  const robot::JointLimits& limits = DefaultLimits();
  control::ResetTrajectory reset(limits.size());
  std::vector<JointSample> start(limits.size());
  std::vector<double> goal(limits.size());
  for (std::size_t j = 0; j < limits.size(); ++j) {
    const auto& l = limits.joints[j];
    start[j] = {l.position_min + 0.25 * (l.position_max - l.position_min), 0.0, 0.0};
    goal[j] = l.position_max;
  }
  ASSERT_TRUE(reset.Plan(start, goal, limits, kPeriod));
  double longest = 0.0;
  for (std::size_t j = 0; j < limits.size(); ++j) {
    longest = std::max(longest, reset.joint(j).duration());
    EXPECT_NEAR(End(reset.joint(j)).q, goal[j], 1e-9);
  }
  EXPECT_EQ(reset.duration(), longest);
  goal.pop_back();
  EXPECT_FALSE(reset.Plan(start, goal, limits, kPeriod));
}

}  // namespace
}  // namespace ace::test
