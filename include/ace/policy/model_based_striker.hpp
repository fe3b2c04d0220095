// The model-based striker (issue 9, deliverable 3): the baseline every learned policy must beat,
// with no learning in it. Every policy step it re-plans the hit from the tracker's estimate
// (sim::HitPlanner: the hitting point where the predicted ball is highest in the strike window
// after its bounce, the stroke that lands it at (target_depth, y_desired), the joint state there by
// inverse kinematics), and expresses the way there as the policy's action: each joint's
// reference one horizon ahead, pulled into the joint's feasible region F and through the
// mapper's inverse, so that the step planner's QP does the rest within every limit.
//
// The reference, per joint: the ready pose until the swing begins `swing_time` before the hit;
// then the quintic from the joint's state now to (q_hit, qd_hit, zero acceleration) at the hit;
// after it the quintic to rest over `follow_time`, stopping qd_hit follow_time / 2 beyond
// q_hit; then the ready pose again. docs/policy.md, "Model-based striker".
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include "ace/control/step_planner.hpp"
#include "ace/core/config.hpp"
#include "ace/physics/ball_state.hpp"
#include "ace/sim/hit_planner.hpp"
#include "ace/sim/quintic.hpp"

namespace ace::policy {

// The `policy.striker` section.
struct StrikerConfig {
  sim::StrikeWindow window;                // where it meets the ball (sim::HitPlanner)
  double target_depth = 0.9;               // aimed landing |x| on the opponent's half [m]
  double face_tilt = 0.17453292519943295;  // face normal above the horizontal, 10 deg [rad]
  double swing_time = 1.0;                 // the swing begins at most this long before the hit [s]
  double follow_time = 0.15;               // from the hit to rest [s]
  // The stroke may ask a joint for at most this fraction of its velocity limit: the rest is
  // the room the safe set needs to stop it after the hit.
  double max_velocity_fraction = 0.8;
};

// Reads `policy.striker`; throws core::ConfigError naming the key.
StrikerConfig ParseStrikerConfig(const core::ConfigNode& striker);

// The `policy` section.
struct PolicyConfig {
  double period = 0.008;  // between policy steps [s]
  StrikerConfig striker;
};

// Reads `policy`: `period` must be a whole number of command periods within the policy's
// horizon (control::kPolicyHorizonSegments of them). Throws core::ConfigError naming the key.
PolicyConfig ParsePolicyConfig(const core::ConfigNode& policy, double command_period);

enum class StrikerPhase : int { kReady = 0, kSwing, kFollow };
const char* ToString(StrikerPhase phase);

// Not thread-safe: one per policy thread. `hits` and `planner` are borrowed.
class ModelBasedStriker {
 public:
  // `ready`: the pose it waits in (joint order, within the limits).
  ModelBasedStriker(sim::HitPlanner& hits, const control::StepPlanner& planner,
                    std::span<const double> ready, const StrikerConfig& config);

  // The ball as the tracker estimates it at time t, and the skill's aimed landing y. Re-plans
  // the hit while it is still ahead and returns what the planner said; a failed re-plan keeps
  // the plan under way (one bad estimate does not drop a swing). Returns nullopt, planning
  // nothing, for a ball flying away from the robot (vx >= 0: the next ball towards it is
  // searched afresh) and while the follow-through of a hit due or past has not run out.
  // Allocates (the inverse kinematics' result, the Jacobian's decomposition). Without calls (no
  // ball) a plan runs out and the striker waits at the ready pose.
  std::optional<sim::HitPlanStatus> Observe(double t, const physics::BallState& ball,
                                            double y_desired);
  // Forgets the plan, the stroke and the bounce: a new episode, the robot at the ready pose.
  void Reset();

  // The action (a_q for every joint, then a_qd; each in [-1, 1]) for the policy step from
  // `start` (each joint's commanded state at t). Does not allocate.
  void Act(double t, std::span<const control::JointSample> start, std::span<double> action);

  // How far ahead Observe() looks for the hitting point [s].
  static constexpr double kPredictionHorizon = 1.5;

  StrikerPhase phase(double t) const;
  bool has_hit() const { return has_hit_; }
  const sim::HitPlan& hit() const { return hit_; }
  const StrikerConfig& config() const { return config_; }
  // Targets pulled into F (the reference was out of reach within one horizon), joints counted
  // one by one; and inverses the mapper refused (then the action is F's centre).
  std::uint64_t clamped_targets() const { return clamped_; }
  std::uint64_t refused_inverses() const { return refused_; }

 private:
  // Joint j's reference at time te, for a policy step at time t from `start`.
  void Reference(std::size_t j, double t, double te, const control::JointSample& start, double& q,
                 double& qd) const;

  sim::HitPlanner& hits_;
  const control::StepPlanner& planner_;
  std::vector<double> ready_;
  StrikerConfig config_;
  double horizon_;  // [s]

  sim::HitPlan hit_;
  bool has_hit_ = false;
  std::optional<sim::Stroke> stroke_hint_;
  sim::StrikeSolver::TiltScan scan_;  // where the tilt scan goes on for this ball
  double bounce_t_ = std::numeric_limits<double>::quiet_NaN();  // predicted, on the robot's half
  std::vector<sim::Quintic> follow_;                            // per joint, hit to rest
  robot::JointVector seed_;
  control::FeasibleRegion region_;
  std::uint64_t clamped_ = 0;
  std::uint64_t refused_ = 0;
};

}  // namespace ace::policy
