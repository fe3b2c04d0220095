// The controlled stop: it comes to rest in the time-optimal jerk-limited stopping time (v/A + A/J
// when the full deceleration is reached, 2 sqrt(v/J) when it is not), never beyond the
// acceleration limit, with the jerk limit kept on every step but the last (where what is left of
// the acceleration, less than two steps' worth of jerk, is dropped), also from a start that
// already decelerates harder than the stop needs.
#include "ace/control/joint_brake.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace ace::control {
namespace {

constexpr double kDt = 1e-3;

struct StopResult {
  double time = 0.0;
  double distance = 0.0;
  double max_acceleration = 0.0;
  double max_jerk = 0.0;           // over every step but the last
  double last_acceleration = 0.0;  // before the final step set it to zero
};

StopResult Stop(double v, double a, const robot::JointLimit& limits) {
  JointBrake brake;
  brake.Start(0.0, v, a, limits);
  StopResult r;
  double previous = brake.qdd();
  for (int k = 0; k < 100000 && !brake.at_rest(); ++k) {
    const double before = brake.qdd();
    brake.Step(kDt);
    r.time += kDt;
    if (!brake.at_rest()) {
      r.max_jerk = std::max(r.max_jerk, std::abs(brake.qdd() - previous) / kDt);
    } else {
      r.last_acceleration = before;
    }
    previous = brake.qdd();
    r.max_acceleration = std::max(r.max_acceleration, std::abs(brake.qdd()));
    // Never reverses: the velocity keeps the sign it started with, or is zero.
    EXPECT_GE(brake.qd() * v, 0.0);
  }
  EXPECT_TRUE(brake.at_rest());
  r.distance = brake.q();
  return r;
}

robot::JointLimit Limits(double a, double j) {
  robot::JointLimit l;
  l.position_min = -10;
  l.position_max = 10;
  l.velocity = 10;
  l.acceleration = a;
  l.jerk = j;
  return l;
}

TEST(JointBrake, StopsInTheTimeOptimalTimeWhenFullDecelerationIsReached) {
  const robot::JointLimit limits = Limits(50.0, 2500.0);
  for (const double v : {5.0, -5.0, 1.0}) {
    const StopResult r = Stop(v, 0.0, limits);
    const double optimal = std::abs(v) / 50.0 + 50.0 / 2500.0;
    EXPECT_NEAR(r.time, optimal, 2 * kDt) << v;
    // Distance of the time-optimal stop: v T / 2 for a profile symmetric in time.
    EXPECT_NEAR(r.distance, v * optimal / 2, std::abs(v) * 2 * kDt) << v;
    EXPECT_LE(r.max_acceleration, 50.0 + 1e-9);
    EXPECT_LE(r.max_jerk, 2500.0 * (1 + 1e-9));
    EXPECT_LE(std::abs(r.last_acceleration), 2 * 2500.0 * kDt);
  }
}

TEST(JointBrake, SlowJointsStopWithoutReachingTheAccelerationLimit) {
  const StopResult r = Stop(0.01, 0.0, Limits(50.0, 2500.0));
  EXPECT_NEAR(r.time, 2 * std::sqrt(0.01 / 2500.0), 2 * kDt);
  EXPECT_LT(r.max_acceleration, 50.0);
}

TEST(JointBrake, AnAccelerationAlongTheMotionIsTakenOutFirst) {
  // Accelerating at 30 in the direction of motion: the jerk limit bounds how fast that ends.
  const StopResult r = Stop(2.0, 30.0, Limits(50.0, 2500.0));
  EXPECT_LE(r.max_jerk, 2500.0 * (1 + 1e-9));
  EXPECT_LE(r.max_acceleration, 50.0 + 1e-9);
  EXPECT_GT(r.time, 2.0 / 50.0 + 50.0 / 2500.0);  // slower than from zero acceleration
}

TEST(JointBrake, AStartDeceleratingHardAtLowSpeedKeepsTheJerkLimit) {
  // 0.01 rad/s with 50 rad/s^2 of deceleration already: it cannot stop within the jerk limit
  // without going through zero and back.
  robot::JointLimit limits = Limits(50.0, 2500.0);
  JointBrake brake;
  brake.Start(0.0, 0.01, -50.0, limits);
  double previous = brake.qdd();
  int steps = 0;
  while (!brake.at_rest() && steps < 10000) {
    const double before = brake.qdd();
    brake.Step(kDt);
    ++steps;
    if (!brake.at_rest()) {
      EXPECT_LE(std::abs(brake.qdd() - previous), 2500.0 * kDt * (1 + 1e-9)) << steps;
    } else {
      EXPECT_LE(std::abs(before), 2 * 2500.0 * kDt);
    }
    EXPECT_LE(std::abs(brake.qdd()), 50.0 + 1e-9);
    previous = brake.qdd();
  }
  EXPECT_TRUE(brake.at_rest());
  EXPECT_LT(steps, 100);
}

TEST(JointBrake, AtRestStaysAtRest) {
  JointBrake brake;
  brake.Start(0.3, 0.0, 0.0, Limits(50.0, 2500.0));
  EXPECT_TRUE(brake.at_rest());
  brake.Step(kDt);
  EXPECT_EQ(brake.q(), 0.3);
}

}  // namespace
}  // namespace ace::control
