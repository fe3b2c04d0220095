#include "ace/control/joint_brake.hpp"

#include <algorithm>
#include <cmath>

namespace ace::control {

void JointBrake::Start(double q, double qd, double qdd, const robot::JointLimit& limits) {
  q_ = q;
  qd_ = qd;
  qdd_ = std::clamp(qdd, -limits.acceleration, limits.acceleration);
  max_acceleration_ = limits.acceleration;
  max_jerk_ = limits.jerk;
  at_rest_ = qd == 0.0 && qdd == 0.0;
}

void JointBrake::Step(double dt) {
  if (at_rest_) return;
  const double a_max = max_acceleration_;
  const double j_max = max_jerk_;
  // Work in the direction of motion: speed >= 0, braking b > 0 decelerates. At zero velocity
  // the direction is the one the acceleration would move the joint in.
  const double s = qd_ != 0.0 ? std::copysign(1.0, qd_) : std::copysign(1.0, qdd_);
  const double speed = s * qd_;
  const double b = -s * qdd_;
  // The switching curve: releasing the brake at full jerk from braking b loses b^2 / 2J of speed,
  // so the braking that ends exactly at rest is sqrt(2 J speed). Evaluated at the speed the step
  // is expected to end with, so that the release starts on time rather than a step late.
  const double speed_after = std::max(0.0, speed - b * dt);
  const double b_target = std::min(a_max, std::sqrt(2.0 * j_max * speed_after));
  const double b_next = std::clamp(b_target, b - j_max * dt, b + j_max * dt);
  const double v = speed - 0.5 * (b + b_next) * dt;
  // Velocity crosses zero with the braking still high (a start already decelerating hard at low
  // speed): stopping here would drop the deceleration in one step, beyond the jerk limit. Go
  // through zero instead; the next steps brake the small reverse motion.
  if (v <= 0.0 && b_next > 2.0 * j_max * dt) {
    q_ += s * 0.5 * (speed + v) * dt;
    qd_ = s * v;
    qdd_ = -s * b_next;
    return;
  }
  if (v <= 0.0) {
    // Rest within this step: the time it takes at the mean braking, for the position.
    const double mean = 0.5 * (b + b_next);
    const double t_stop = mean > 0.0 ? std::clamp(speed / mean, 0.0, dt) : dt;
    q_ += s * 0.5 * speed * t_stop;
    qd_ = 0.0;
    qdd_ = 0.0;
    at_rest_ = true;
    return;
  }
  q_ += s * 0.5 * (speed + v) * dt;
  qd_ = s * v;
  qdd_ = -s * b_next;
}

}  // namespace ace::control
