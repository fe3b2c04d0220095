// The robot's joint dynamics (paper equation 9, completed as docs/simulation.md explains): each
// joint a decoupled, delayed second-order system tracking its commanded position and velocity,
// discretised exactly at the command period. The simulator steps it between the controller's
// setpoints and the ground truth of the joint positions comes from it.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ace/core/config.hpp"

namespace ace::robot {

struct JointDynamicsParams {
  std::string name;
  double natural_frequency = 0.0;  // omega [rad/s]
  double damping_ratio = 0.0;      // zeta_d [-]
  double delay = 0.0;              // tau, from issuing a command to its taking effect [s]
};

struct JointState {
  double q = 0.0;   // position [rad] or [m] (prismatic)
  double qd = 0.0;  // velocity [rad/s] or [m/s]
};

// A setpoint: held constant over one command period (zero-order hold).
struct JointCommand {
  double q = 0.0;
  double qd = 0.0;
};

// The model inverted, for a controller that knows its joint's reference ahead: a command issued
// now takes effect `delay` later and holds for a period, so it should be the reference at
// FollowingLead() from now (the middle of that hold), position plus the second-order lag
// qdd / omega^2, velocity as planned (a drive's feed-forward).
inline double FollowingLead(const JointDynamicsParams& joint, double command_period) {
  return joint.delay + 0.5 * command_period;
}
inline JointCommand FollowingCommand(const JointDynamicsParams& joint, double q, double qd,
                                     double qdd) {
  const double omega = joint.natural_frequency;
  return {q + qdd / (omega * omega), qd};
}

// One joint:  qdd = omega^2 (q_cmd - q) + 2 zeta_d omega (qd_cmd - qd),  with the command
// applied tau after it was issued. Step() advances exactly one command period; it does not
// allocate and costs three 2x2 matrix-vector products.
class JointDynamics {
 public:
  // Throws std::invalid_argument for a non-positive or non-finite period or frequency, a
  // non-positive damping ratio or a negative delay. The delay buffer starts full of `initial`
  // as a command: the joint holds still until the first command takes effect.
  JointDynamics(const JointDynamicsParams& params, double command_period, JointState initial);

  // Advances one command period with `command` issued now, at the start of the period (it takes
  // effect after the delay). Returns the state at the end of the period.
  JointState Step(const JointCommand& command);

  JointState state() const { return {x_(0), x_(1)}; }
  // qdd at the end of the last period from the model, with the input that was in effect over
  // the last part of that period (the left limit where the input switches exactly there).
  double acceleration() const;

  // Sets the state and refills the delay buffer with `state` as the command.
  void Reset(JointState state);

  const JointDynamicsParams& params() const { return params_; }
  double command_period() const { return command_period_; }

 private:
  // Index into buffer_ of the command issued `lag` periods before the newest.
  std::size_t Lagged(std::size_t lag) const {
    return head_ >= lag ? head_ - lag : head_ + buffer_.size() - lag;
  }

  JointDynamicsParams params_;
  double command_period_;
  // tau = (delay_periods_ + fraction) T with 0 <= fraction < 1: over each period the input is
  // command k - n - 1 for fraction T, then command k - n.
  std::size_t delay_periods_ = 0;
  Eigen::Matrix2d a_d_;    // exp(A T)
  Eigen::Matrix2d b_old_;  // exp(A (1 - fraction) T) Bd(fraction T), for command k - n - 1
  Eigen::Matrix2d b_new_;  // Bd((1 - fraction) T), for command k - n
  Eigen::Vector2d x_;      // (q, qd)
  Eigen::Vector2d u_in_effect_;
  std::vector<Eigen::Vector2d> buffer_;  // ring of the last n + 2 commands, sized at construction
  std::size_t head_ = 0;                 // the newest command
};

// All joints of the robot, stepped together at one command period.
class RobotJointDynamics {
 public:
  // Throws std::invalid_argument when the sizes differ or a joint's parameters are invalid.
  RobotJointDynamics(const std::vector<JointDynamicsParams>& joints, double command_period,
                     const std::vector<JointState>& initial);

  // Advances every joint one period; commands[i] and out[i] belong to joint i. Both spans must
  // have size() elements, otherwise std::invalid_argument is thrown before any joint moves: a
  // wrong size is a wiring error of the caller, not a fault of the running loop.
  void Step(std::span<const JointCommand> commands, std::span<JointState> out);

  // Resets every joint as JointDynamics::Reset; `states` must have size() elements
  // (std::invalid_argument otherwise, before any joint changes).
  void Reset(std::span<const JointState> states);

  std::size_t size() const { return joints_.size(); }
  const JointDynamics& joint(std::size_t i) const { return joints_[i]; }

 private:
  std::vector<JointDynamics> joints_;
};

struct JointDynamicsConfig {
  double command_period = 0.0;              // [s]
  std::vector<JointDynamicsParams> joints;  // in the robot's joint order
};

// Reads the `robot.joint_dynamics` section (command_period, joints keyed by name in the robot's
// joint order). Throws core::ConfigError naming the key and what was expected.
JointDynamicsConfig ParseJointDynamicsConfig(const core::ConfigNode& section);

}  // namespace ace::robot
