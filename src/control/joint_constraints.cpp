// A joint's constraint box and its control-invariant set of (position, velocity) states.
#include "ace/control/joint_constraints.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ace::control {

JointConstraintSet::JointConstraintSet(const robot::JointLimit& limits) : limits_(limits) {
  if (!(limits.position_min < limits.position_max) || !(limits.velocity > 0.0) ||
      !(limits.acceleration > 0.0) || !(limits.jerk > 0.0) || std::isnan(limits.jerk) ||
      !std::isfinite(limits.position_min) || !std::isfinite(limits.position_max) ||
      !std::isfinite(limits.velocity) || !std::isfinite(limits.acceleration)) {
    throw std::invalid_argument("JointConstraintSet: invalid limits for joint '" + limits.name +
                                "'");
  }
  corner_speed_ = limits.acceleration * limits.acceleration / limits.jerk;  // 0 for no jerk limit
}

double JointConstraintSet::StoppingDistance(double qd) const {
  const double v = std::abs(qd);
  const double a = limits_.acceleration;
  const double j = limits_.jerk;
  if (v >= corner_speed_) return 0.5 * v * (v / a + a / j);
  return v * std::sqrt(v / j);
}

double JointConstraintSet::SpeedStoppingWithin(double distance) const {
  const double d = std::max(distance, 0.0);
  const double a = limits_.acceleration;
  const double j = limits_.jerk;
  // The corner speed stops in a^3 / j^2; beyond it solve v^2 / (2a) + v a / (2j) = d.
  const double corner_distance = a * a * a / (j * j);
  if (d >= corner_distance) {
    const double b = a * a / (2.0 * j);
    return -b + std::sqrt(b * b + 2.0 * a * d);
  }
  return std::cbrt(d * d * j);  // v^(3/2) = d sqrt(j)
}

bool JointConstraintSet::Contains(double q, double qd, double tolerance) const {
  if (std::abs(qd) > limits_.velocity + tolerance) return false;
  if (q < limits_.position_min - tolerance || q > limits_.position_max + tolerance) return false;
  const double s = StoppingDistance(qd);
  if (qd > 0.0) return q + s <= limits_.position_max + tolerance;
  if (qd < 0.0) return q - s >= limits_.position_min - tolerance;
  return true;
}

Interval JointConstraintSet::VelocityRange(double q) const {
  if (q < limits_.position_min || q > limits_.position_max) return {1.0, -1.0};
  return {-std::min(limits_.velocity, SpeedStoppingWithin(q - limits_.position_min)),
          std::min(limits_.velocity, SpeedStoppingWithin(limits_.position_max - q))};
}

Interval JointConstraintSet::PositionRange(double qd) const {
  if (std::abs(qd) > limits_.velocity) return {1.0, -1.0};
  const double s = StoppingDistance(qd);
  return {qd < 0.0 ? limits_.position_min + s : limits_.position_min,
          qd > 0.0 ? limits_.position_max - s : limits_.position_max};
}

}  // namespace ace::control
