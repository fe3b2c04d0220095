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
  striker_.Reset();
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

control::JointSample StrikerController::Sample(std::size_t j, std::int64_t k) const {
  const int segments = planner_.segments();
  if (k <= 0) return plan_start_[j];
  if (k <= segments) return planner_.setpoint(static_cast<int>(k), static_cast<int>(j));
  return planner_.reset().joint(j).At(static_cast<double>(k - segments) * planner_.period());
}

control::JointSample StrikerController::Commanded(std::size_t j, double periods) const {
  if (!has_plan_) return {ready_[j], 0.0, 0.0};
  const double whole = std::floor(periods);
  const auto k = static_cast<std::int64_t>(whole);
  const double f = periods - whole;
  const control::JointSample a = Sample(j, k);
  if (f == 0.0) return a;
  const control::JointSample b = Sample(j, k + 1);
  return {a.q + f * (b.q - a.q), a.qd + f * (b.qd - a.qd), a.qdd + f * (b.qdd - a.qdd)};
}

void StrikerController::PolicyStep(double t) {
  ++counts_.policy_steps;
  const auto since_plan = static_cast<double>(step_ - plan_step_);
  for (std::size_t j = 0; j < start_.size(); ++j)
    start_[j] = Commanded(j, since_plan);
  perception::TrackedBall ball;
  if (tracker_->Status(t) == perception::TrackStatus::kTracking && tracker_->StateAt(t, ball)) {
    physics::BallState state;
    state.p = ball.p;
    state.v = ball.v;
    state.w = tracker_->spin();
    if (const auto status = striker_.Observe(t, state, y_desired_)) {
      ++counts_.hit_plans[static_cast<std::size_t>(*status)];
    } else {
      ++counts_.held;
    }
  } else {
    ++counts_.no_ball;
  }
  striker_.Act(t, start_, action_);
  const control::StepStatus status = planner_.Plan(start_, action_);
  ++counts_.plans[static_cast<std::size_t>(status)];
  if (status == control::StepStatus::kOk) {
    plan_step_ = step_;
    plan_start_ = start_;
    has_plan_ = true;
  }
}

void StrikerController::Command(double t, std::span<robot::JointCommand> out) {
  if (step_ % policy_every_ == 0) PolicyStep(t);
  const robot::JointDynamicsConfig& dynamics = world_.dynamics();
  const double period = dynamics.command_period;
  if (has_plan_ && step_ - plan_step_ > planner_.segments()) ++counts_.reset_commands;
  for (std::size_t j = 0; j < out.size(); ++j) {
    // As the scripted robot: the plan FollowingLead() ahead, through the joint model's inverse.
    const robot::JointDynamicsParams& joint = dynamics.joints[j];
    const double periods =
        static_cast<double>(step_ - plan_step_) + robot::FollowingLead(joint, period) / period;
    const control::JointSample s = Commanded(j, periods);
    out[j] = robot::FollowingCommand(joint, s.q, s.qd, s.qdd);
  }
  ++step_;
}

}  // namespace ace::policy
