// The joint state that strikes a predicted ball: where it is highest in the strike window after
// its bounce on the robot's half, the stroke that lands it at a target (StrikeSolver), the racket
// pose there by inverse kinematics, and the joint velocities that give the racket the stroke's
// velocity. The scripted robot plans its swing from it once per episode; the model-based striker
// (policy module) re-plans it every policy step from the tracker's estimate.
#pragma once

#include <cmath>
#include <limits>
#include <optional>

#include "ace/core/config.hpp"
#include "ace/physics/predictor.hpp"
#include "ace/robot/collision.hpp"
#include "ace/robot/kinematics.hpp"
#include "ace/sim/strike.hpp"
#include "ace/sim/world.hpp"

namespace ace::sim {

enum class HitPlanStatus : int {
  kPlanned = 0,
  kNoCrossing,  // the ball does not enter the strike window after bouncing on the robot's half
  kNoStroke,    // no racket speed at any tilt lands the ball at the target depth
  kOutOfReach,  // the inverse kinematics does not reach the hitting pose within the limits
  kCollides,    // the hitting pose comes closer than the margin to the robot or the court
  kTooFast,     // the stroke's joint velocities exceed max_velocity_fraction of a limit
};
inline constexpr int kHitPlanStatusCount = 6;
const char* ToString(HitPlanStatus status);

// Where the robot meets the ball: after its bounce on the robot's half, where the ball is highest
// while between the planes x = far and x = near (the apex when it is inside: the most room above
// the net, the slowest vertical motion); far == near is a fixed strike plane.
struct StrikeWindow {
  double near = -1.3;  // [m]
  double far = -2.1;   // [m], <= near
};
// strike_x_near and strike_x_far of a robot's section.
StrikeWindow ParseStrikeWindow(const core::ConfigNode& section);

struct HitPlan {
  double t_hit = 0.0;     // when the ball is at the hitting point [s]
  double t_bounce = 0.0;  // its bounce on the robot's half before (predicted, or as requested)
  Stroke stroke;
  Eigen::Isometry3d racket = Eigen::Isometry3d::Identity();  // the racket pose at the hit
  robot::JointVector q;                                      // [m] or [rad]
  robot::JointVector qd;                                     // [m/s] or [rad/s]
};

struct HitRequest {
  StrikeWindow window;
  StrikeTarget target;
  double horizon = 3.0;  // predicted flight looked at [s]
  // The ball has bounced on the robot's half already, at this time [s] (NaN: not yet, the
  // prediction must have the bounce before the hitting point).
  double bounced_at = std::numeric_limits<double>::quiet_NaN();
  // The stroke by StrikeSolver::SolveQuickly (from the hint Plan() is given) rather than
  // Solve() (the scripted robot's).
  bool quick_search = false;
  // The largest |qd_j| / velocity limit the stroke may ask (infinity: unchecked).
  double max_velocity_fraction = std::numeric_limits<double>::infinity();
};

// Not thread-safe (the solver's and the predictor's buffers): one per thread. The parts are
// borrowed and must outlive the planner.
class HitPlanner {
 public:
  HitPlanner(const physics::BallPredictor& predictor, physics::RacketContactModel& racket_model,
             const robot::RobotKinematics& kinematics, const robot::JointLimits& limits,
             const robot::CollisionModel& collision, double collision_margin,
             const RacketGeometry& racket);
  // The world's own parts.
  explicit HitPlanner(World& world);

  // Plans the hit for `ball` at time t; the inverse kinematics starts from `seed`, a quick
  // stroke search from `hint` when given (the last step's stroke) and, with `scan`, over a
  // part of the tilts (StrikeSolver::SolveQuickly). On kPlanned `out` holds the plan;
  // otherwise it is unchanged.
  HitPlanStatus Plan(const physics::BallState& ball, double t, const HitRequest& request,
                     const robot::JointVector& seed, HitPlan& out, const Stroke* hint = nullptr,
                     StrikeSolver::TiltScan* scan = nullptr);

  // The stroke the last Plan() found, also when the pose then failed (out of reach, collides,
  // too fast): the next search's hint for the same ball.
  const std::optional<Stroke>& last_stroke() const { return last_stroke_; }
  // The bounce on the robot's half in the last Plan()'s prediction (NaN: none, or told).
  double last_bounce() const { return last_bounce_; }

 private:
  // Where the predicted ball is highest in the window after t_bounce (a fixed plane: where it
  // crosses it).
  std::optional<physics::TrajectorySample> HittingPoint(double t_bounce,
                                                        const StrikeWindow& window) const;

  const physics::BallPredictor& predictor_;
  StrikeSolver solver_;
  const robot::RobotKinematics& kinematics_;
  const robot::JointLimits& limits_;
  const robot::CollisionModel& collision_;
  double collision_margin_;
  RacketGeometry racket_;
  Eigen::VectorXd velocity_limits_;  // per joint, the weights of the joint velocities
  physics::Trajectory prediction_;
  std::optional<Stroke> last_stroke_;
  double last_bounce_ = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace ace::sim
