// The model-based striker playing in the simulator through the control stack, as the daemon's
// policy thread will: the simulated sensors' ball positions and spins go into a BallTracker; every
// `policy_every` command periods the striker observes the tracker's estimate and acts, and the
// step planner (mapper, jerk-minimising QP, limit and collision checks, reset) turns the action
// into the setpoints of the next horizon; every command period the joints get the accepted
// plan's setpoint (its reset once a plan has run out without a successor). The setpoints go
// through the inverse of the simulated joints' model (robot::FollowingCommand: delay and
// second-order lag), as the scripted robot's commands do: the drives' feed-forward, which the
// daemon's CAN path does not yet have.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "ace/control/step_planner.hpp"
#include "ace/perception/ball_tracker.hpp"
#include "ace/policy/model_based_striker.hpp"
#include "ace/sim/episode.hpp"

namespace ace::policy {

struct StrikerControllerCounts {
  std::uint64_t policy_steps = 0;
  std::uint64_t no_ball = 0;  // policy steps without a tracked ball
  std::uint64_t held = 0;     // steps whose Observe() planned nothing (ball away, follow-through)
  // Observe()'s answers when it planned, by sim::HitPlanStatus.
  std::array<std::uint64_t, sim::kHitPlanStatusCount> hit_plans{};
  // StepPlanner::Plan()'s, by control::StepStatus.
  std::array<std::uint64_t, control::kStepStatusCount> plans{};
  std::uint64_t reset_commands = 0;  // command periods that ran a plan's reset
};

class StrikerController : public sim::RobotController, public sim::EpisodeObserver {
 public:
  // `world` and the parts are borrowed. `measurement_std`: the position sensor's noise per axis
  // [m], the covariance the tracker gives its measurements. Throws std::invalid_argument for
  // policy_every outside [1, the planner's horizon].
  StrikerController(sim::World& world, const physics::PhysicsParams& physics,
                    const perception::BallTrackerSettings& tracker, double measurement_std,
                    const StrikerConfig& striker, int policy_every);

  void BeginEpisode(const sim::World& world, const sim::InitialState& initial) override;
  void Command(double t, std::span<robot::JointCommand> out) override;
  void OnBallPosition(std::uint32_t episode, const sim::BallPositionMeasurement& m) override;
  void OnSpin(std::uint32_t episode, const sim::SpinMeasurement& m) override;

  const StrikerControllerCounts& counts() const { return counts_; }
  const ModelBasedStriker& striker() const { return striker_; }

 private:
  void PolicyStep(double t);
  // The commanded state of joint j `periods` command periods after the accepted plan's start
  // (a fraction interpolates linearly between samples): the plan's setpoints, then its reset.
  control::JointSample Commanded(std::size_t j, double periods) const;
  // Sample k (a whole number of periods) of that.
  control::JointSample Sample(std::size_t j, std::int64_t k) const;

  sim::World& world_;
  physics::PhysicsParams physics_;
  perception::BallTrackerSettings tracker_settings_;
  std::optional<perception::BallTracker> tracker_;
  Eigen::Matrix3d measurement_covariance_;
  control::StepPlanner planner_;
  sim::HitPlanner hits_;
  ModelBasedStriker striker_;
  int policy_every_;
  std::vector<double> ready_;
  double y_desired_ = 0.0;
  std::int64_t step_ = 0;       // command periods since the episode's start
  std::int64_t plan_step_ = 0;  // the accepted plan's start: its setpoint k is at plan_step_ + k
  bool has_plan_ = false;
  std::vector<control::JointSample> start_;
  std::vector<control::JointSample> plan_start_;  // the accepted plan's, at plan_step_
  std::vector<double> action_;
  StrikerControllerCounts counts_;
};

}  // namespace ace::policy
