// The joint constraint sets: the stopping distance is that of the time-optimal jerk-limited
// braking (checked against a fine simulation of it), states inside the invariant set stop inside
// the limits and states outside cannot, and the velocity and position ranges are the set's
// boundary.
#include "ace/control/joint_constraints.hpp"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "ace/core/random.hpp"

namespace ace::test {
namespace {

using control::JointConstraintSet;

robot::JointLimit Limits(double jerk = 2000.0) {
  robot::JointLimit l;
  l.name = "elbow";
  l.position_min = -2.5;
  l.position_max = 2.5;
  l.velocity = 5.5;
  l.acceleration = 50.0;
  l.jerk = jerk;
  return l;
}

// Time-optimal braking from speed v > 0 at zero acceleration, simulated with small steps of
// constant jerk: decelerate harder (jerk -j) until either the deceleration reaches a or the
// speed left is what ramping the deceleration back to zero takes (qdd^2 / 2j), then ramp it back
// (jerk +j). Returns the distance covered until the speed reaches 0.
double SimulatedBrakingDistance(double v, double a, double j, double dt) {
  double q = 0.0, qd = v, qdd = 0.0;
  while (qd > 0.0) {
    const bool ramp_back = qd <= qdd * qdd / (2.0 * j) + 1e-15;
    const double jerk = ramp_back ? j : (qdd <= -a ? 0.0 : -j);
    double h = dt;
    if (!ramp_back && jerk < 0.0 && qdd + jerk * h < -a) h = (-a - qdd) / jerk;
    q += qd * h + 0.5 * qdd * h * h + jerk * h * h * h / 6.0;
    qd += qdd * h + 0.5 * jerk * h * h;
    qdd += jerk * h;
  }
  return q;
}

TEST(JointConstraints, StoppingDistanceIsTheTimeOptimalJerkLimitedBraking) {
  const JointConstraintSet set(Limits());
  // Corner speed a^2 / j = 1.25 m/s: below it the braking never reaches full deceleration.
  for (const double v : {0.1, 0.7, 1.25, 2.0, 5.5}) {
    const double simulated = SimulatedBrakingDistance(v, 50.0, 2000.0, 1e-7);
    // (The simulation's switching times are resolved to one step: 1e-7 s at speed v.)
    EXPECT_NEAR(set.StoppingDistance(v), simulated, 1e-5 * simulated + 1e-7 * v) << v;
    EXPECT_EQ(set.StoppingDistance(-v), set.StoppingDistance(v));
  }
  EXPECT_EQ(set.StoppingDistance(0.0), 0.0);
  // Without a jerk limit it is the double integrator's parabola v^2 / 2a.
  const JointConstraintSet no_jerk(Limits(std::numeric_limits<double>::infinity()));
  EXPECT_DOUBLE_EQ(no_jerk.StoppingDistance(3.0), 9.0 / 100.0);
}

// Exact integration of the time-optimal braking's constant-jerk phases: the position where the
// joint comes to rest, starting at q with speed qd and zero acceleration.
double RestPosition(double q, double qd, double a, double j) {
  const double v = std::abs(qd);
  const double sign = qd < 0.0 ? -1.0 : 1.0;
  double t1, t2;  // jerk phases and the constant-deceleration phase
  if (v >= a * a / j) {
    t1 = a / j;
    t2 = (v - a * a / j) / a;
  } else {
    t1 = std::sqrt(v / j);
    t2 = 0.0;
  }
  double x = 0.0, s = v, acc = 0.0;
  const auto phase = [&](double jerk, double t) {
    x += s * t + 0.5 * acc * t * t + jerk * t * t * t / 6.0;
    s += acc * t + 0.5 * jerk * t * t;
    acc += jerk * t;
  };
  phase(-j, t1);
  phase(0.0, t2);
  phase(j, t1);
  EXPECT_NEAR(s, 0.0, 1e-9 * (1.0 + v));
  return q + sign * x;
}

TEST(JointConstraints, StatesInsideStopInsideAndStatesOutsideCannot) {
  const JointConstraintSet set(Limits());
  const robot::JointLimit& l = set.limits();
  core::Rng rng(11);
  int inside = 0, outside = 0;
  for (int i = 0; i < 100000; ++i) {
    const double q = rng.Uniform(l.position_min, l.position_max);
    const double qd = rng.Uniform(-l.velocity, l.velocity);
    const double rest = RestPosition(q, qd, l.acceleration, l.jerk);
    if (set.Contains(q, qd)) {
      ++inside;
      EXPECT_LE(rest, l.position_max + 1e-12) << q << " " << qd;
      EXPECT_GE(rest, l.position_min - 1e-12) << q << " " << qd;
    } else {
      // The time-optimal braking stops in the shortest distance of any admissible one: if it
      // overshoots, nothing stops inside.
      ++outside;
      EXPECT_TRUE(rest > l.position_max || rest < l.position_min) << q << " " << qd;
    }
  }
  EXPECT_GT(inside, 50000);
  EXPECT_GT(outside, 2000);
}

TEST(JointConstraints, VelocityAndPositionRangesAreTheBoundaryOfTheSet) {
  const JointConstraintSet set(Limits());
  const robot::JointLimit& l = set.limits();
  core::Rng rng(12);
  for (int i = 0; i < 10000; ++i) {
    const double q = rng.Uniform(l.position_min, l.position_max);
    const control::Interval v = set.VelocityRange(q);
    ASSERT_FALSE(v.empty());
    EXPECT_TRUE(set.Contains(q, v.hi, 1e-12));
    EXPECT_TRUE(set.Contains(q, v.lo, 1e-12));
    if (v.hi < l.velocity) {
      EXPECT_FALSE(set.Contains(q, v.hi + 1e-6));
      EXPECT_NEAR(q + set.StoppingDistance(v.hi), l.position_max, 1e-12);
    }
    if (v.lo > -l.velocity) {
      EXPECT_FALSE(set.Contains(q, v.lo - 1e-6));
    }

    const double qd = rng.Uniform(-l.velocity, l.velocity);
    const control::Interval p = set.PositionRange(qd);
    ASSERT_FALSE(p.empty());
    EXPECT_TRUE(set.Contains(p.lo, qd, 1e-12));
    EXPECT_TRUE(set.Contains(p.hi, qd, 1e-12));
    EXPECT_FALSE(set.Contains(p.hi + 1e-6, qd));
    EXPECT_FALSE(set.Contains(p.lo - 1e-6, qd));
  }
  // At the position limits only motion away from them (or rest) is admissible.
  EXPECT_EQ(set.VelocityRange(l.position_max).hi, 0.0);
  EXPECT_EQ(set.VelocityRange(l.position_min).lo, 0.0);
  EXPECT_TRUE(set.VelocityRange(l.position_max + 0.1).empty());
  EXPECT_TRUE(set.PositionRange(l.velocity * 1.01).empty());
}

TEST(JointConstraints, InvalidLimitsAreRefused) {
  robot::JointLimit l = Limits();
  l.position_max = l.position_min;
  EXPECT_THROW(JointConstraintSet{l}, std::invalid_argument);
  l = Limits();
  l.acceleration = 0.0;
  EXPECT_THROW(JointConstraintSet{l}, std::invalid_argument);
  l = Limits(std::nan(""));
  EXPECT_THROW(JointConstraintSet{l}, std::invalid_argument);
}

}  // namespace
}  // namespace ace::test
