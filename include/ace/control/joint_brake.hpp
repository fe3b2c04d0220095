// The controlled stop of one joint: from its commanded state (q, qd, qdd) to rest as fast as its
// acceleration and jerk limits allow, stepped once per setpoint period. The daemon runs it on
// SIGTERM, a stop command or a fault of the setpoint stream, in the 1 kHz CAN thread, so it is
// closed form per step, allocation-free and never throws.
//
// The law is the time-optimal one for a jerk-limited stop: the braking deceleration rises at the
// jerk limit to min(A, sqrt(2 J speed)), the deceleration from which releasing the brake at the
// full jerk ends exactly at rest, and follows that curve down, so velocity and acceleration reach
// zero together.
#pragma once

#include "ace/robot/joint_limits.hpp"

namespace ace::control {

class JointBrake {
 public:
  JointBrake() = default;
  // Starts braking from this state. The limits' acceleration and jerk must be positive.
  void Start(double q, double qd, double qdd, const robot::JointLimit& limits);

  // Advances one period of dt seconds; at rest it stays at rest.
  void Step(double dt);

  bool at_rest() const { return at_rest_; }
  double q() const { return q_; }
  double qd() const { return qd_; }
  double qdd() const { return qdd_; }

 private:
  double q_ = 0.0;
  double qd_ = 0.0;
  double qdd_ = 0.0;
  double max_acceleration_ = 1.0;
  double max_jerk_ = 1.0;
  bool at_rest_ = true;
};

}  // namespace ace::control
