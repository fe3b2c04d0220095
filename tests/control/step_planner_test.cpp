// The policy step for the default robot's eight joints: every mapped action gives a feasible QP
// and setpoints within every limit (1e5 seeded joint states and actions, states on the limits
// included), the mapper's inverse returns the action, plans chained step after step stay
// feasible, the reset from every plan comes to rest at the reset configuration within the
// limits, a refused plan keeps the previous plan and its reset, and planning does not allocate.
#include "ace/control/step_planner.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "ace/core/config.hpp"
#include "ace/core/random.hpp"
#include "allocation_counter.hpp"
#include "control_test_support.hpp"
#include "test_scale.hpp"

namespace ace::test {
namespace {

using control::JointActionMapper;
using control::JointSample;
using control::StepPlanner;
using control::StepStatus;

constexpr int kSegments = 32;
constexpr double kPeriod = 0.001;

StepPlanner& Planner() {
  static StepPlanner planner(DefaultLimits(), kSegments, kPeriod);
  return planner;
}

// The test's own limit check, independent of the planner's: positions to 1e-9 of the range,
// velocities and accelerations to 1e-7 of their limits, the jerk to what the QP guarantees
// (1e-12 in its scaled jerks h^3 j: 1e-3 per cubic second at 1 ms, 1.25e-6 of the smallest
// default jerk limit).
bool WithinLimits(const robot::JointLimit& l, const JointSample& s, const JointSample& previous) {
  const double range = l.position_max - l.position_min;
  return s.q >= l.position_min - 1e-9 * range && s.q <= l.position_max + 1e-9 * range &&
         std::abs(s.qd) <= l.velocity * (1 + 1e-7) &&
         std::abs(s.qdd) <= l.acceleration * (1 + 1e-7) &&
         std::abs(s.qdd - previous.qdd) <= (l.jerk + 2e-3) * kPeriod;
}

// A state of S: uniform over S (rejection), on S's boundary (bisection along the ray from the
// rest state at mid-range), or on the box's limits (at rest at an end of the range, or at full
// speed at mid-range).
JointSample RandomState(const JointActionMapper& mapper, core::Rng& rng) {
  const robot::JointLimit& l = mapper.limits();
  const double kind = rng.Uniform();
  if (kind < 0.1) return {rng.Bernoulli(0.5) ? l.position_min : l.position_max, 0.0, 0.0};
  if (kind < 0.2) {
    return {0.5 * (l.position_min + l.position_max), rng.Bernoulli(0.5) ? l.velocity : -l.velocity,
            0.0};
  }
  return RandomSafeState(mapper, rng, kind >= 0.6);
}

double RandomAction(core::Rng& rng) {
  const double u = rng.Uniform();
  if (u < 0.05) return -1.0;
  if (u < 0.10) return 1.0;
  return rng.Uniform(-1.0, 1.0);
}

TEST(StepPlanner, EveryMappedActionIsFeasibleOnOneHundredThousandJointStates) {
  StepPlanner& planner = Planner();
  const int n = planner.joints();
  ASSERT_EQ(n, 8);
  core::Rng rng(2026);
  std::vector<JointSample> start(static_cast<std::size_t>(n));
  std::vector<double> action(static_cast<std::size_t>(2 * n));
  int checked_inverses = 0;
  const int draws = 100000 / n / kSweepDivisor;
  for (int draw = 0; draw < draws; ++draw) {
    for (int j = 0; j < n; ++j)
      start[static_cast<std::size_t>(j)] = RandomState(planner.mapper(j), rng);
    for (double& a : action)
      a = RandomAction(rng);
    ASSERT_EQ(planner.Plan(start, action), StepStatus::kOk) << draw;
    for (int j = 0; j < n; ++j) {
      const JointActionMapper& mapper = planner.mapper(j);
      JointSample previous = start[static_cast<std::size_t>(j)];
      for (int k = 1; k <= kSegments; ++k) {
        ASSERT_TRUE(WithinLimits(mapper.limits(), planner.setpoint(k, j), previous))
            << draw << " joint " << j << " sample " << k;
        previous = planner.setpoint(k, j);
      }
      // The plan ends on the target, in S.
      const auto& target = planner.targets()[static_cast<std::size_t>(j)];
      ASSERT_NEAR(previous.q, target.q, 1e-10);
      ASSERT_NEAR(previous.qd, target.qd, 1e-7);
      ASSERT_TRUE(mapper.InSafeSet(previous, 1e-9)) << draw << " joint " << j;
      // The inverse returns the action: a_qd always, a_q where the slice at the target velocity
      // has a width (at a_qd = +-1 it may be a single point, which every a_q maps to).
      const JointSample& x = start[static_cast<std::size_t>(j)];
      double a_q = 0.0;
      double a_qd = 0.0;
      ASSERT_EQ(mapper.Inverse(x, target.q, target.qd, a_q, a_qd), control::MapStatus::kOk);
      EXPECT_NEAR(a_qd, action[static_cast<std::size_t>(j + n)], 1e-9);
      control::FeasibleRegion region;
      mapper.Region(x, region);
      const control::Interval slice = region.Slice(target.qd);
      const auto& l = mapper.limits();
      if (slice.hi - slice.lo > 1e-6 * (l.position_max - l.position_min)) {
        EXPECT_NEAR(a_q, action[static_cast<std::size_t>(j)], 1e-9);
        ++checked_inverses;
      }
    }
  }
  EXPECT_GT(checked_inverses, 85000 / kSweepDivisor);
}

// Plans chained as the controller runs them (each from the previous plan's terminal state) with
// random actions, half of them pushing every joint at its limits: every step is feasible, and
// the reset from each plan comes to rest at the reset configuration within the limits.
TEST(StepPlanner, ChainedPlansStayFeasibleAndEveryPlanCanReset) {
  StepPlanner& planner = Planner();
  const int n = planner.joints();
  core::Rng rng(31);
  std::vector<JointSample> state(static_cast<std::size_t>(n));
  std::vector<double> action(static_cast<std::size_t>(2 * n));
  std::vector<JointSample> reset;
  for (int run = 0; run < 40 / kSweepDivisor; ++run) {
    for (int j = 0; j < n; ++j) {
      const auto& l = planner.mapper(j).limits();
      state[static_cast<std::size_t>(j)] = {0.5 * (l.position_min + l.position_max), 0.0, 0.0};
    }
    const bool extreme = run % 2 == 0;
    for (int step = 0; step < 100; ++step) {
      for (double& a : action)
        a = extreme ? (rng.Bernoulli(0.5) ? 1.0 : -1.0) : RandomAction(rng);
      ASSERT_EQ(planner.Plan(state, action), StepStatus::kOk) << run << " step " << step;
      for (int j = 0; j < n; ++j) {
        JointSample previous = state[static_cast<std::size_t>(j)];
        for (int k = 1; k <= kSegments; ++k) {
          ASSERT_TRUE(WithinLimits(planner.mapper(j).limits(), planner.setpoint(k, j), previous));
          previous = planner.setpoint(k, j);
        }
        state[static_cast<std::size_t>(j)] = previous;
      }
      if (step % 10 == 9) {
        for (int j = 0; j < n; ++j) {
          const control::JointReset& r = planner.reset().joint(static_cast<std::size_t>(j));
          EXPECT_EQ(r.start().q, state[static_cast<std::size_t>(j)].q);
          reset.resize(static_cast<std::size_t>(std::ceil(r.duration() / kPeriod)) + 1);
          r.Sample(kPeriod, reset);
          JointSample previous = state[static_cast<std::size_t>(j)];
          for (const auto& s : reset) {
            ASSERT_TRUE(WithinLimits(planner.mapper(j).limits(), s, previous)) << run;
            previous = s;
          }
          // The pieces end there (At() holds the configuration after them regardless).
          const JointSample end = End(r);
          EXPECT_NEAR(end.q, planner.reset_configuration()[static_cast<std::size_t>(j)], 1e-9);
          EXPECT_NEAR(end.qd, 0.0, 1e-9);
        }
      }
    }
  }
}

TEST(StepPlanner, RefusesBadActionsAndUnsafeStatesAndKeepsThePreviousPlan) {
  StepPlanner& planner = Planner();
  const int n = planner.joints();
  std::vector<JointSample> start(static_cast<std::size_t>(n));
  std::vector<double> action(static_cast<std::size_t>(2 * n), 0.0);
  for (int j = 0; j < n; ++j) {
    const auto& l = planner.mapper(j).limits();
    start[static_cast<std::size_t>(j)] = {0.5 * (l.position_min + l.position_max), 0.0, 0.0};
  }
  ASSERT_EQ(planner.Plan(start, action), StepStatus::kOk);
  const JointSample kept = planner.setpoint(kSegments, 0);
  std::vector<double> short_action(static_cast<std::size_t>(n), 0.0);
  EXPECT_EQ(planner.Plan(start, short_action), StepStatus::kInvalidAction);
  action[3] = 1.0000001;
  EXPECT_EQ(planner.Plan(start, action), StepStatus::kInvalidAction);
  action[3] = std::nan("");
  EXPECT_EQ(planner.Plan(start, action), StepStatus::kInvalidAction);
  action[3] = 0.5;
  const auto& rail = planner.mapper(0).limits();
  start[0] = {rail.position_max - 0.01, rail.velocity, 0.0};  // cannot stop before the end
  EXPECT_EQ(planner.Plan(start, action), StepStatus::kOutsideSafeSet);
  EXPECT_EQ(planner.setpoint(kSegments, 0).q, kept.q);
  // The fallback is the kept plan's reset, from its terminal state.
  EXPECT_EQ(planner.reset().joint(0).start().q, kept.q);
}

TEST(StepPlanner, ResetsGoToTheConfigurationSetForThem) {
  StepPlanner planner(DefaultLimits(), kSegments, kPeriod);
  const int n = planner.joints();
  std::vector<JointSample> start(static_cast<std::size_t>(n));
  std::vector<double> configuration(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) {
    const auto& l = planner.mapper(j).limits();
    EXPECT_EQ(planner.reset_configuration()[static_cast<std::size_t>(j)],
              0.5 * (l.position_min + l.position_max));  // the default: mid-range
    start[static_cast<std::size_t>(j)] = {l.position_min, 0.0, 0.0};
    configuration[static_cast<std::size_t>(j)] = l.position_max;
  }
  EXPECT_FALSE(planner.has_plan());
  ASSERT_TRUE(planner.SetResetConfiguration(configuration));
  const std::vector<double> action(static_cast<std::size_t>(2 * n), 0.0);
  ASSERT_EQ(planner.Plan(start, action), StepStatus::kOk);
  EXPECT_TRUE(planner.has_plan());
  for (int j = 0; j < n; ++j) {
    const control::JointReset& r = planner.reset().joint(static_cast<std::size_t>(j));
    EXPECT_NEAR(End(r).q, configuration[static_cast<std::size_t>(j)], 1e-9);
  }
  // Outside a joint's range or of the wrong size: refused, the configuration kept.
  std::vector<double> outside = configuration;
  outside[4] += 1e-3;
  EXPECT_FALSE(planner.SetResetConfiguration(outside));
  EXPECT_FALSE(planner.SetResetConfiguration(std::span<const double>(configuration).first(3)));
  EXPECT_EQ(planner.reset_configuration()[4], configuration[4]);
}

TEST(StepPlanner, PlanDoesNotAllocate) {
  StepPlanner& planner = Planner();
  const int n = planner.joints();
  std::vector<JointSample> start(static_cast<std::size_t>(n));
  std::vector<double> action(static_cast<std::size_t>(2 * n), 0.3);
  for (int j = 0; j < n; ++j) {
    const auto& l = planner.mapper(j).limits();
    start[static_cast<std::size_t>(j)] = {0.5 * (l.position_min + l.position_max), 0.1 * l.velocity,
                                          0.05 * l.acceleration};
  }
  ASSERT_EQ(planner.Plan(start, action), StepStatus::kOk);  // warm-up
  const std::uint64_t before = AllocationCount();
  const StepStatus status = planner.Plan(start, action);
  EXPECT_EQ(AllocationCount(), before);
  EXPECT_EQ(status, StepStatus::kOk);
}

}  // namespace
}  // namespace ace::test
