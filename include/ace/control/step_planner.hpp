// One policy step of the controller for all joints (issue 6): the action becomes each joint's
// mapped target (action_mapper.hpp), the jerk-minimising QP turns it into the 1 kHz setpoints of
// the horizon (jerk_trajectory.hpp), and every setpoint is checked against the limits, and with
// a collision model the plan and its reset against the robot's collision geometry
// (collision_check.hpp), before the plan is accepted. With every plan comes its reset: the near
// time-optimal trajectory from the plan's terminal state to rest at the reset configuration
// (reset_trajectory.hpp), checked with the plan. It is what the robot executes when the episode
// ends or the next plan is rejected (the paper's fallback: the previous step's reset).
//
// Action layout: a = (a_q for every joint, then a_qd for every joint), joint order, each in
// [-1, 1]. Not thread-safe (the planners' warm starts); one StepPlanner per policy thread.
#pragma once

#include <memory>
#include <span>
#include <vector>

#include "ace/control/action_mapper.hpp"
#include "ace/control/collision_check.hpp"
#include "ace/control/jerk_trajectory.hpp"
#include "ace/control/reset_trajectory.hpp"
#include "ace/robot/collision.hpp"
#include "ace/robot/joint_limits.hpp"

namespace ace::control {

// The paper's horizon: actions are targets 32 command periods (32 ms at 1 kHz) ahead.
inline constexpr int kPolicyHorizonSegments = 32;

enum class StepStatus : int {
  kOk = 0,
  kInvalidAction = 1,    // wrong size, or a component outside [-1, 1] or not a number
  kOutsideSafeSet = 2,   // a joint's F is empty or one point: its start is outside its safe set S
  kQpFailed = 3,         // a joint's QP did not return an optimum (a bug: F is reachable)
  kLimitViolation = 4,   // a setpoint outside the limits (a bug: the QP keeps them)
  kCollision = 5,        // the plan or its reset comes closer than the margin, or too close to
                         // certify its motion (collision_check() says where)
  kResetInfeasible = 6,  // no reset within the limits from the plan's end (a bug: S has one)
};
inline constexpr int kStepStatusCount = 7;
const char* ToString(StepStatus status);

class StepPlanner {
 public:
  // The horizon is `segments` periods of `period` seconds (32 x 1 ms in the paper). Without a
  // collision model no collision check is made.
  StepPlanner(const robot::JointLimits& limits, int segments, double period);
  // With the collision check of every plan and its reset: `model` (borrowed; it must outlive
  // the planner) in the limits' joint order, `margin` [m] the clearance every configuration of
  // the path must keep.
  StepPlanner(const robot::JointLimits& limits, int segments, double period,
              const robot::CollisionModel& model, double margin);

  int joints() const { return static_cast<int>(mappers_.size()); }
  int segments() const { return segments_; }
  double period() const { return period_; }
  const JointActionMapper& mapper(int joint) const {
    return mappers_[static_cast<std::size_t>(joint)];
  }

  // The stationary configuration the resets go to (joint order, within the limits): the ready
  // pose, or the prepare policy's for the next episode; false (and unchanged) otherwise. Until
  // set, the middle of every joint's range. Takes effect from the next Plan(). Does not
  // allocate.
  bool SetResetConfiguration(std::span<const double> q);
  std::span<const double> reset_configuration() const { return reset_configuration_; }

  // Plans the horizon from `start` (one state per joint, each in its safe set) and its reset.
  // On kOk, setpoint() holds the T samples of every joint, targets() the mapped targets and
  // reset() the reset from the terminal state; otherwise none is changed and the caller
  // executes the previous plan's reset once the previous plan has run out. With
  // warm_start each joint's QP starts from its previous working set, which pays when actions
  // change little from step to step and costs when they jump (docs/performance.md). Does not
  // allocate.
  StepStatus Plan(std::span<const JointSample> start, std::span<const double> action,
                  bool warm_start = false);

  // Sample k (1..T) of joint j of the last accepted plan.
  const JointSample& setpoint(int k, int joint) const {
    return setpoints_[static_cast<std::size_t>((k - 1) * joints() + joint)];
  }
  // The last accepted plan's terminal state, one per joint (its last sample).
  std::span<const JointSample> terminal() const {
    return std::span<const JointSample>(setpoints_).last(static_cast<std::size_t>(joints()));
  }
  std::span<const MappedTarget> targets() const { return targets_; }
  // The QP iterations of the last Plan(), all joints together (a diagnostic).
  int qp_iterations() const { return qp_iterations_; }
  // The collision check of the last Plan() that got that far (verdict kClear and no queries
  // without a collision model).
  const CollisionCheckResult& collision_check() const { return collision_check_; }
  // The last accepted plan's reset, from terminal() (empty before the first plan).
  const ResetTrajectory& reset() const { return reset_; }
  bool has_plan() const { return has_plan_; }
  // The collision check sees the plan at its samples and the reset at knots this many periods
  // apart, each with the bound of how far the joints stray until the next.
  static constexpr int kResetKnotPeriods = 4;
  // The most knots a checked path has: the start, T - 1 samples, the reset's knots.
  int max_path_knots() const { return segments_ + max_reset_knots_; }

 private:
  int segments_;
  double period_;
  std::vector<JointActionMapper> mappers_;
  std::vector<JerkTrajectoryPlanner> planners_;
  std::vector<JointSample> setpoints_;  // T x N, sample-major
  std::vector<JointSample> scratch_;    // one joint's T samples
  std::vector<MappedTarget> targets_;
  std::vector<MappedTarget> pending_targets_;
  std::vector<JointSample> pending_;  // T x N of the plan being made
  std::vector<double> reset_configuration_;
  ResetTrajectory reset_;
  ResetTrajectory pending_reset_;
  bool has_plan_ = false;
  robot::JointLimits limits_;
  int max_reset_knots_ = 0;
  int qp_iterations_ = 0;
  double qdd_tolerance_ = 0.0;   // the QP's tolerance in acceleration [../s^2]
  double jerk_tolerance_ = 0.0;  // and in jerk [../s^3]
  // The collision check: the path (start, T - 1 samples, then the reset at knots from the
  // terminal state) as knot-major positions and excursion bounds.
  bool CheckCollisions(std::span<const JointSample> start);
  std::vector<JointSample> reset_knots_;               // one joint's reset at its knots
  int ResetKnots(const ResetTrajectory& reset) const;  // knots 0 .. K, K kResetKnotPeriods
  std::unique_ptr<PathCollisionChecker> checker_;
  std::vector<double> path_positions_;
  std::vector<double> path_excursions_;
  CollisionCheckResult collision_check_;
};

}  // namespace ace::control
