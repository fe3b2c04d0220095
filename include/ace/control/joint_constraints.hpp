// A joint's constraint sets (issue 6, deliverable 1): the box of its operating limits and the
// largest set of (position, velocity) states from which it can still be brought to rest inside
// its position range without exceeding its velocity, acceleration and jerk limits, starting at
// zero acceleration. docs/control.md, "Joint constraint sets", derives it.
#pragma once

#include "ace/robot/joint_limits.hpp"

namespace ace::control {

struct Interval {
  double lo = 0.0;
  double hi = 0.0;
  bool empty() const { return !(lo <= hi); }
};

class JointConstraintSet {
 public:
  // Throws std::invalid_argument unless position_min < position_max and the velocity,
  // acceleration and jerk limits are positive (the jerk may be +inf: no jerk limit).
  explicit JointConstraintSet(const robot::JointLimit& limits);

  // The shortest distance in which the joint, moving at speed |qd| with zero acceleration, comes
  // to rest: the time-optimal braking with |qdd| <= a and |qddd| <= j, an S-curve whose average
  // speed is |qd| / 2:
  //   |qd| >= a^2 / j:  (|qd| / 2) (|qd| / a + a / j)      (jerk, constant deceleration, jerk)
  //   |qd| <  a^2 / j:  |qd| sqrt(|qd| / j)                (jerk down, jerk up)
  double StoppingDistance(double qd) const;

  // The state is in the box and can be stopped inside the position range:
  // q + s(qd) <= position_max for qd > 0, q - s(qd) >= position_min for qd < 0, |qd| <= v.
  // `tolerance` widens every bound by that much (m or rad, and per second for the velocity).
  bool Contains(double q, double qd, double tolerance = 0.0) const;

  // The velocities admissible at position q: those with StoppingDistance within the room to each
  // end of the range, and within the velocity limit. Empty outside the position range.
  Interval VelocityRange(double q) const;
  // The positions admissible at velocity qd (empty when |qd| exceeds the velocity limit or the
  // range is too short to stop in).
  Interval PositionRange(double qd) const;

  const robot::JointLimit& limits() const { return limits_; }

 private:
  // The speed whose stopping distance is `distance` (>= 0): the inverse of StoppingDistance.
  double SpeedStoppingWithin(double distance) const;

  robot::JointLimit limits_;
  double corner_speed_;  // a^2 / j: below it the braking never reaches full deceleration
};

}  // namespace ace::control
