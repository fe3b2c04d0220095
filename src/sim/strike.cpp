// Stroke search on the ball models.
#include "ace/sim/strike.hpp"

#include <cmath>

#include <Eigen/Geometry>

namespace ace::sim {

using physics::BallState;
using physics::TableHalf;

Eigen::Matrix3d FaceFrameHandleUp(const Eigen::Vector3d& normal) {
  Eigen::Matrix3d r;
  r.col(2) = normal;
  r.col(0) = (Eigen::Vector3d::UnitZ() - normal.z() * normal).normalized();
  r.col(1) = normal.cross(r.col(0));
  return r;
}

StrikeSolver::StrikeSolver(const physics::BallPredictor& predictor,
                           physics::RacketContactModel& racket_model)
    : predictor_(predictor), racket_model_(racket_model) {}

double StrikeSolver::LandingError(const BallState& ball, TableHalf striker,
                                  const Eigen::Vector3d& normal, double speed, double depth,
                                  BallState* after) {
  const physics::RacketPose racket{FaceFrameHandleUp(normal), speed * normal};
  const physics::ContactOutcome hit = racket_model_.Apply(ball.v, ball.w, racket);
  const BallState out{ball.p, hit.v, hit.w};
  if (after != nullptr) *after = out;
  if (predictor_.CheckStart(out)) return 1.0;
  predictor_.Predict(out, 0.0, kHorizon, kHorizon, scratch_);
  // The stroke's first contact decides: the far half's table (at some depth), the own half or
  // the net (short), the floor or nothing (long).
  if (scratch_.events.empty()) return 1.0;
  const physics::ContactEvent& first = scratch_.events.front();
  if (first.surface == physics::ContactSurface::kNet) return -1.0;
  if (first.surface != physics::ContactSurface::kTable) return 1.0;
  const bool far_half = (first.p.x() > 0.0) == (striker == TableHalf::kRobot);
  return far_half ? std::abs(first.p.x()) - depth : -1.0;
}

std::optional<Stroke> StrikeSolver::Solve(const BallState& ball, TableHalf striker,
                                          const StrikeTarget& target) {
  // The preferred tilt first, then tilts further from it on alternate sides.
  for (int k = 0; k <= 2 * kTiltSteps; ++k) {
    const double change = (k % 2 == 1 ? 1.0 : -1.0) * ((k + 1) / 2) * kTiltStep;
    if (auto stroke = SolveAtTilt(ball, striker, target, target.face_tilt + change)) return stroke;
  }
  return std::nullopt;
}

std::optional<Stroke> StrikeSolver::SolveAtTilt(const BallState& ball, TableHalf striker,
                                                const StrikeTarget& target, double tilt) {
  const Eigen::Vector2d aim = (target.landing - ball.p.head<2>()).normalized();
  const Eigen::Vector3d normal(std::cos(tilt) * aim.x(), std::cos(tilt) * aim.y(), std::sin(tilt));
  const double depth = std::abs(target.landing.x());
  double lo = kMinSpeed;
  double hi = kMaxSpeed;
  if (LandingError(ball, striker, normal, lo, depth, nullptr) > 0.0 ||
      LandingError(ball, striker, normal, hi, depth, nullptr) < 0.0) {
    return std::nullopt;
  }
  for (int i = 0; i < 50 && hi - lo > kSpeedTolerance; ++i) {
    const double mid = 0.5 * (lo + hi);
    (LandingError(ball, striker, normal, mid, depth, nullptr) < 0.0 ? lo : hi) = mid;
  }
  Stroke stroke;
  stroke.normal = normal;
  stroke.racket_speed = 0.5 * (lo + hi);
  LandingError(ball, striker, normal, stroke.racket_speed, depth, &stroke.after);
  return stroke;
}

}  // namespace ace::sim
