// Exact zero-order-hold discretisation of the delayed joint model, its allocation-free step,
// and the reading of the `robot.joint_dynamics` configuration section.
#include "ace/robot/joint_dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include <unsupported/Eigen/MatrixFunctions>

namespace ace::robot {
namespace {

// A delay within this many periods of a whole number is that whole number: decimal values do
// not divide exactly (0.009 s / 0.1 ms is 89.99999999999999), and 1e-9 of a period is no physics.
constexpr double kWholePeriodTolerance = 1e-9;

struct Zoh {
  Eigen::Matrix2d a_d;
  Eigen::Matrix2d b_d;
};

// exp([[A, B], [0, 0]] h) = [[exp(A h), int_0^h exp(A s) ds B], [0, I]]: both blocks of the
// zero-order hold from one matrix exponential, without inverting A. Eigen's exp() is Higham's
// scaling and squaring with Pade approximants up to degree 13 (the algorithm of MATLAB's expm),
// accurate to rounding for any norm, so there is no reason to write another.
Zoh DiscretiseZoh(const Eigen::Matrix2d& a, const Eigen::Matrix2d& b, double h) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m.topLeftCorner<2, 2>() = a * h;
  m.topRightCorner<2, 2>() = b * h;
  const Eigen::Matrix4d e = m.exp();
  return {e.topLeftCorner<2, 2>(), e.topRightCorner<2, 2>()};
}

void Check(bool ok, const JointDynamicsParams& params, const char* what) {
  if (!ok) throw std::invalid_argument("joint '" + params.name + "': " + what);
}

}  // namespace

JointDynamics::JointDynamics(const JointDynamicsParams& params, double command_period,
                             JointState initial)
    : params_(params), command_period_(command_period) {
  Check(std::isfinite(command_period) && command_period > 0.0, params,
        "command period must be positive");
  Check(std::isfinite(params.natural_frequency) && params.natural_frequency > 0.0, params,
        "natural frequency must be positive");
  Check(std::isfinite(params.damping_ratio) && params.damping_ratio > 0.0, params,
        "damping ratio must be positive");
  Check(std::isfinite(params.delay) && params.delay >= 0.0, params, "delay must be non-negative");

  const double w = params.natural_frequency;
  const double c = 2.0 * params.damping_ratio * w;
  Eigen::Matrix2d a;
  a << 0.0, 1.0, -w * w, -c;
  Eigen::Matrix2d b;
  b << 0.0, 0.0, w * w, c;

  const double periods = params.delay / command_period;
  double whole = std::round(periods);
  double fraction = 0.0;
  if (std::abs(periods - whole) > kWholePeriodTolerance * std::max(1.0, periods)) {
    whole = std::floor(periods);
    fraction = periods - whole;
  }
  delay_periods_ = static_cast<std::size_t>(whole);

  a_d_ = DiscretiseZoh(a, b, command_period).a_d;
  if (fraction == 0.0) {
    b_old_.setZero();
    b_new_ = DiscretiseZoh(a, b, command_period).b_d;
  } else {
    // The input switches from command k - n - 1 to k - n at fraction T into the period.
    const Zoh first = DiscretiseZoh(a, b, fraction * command_period);
    const Zoh second = DiscretiseZoh(a, b, (1.0 - fraction) * command_period);
    b_old_ = second.a_d * first.b_d;
    b_new_ = second.b_d;
  }

  buffer_.resize(delay_periods_ + 2);
  Reset(initial);
}

JointState JointDynamics::Step(const JointCommand& command) {
  head_ = head_ + 1 == buffer_.size() ? 0 : head_ + 1;
  buffer_[head_] = Eigen::Vector2d(command.q, command.qd);
  const Eigen::Vector2d& u_new = buffer_[Lagged(delay_periods_)];
  const Eigen::Vector2d& u_old = buffer_[Lagged(delay_periods_ + 1)];
  x_ = a_d_ * x_ + b_old_ * u_old + b_new_ * u_new;
  u_in_effect_ = u_new;
  return state();
}

double JointDynamics::acceleration() const {
  const double w = params_.natural_frequency;
  return w * w * (u_in_effect_(0) - x_(0)) +
         2.0 * params_.damping_ratio * w * (u_in_effect_(1) - x_(1));
}

void JointDynamics::Reset(JointState state) {
  x_ = Eigen::Vector2d(state.q, state.qd);
  u_in_effect_ = x_;
  for (Eigen::Vector2d& u : buffer_)
    u = x_;
  head_ = 0;
}

RobotJointDynamics::RobotJointDynamics(const std::vector<JointDynamicsParams>& joints,
                                       double command_period,
                                       const std::vector<JointState>& initial) {
  if (joints.size() != initial.size()) {
    throw std::invalid_argument("RobotJointDynamics: " + std::to_string(joints.size()) +
                                " joints but " + std::to_string(initial.size()) +
                                " initial states");
  }
  joints_.reserve(joints.size());
  for (std::size_t i = 0; i < joints.size(); ++i) {
    joints_.emplace_back(joints[i], command_period, initial[i]);
  }
}

void RobotJointDynamics::Step(std::span<const JointCommand> commands, std::span<JointState> out) {
  if (commands.size() != joints_.size() || out.size() != joints_.size()) {
    throw std::invalid_argument("RobotJointDynamics::Step: expected " +
                                std::to_string(joints_.size()) + " commands and states, got " +
                                std::to_string(commands.size()) + " and " +
                                std::to_string(out.size()));
  }
  for (std::size_t i = 0; i < joints_.size(); ++i)
    out[i] = joints_[i].Step(commands[i]);
}

void RobotJointDynamics::Reset(std::span<const JointState> states) {
  if (states.size() != joints_.size()) {
    throw std::invalid_argument("RobotJointDynamics::Reset: expected " +
                                std::to_string(joints_.size()) + " states, got " +
                                std::to_string(states.size()));
  }
  for (std::size_t i = 0; i < joints_.size(); ++i)
    joints_[i].Reset(states[i]);
}

JointDynamicsConfig ParseJointDynamicsConfig(const core::ConfigNode& section) {
  using core::NumberRange;
  JointDynamicsConfig config;
  config.command_period = section.Number("command_period", NumberRange::Closed(1e-5, 0.1), "s");
  const core::ConfigNode joints = section.Child("joints");
  for (const std::string& name : joints.Keys()) {
    const core::ConfigNode joint = joints.Child(name);
    JointDynamicsParams params;
    params.name = name;
    params.natural_frequency =
        joint.Number("natural_frequency", NumberRange::Positive(10000.0), "rad/s");
    params.damping_ratio = joint.Number("damping_ratio", NumberRange::Positive(10.0));
    params.delay = joint.Number("delay", NumberRange::NonNegative(1.0), "s");
    joint.ExpectNoOtherKeys();
    config.joints.push_back(std::move(params));
  }
  if (config.joints.empty()) {
    throw core::ConfigError(joints.path() + ": expected at least one joint, got none");
  }
  joints.ExpectNoOtherKeys();
  section.ExpectNoOtherKeys();
  return config;
}

}  // namespace ace::robot
