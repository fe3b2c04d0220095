#include "ace/policy/striker_controller.hpp"

#include <cmath>
#include <stdexcept>

namespace ace::policy {

StrikerController::StrikerController(sim::World& world, const physics::PhysicsParams& physics,
                                     const perception::BallTrackerSettings& tracker,
                                     double measurement_std, const StrikerConfig& striker,
                                     int policy_every)
    : world_(world),
      physics_(physics),
      tracker_settings_(tracker),
      measurement_covariance_(Eigen::Matrix3d::Identity() * measurement_std * measurement_std),
      planner_(world.limits(), control::kPolicyHorizonSegments, world.period(), world.collision(),
               world.robot_config().collision_margin),
      hits_(world),
      striker_(hits_, planner_, world.robot_config().ready, striker),
      policy_every_(policy_every),
      ready_(world.robot_config().ready),
      start_(ready_.size()),
      plan_start_(ready_.size()),
      action_(2 * ready_.size()) {
  if (policy_every < 1 || policy_every > control::kPolicyHorizonSegments) {
    throw std::invalid_argument("StrikerController: policy_every outside [1, horizon]");
  }
  planner_.SetResetConfiguration(ready_);
}

void StrikerController::BeginEpisode(const sim::World&, const sim::InitialState& initial) {
  // The world starts every episode with the robot at rest in the ready pose.
  tracker_.emplace(physics_, tracker_settings_);
  y_desired_ = initial.skill.y_desired;
  step_ = 0;
  has_plan_ = false;
}

void StrikerController::OnBallPosition(std::uint32_t, const sim::BallPositionMeasurement& m) {
  tracker_->Update(m.capture_time, m.p, measurement_covariance_);
}

void StrikerController::OnSpin(std::uint32_t, const sim::SpinMeasurement& m) {
  tracker_->SetSpin(m.w);
}

control::JointSample StrikerController::Commanded(std::size_t j, double t) const {
  if (!has_plan_) return {ready_[j], 0.0, 0.0};
  const double period = planner_.period();
  const auto k = static_cast<int>(std::lround((t - plan_t0_) / period));
  if (k <= 0) return plan_start_[j];
  if (k <= planner_.segments()) return planner_.setpoint(k, static_cast<int>(j));
  return planner_.reset().joint(j).At(t - plan_t0_ - planner_.segments() * period);
}

void StrikerController::PolicyStep(double t) {
  ++counts_.policy_steps;
  for (std::size_t j = 0; j < start_.size(); ++j)
    start_[j] = Commanded(j, t);
  perception::TrackedBall ball;
  if (tracker_->Status(t) == perception::TrackStatus::kTracking && tracker_->StateAt(t, ball)) {
    physics::BallState state;
    state.p = ball.p;
    state.v = ball.v;
    state.w = tracker_->spin();
    ++counts_.hit_plans[static_cast<std::size_t>(striker_.Observe(t, state, y_desired_))];
  } else {
    ++counts_.no_ball;
  }
  striker_.Act(t, start_, action_);
  const control::StepStatus status = planner_.Plan(start_, action_);
  ++counts_.plans[static_cast<std::size_t>(status)];
  if (status == control::StepStatus::kOk) {
    plan_t0_ = t;
    plan_start_ = start_;
    has_plan_ = true;
  }
}

void StrikerController::Command(double t, std::span<robot::JointCommand> out) {
  if (step_ % policy_every_ == 0) PolicyStep(t);
  ++step_;
  const robot::JointDynamicsConfig& dynamics = world_.dynamics();
  const double period = dynamics.command_period;
  if (has_plan_ && t - plan_t0_ > planner_.segments() * period) ++counts_.reset_commands;
  for (std::size_t j = 0; j < out.size(); ++j) {
    // As the scripted robot: the command takes effect `delay` later and holds for a period, so
    // aim at the middle of it, and add the second-order model's lag.
    const robot::JointDynamicsParams& joint = dynamics.joints[j];
    const control::JointSample s = Commanded(j, t + joint.delay + 0.5 * period);
    const double omega = joint.natural_frequency;
    out[j] = {s.q + s.qdd / (omega * omega), s.qd};
  }
}

}  // namespace ace::policy
