#include "ace/sim/hit_planner.hpp"

#include <cmath>
#include <limits>

#include <Eigen/QR>

namespace ace::sim {

const char* ToString(HitPlanStatus status) {
  switch (status) {
    case HitPlanStatus::kPlanned:
      return "planned";
    case HitPlanStatus::kNoCrossing:
      return "the ball does not enter the strike window after bouncing on the robot's half";
    case HitPlanStatus::kNoStroke:
      return "no racket speed lands the ball at the target depth";
    case HitPlanStatus::kOutOfReach:
      return "the hitting pose is out of reach";
    case HitPlanStatus::kCollides:
      return "the hitting pose collides";
    case HitPlanStatus::kTooFast:
      return "the stroke needs a joint faster than max_velocity_fraction of its limit";
  }
  return "?";
}

StrikeWindow ParseStrikeWindow(const core::ConfigNode& section) {
  StrikeWindow w;
  w.far = section.Number("strike_x_far", core::NumberRange::Closed(-3.0, 0.0), "m");
  w.near = section.Number("strike_x_near", core::NumberRange::Closed(w.far, 0.0), "m");
  return w;
}

HitPlanner::HitPlanner(const physics::BallPredictor& predictor,
                       physics::RacketContactModel& racket_model,
                       const robot::RobotKinematics& kinematics, const robot::JointLimits& limits,
                       const robot::CollisionModel& collision, double collision_margin,
                       const RacketGeometry& racket)
    : predictor_(predictor),
      solver_(predictor, racket_model),
      kinematics_(kinematics),
      limits_(limits),
      collision_(collision),
      collision_margin_(collision_margin),
      racket_(racket),
      velocity_limits_(static_cast<Eigen::Index>(limits.size())) {
  for (std::size_t j = 0; j < limits.size(); ++j)
    velocity_limits_(static_cast<Eigen::Index>(j)) = limits.joints[j].velocity;
}

HitPlanner::HitPlanner(World& world)
    : HitPlanner(world.predictor(), world.racket_model(), world.kinematics(), world.limits(),
                 world.collision(), world.robot_config().collision_margin,
                 world.robot_config().racket) {}

HitPlanStatus HitPlanner::Plan(const physics::BallState& ball, double t, const HitRequest& request,
                               const robot::JointVector& seed, HitPlan& out, const Stroke* hint,
                               StrikeSolver::TiltScan* scan) {
  last_stroke_.reset();
  last_bounce_ = std::numeric_limits<double>::quiet_NaN();
  predictor_.Predict(ball, t, t + request.horizon, 0.002, prediction_);
  double t_bounce = request.bounced_at;
  if (std::isnan(t_bounce)) {
    const auto bounce = predictor_.Landing(prediction_, physics::TableHalf::kRobot);
    if (!bounce) return HitPlanStatus::kNoCrossing;
    t_bounce = last_bounce_ = bounce->t;
  }
  const auto crossing = HittingPoint(t_bounce, request.window);
  if (!crossing) return HitPlanStatus::kNoCrossing;

  const physics::BallState& at = crossing->state;
  const auto stroke =
      request.quick_search
          ? solver_.SolveQuickly(at, physics::TableHalf::kRobot, request.target, hint, scan)
          : solver_.Solve(at, physics::TableHalf::kRobot, request.target);
  if (!stroke) return HitPlanStatus::kNoStroke;
  last_stroke_ = stroke;

  // The face centre r + thickness/2 behind the ball's centre along the normal, handle up.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = FaceFrameHandleUp(stroke->normal);
  pose.translation() = crossing->state.p -
                       (predictor_.params().ball.radius + 0.5 * racket_.thickness) * stroke->normal;
  const robot::IkResult ik = kinematics_.InverseKinematics(pose, seed, limits_);
  if (!ik.converged) return HitPlanStatus::kOutOfReach;
  if (collision_.InCollision(ik.q, collision_margin_)) return HitPlanStatus::kCollides;
  // The racket's velocity: the stroke's speed along the normal, no rotation, by the pseudo-
  // inverse that minimises sum (qd_j / v_max_j)^2. The plain minimum norm mixes metres and
  // radians and loads the rails: it asked rail_x for up to 2.7 times its limit.
  Eigen::Matrix<double, 6, 1> twist;
  twist << stroke->racket_speed * stroke->normal, Eigen::Vector3d::Zero();
  const robot::RacketJacobian scaled = kinematics_.Jacobian(ik.q) * velocity_limits_.asDiagonal();
  const Eigen::VectorXd fraction = scaled.completeOrthogonalDecomposition().solve(twist);
  if (fraction.cwiseAbs().maxCoeff() > request.max_velocity_fraction)
    return HitPlanStatus::kTooFast;
  out.qd = velocity_limits_.cwiseProduct(fraction);
  out.q = ik.q;
  out.t_hit = crossing->t;
  out.t_bounce = t_bounce;
  out.stroke = *stroke;
  out.racket = pose;
  return HitPlanStatus::kPlanned;
}

std::optional<physics::TrajectorySample> HitPlanner::HittingPoint(
    double t_bounce, const StrikeWindow& window) const {
  // The highest of: where the ball enters the window (crosses `near`; or the prediction's first
  // sample, for a ball already inside), its apex inside it, and where it leaves (crosses `far`).
  // The crossings and the apex are found exactly rather than on the 2 ms samples, so that the
  // point moves smoothly from step to step as the prediction improves. All before the ball's
  // next contact (a second bounce on the robot's half ends the rally).
  double t_next = std::numeric_limits<double>::infinity();
  for (const physics::ContactEvent& e : prediction_.events) {
    if (e.t > t_bounce + 1e-9) {
      t_next = e.t;
      break;
    }
  }
  std::optional<physics::TrajectorySample> best;
  // `on_plane`: a crossing, on its plane by construction (its bisection ends a hair past it).
  const auto consider = [&](const std::optional<physics::TrajectorySample>& s, bool on_plane) {
    if (!s || s->t <= t_bounce || s->t >= t_next) return;
    const double x = s->state.p.x();
    if (!on_plane && (x > window.near || x < window.far)) return;
    if (!best || s->state.p.z() > best->state.p.z()) best = s;
  };
  consider(predictor_.FirstCrossingX(prediction_, window.near), true);
  consider(predictor_.FirstCrossingX(prediction_, window.far), true);
  const auto& samples = prediction_.samples;
  bool inside = false;  // a sample in the window seen
  for (std::size_t k = 0; k + 1 < samples.size(); ++k) {
    const physics::BallState& a = samples[k].state;
    const physics::BallState& b = samples[k + 1].state;
    if (samples[k].t <= t_bounce) continue;
    if (a.p.x() < window.far || a.v.x() >= 0.0 || samples[k + 1].t >= t_next) break;
    if (!inside && a.p.x() <= window.near) {
      inside = true;
      consider(samples[k], false);
    }
    if (a.v.z() > 0.0 && b.v.z() <= 0.0) {
      // vz linear between the samples: its zero.
      const double t = samples[k].t + prediction_.sample_dt * a.v.z() / (a.v.z() - b.v.z());
      if (const auto apex = predictor_.StateAt(prediction_, t)) consider({{t, *apex}}, false);
      break;
    }
  }
  return best;
}

}  // namespace ace::sim
