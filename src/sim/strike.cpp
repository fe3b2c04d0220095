// Stroke search on the ball models.
#include "ace/sim/strike.hpp"

#include <algorithm>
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

namespace {

// The face normal turned towards the aimed landing point and tilted up by `tilt`.
Eigen::Vector3d FaceNormal(const BallState& ball, const StrikeTarget& target, double tilt) {
  const Eigen::Vector2d aim = (target.landing - ball.p.head<2>()).normalized();
  return {std::cos(tilt) * aim.x(), std::cos(tilt) * aim.y(), std::sin(tilt)};
}

}  // namespace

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
  // The stroke's first contact decides: the far half's table (at some depth), the own half or
  // the net (short), the floor or nothing (long). The flight after it does not matter.
  BallState state = out;
  double t = 0.0;
  std::optional<physics::ContactEvent> contact;
  predictor_.AdvanceToContact(state, t, kHorizon, contact);
  if (!contact) return 1.0;
  const physics::ContactEvent& first = *contact;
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

std::optional<Stroke> StrikeSolver::Solve(const BallState& ball, TableHalf striker,
                                          const StrikeTarget& target, const Stroke& hint) {
  // The hint's tilt, turned towards the target from where this ball is.
  const Eigen::Vector3d normal =
      FaceNormal(ball, target, std::asin(std::clamp(hint.normal.z(), -1.0, 1.0)));
  const double depth = std::abs(target.landing.x());
  double lo = std::max(kMinSpeed, hint.racket_speed - kHintBracket);
  double hi = std::min(kMaxSpeed, hint.racket_speed + kHintBracket);
  double f_lo = LandingError(ball, striker, normal, lo, depth, nullptr);
  double f_hi = LandingError(ball, striker, normal, hi, depth, nullptr);
  // Short at lo, long at hi; otherwise the bracket walks towards the sign change, doubling.
  double width = hi - lo;
  for (int i = 0; i < kHintExpansions && !(f_lo < 0.0 && f_hi > 0.0); ++i) {
    width *= 2.0;
    if (f_lo >= 0.0 && lo > kMinSpeed) {
      hi = lo;
      f_hi = f_lo;
      lo = std::max(kMinSpeed, lo - width);
      f_lo = LandingError(ball, striker, normal, lo, depth, nullptr);
    } else if (f_hi <= 0.0 && hi < kMaxSpeed) {
      lo = hi;
      f_lo = f_hi;
      hi = std::min(kMaxSpeed, hi + width);
      f_hi = LandingError(ball, striker, normal, hi, depth, nullptr);
    } else {
      break;
    }
  }
  if (!(f_lo < 0.0 && f_hi > 0.0)) return Solve(ball, striker, target);
  double speed = 0.5 * (lo + hi);
  int side = 0;  // which end stayed last time (Illinois: halve its value when it stays again)
  for (int i = 0; i < 30; ++i) {
    speed = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
    const double f = LandingError(ball, striker, normal, speed, depth, nullptr);
    if (std::abs(f) < kDepthTolerance || hi - lo < kSpeedTolerance) break;
    if (f < 0.0) {
      lo = speed;
      f_lo = f;
      if (side == -1) f_hi *= 0.5;
      side = -1;
    } else {
      hi = speed;
      f_hi = f;
      if (side == 1) f_lo *= 0.5;
      side = 1;
    }
  }
  Stroke stroke;
  stroke.normal = normal;
  stroke.racket_speed = speed;
  // A bracket around a jump (the net's edge, say) closes without a landing there.
  if (std::abs(LandingError(ball, striker, normal, speed, depth, &stroke.after)) > kLandingCheck) {
    return Solve(ball, striker, target);
  }
  return stroke;
}

std::optional<Stroke> StrikeSolver::SolveAtTilt(const BallState& ball, TableHalf striker,
                                                const StrikeTarget& target, double tilt) {
  const Eigen::Vector3d normal = FaceNormal(ball, target, tilt);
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
  // A bracket around a jump (the net's edge, the floor beyond a ball that clips the table's
  // end) closes without a landing there: no stroke at this tilt.
  const double error =
      LandingError(ball, striker, normal, stroke.racket_speed, depth, &stroke.after);
  if (std::abs(error) > kLandingCheck) return std::nullopt;
  return stroke;
}

}  // namespace ace::sim
