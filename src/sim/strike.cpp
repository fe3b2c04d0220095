// Stroke search on the ball models.
#include "ace/sim/strike.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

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

StrikeSolver::Face StrikeSolver::FaceFor(const BallState& ball, const StrikeTarget& target,
                                         double tilt) {
  const Eigen::Vector2d to_target = target.landing - ball.p.head<2>();
  const double aim = std::atan2(to_target.y(), to_target.x());
  return {aim, tilt, aim};
}

Eigen::Vector3d StrikeSolver::AimedNormal(const BallState& ball, Face& face, double speed,
                                          physics::ContactOutcome& hit) {
  const double aimed = face.aim;
  const double c = std::cos(face.tilt);
  const double s = std::sin(face.tilt);
  Eigen::Vector3d normal;
  // The outgoing heading's error for a normal's heading; wrapped to (-pi, pi].
  const auto heading_error = [&](double heading) {
    normal = {c * std::cos(heading), c * std::sin(heading), s};
    hit = racket_model_.Apply(ball.v, ball.w, {FaceFrameHandleUp(normal), speed * normal});
    if (hit.v.head<2>().squaredNorm() < 1e-6) return 0.0;  // straight up: no heading to correct
    return std::remainder(std::atan2(hit.v.y(), hit.v.x()) - aimed, 2.0 * std::numbers::pi);
  };
  // The normal's heading stays within kMaxHeadingTurn of the aim's.
  const auto clamp = [&](double heading) {
    return aimed + std::clamp(std::remainder(heading - aimed, 2.0 * std::numbers::pi),
                              -kMaxHeadingTurn, kMaxHeadingTurn);
  };
  // Secant steps from the last speed's heading; the first step assumes the outgoing heading
  // turns with the normal's one for one (a racket fast against the ball).
  double h0 = clamp(face.heading);
  double e0 = heading_error(h0);
  if (std::abs(e0) < kHeadingTolerance) return normal;
  double best_h = h0;
  double best_e = e0;
  double h1 = clamp(h0 - e0);
  double e1 = heading_error(h1);
  for (int i = 1; i < kHeadingIterations && std::abs(e1) >= kHeadingTolerance; ++i) {
    if (std::abs(e1) < std::abs(best_e)) {
      best_h = h1;
      best_e = e1;
    }
    const double slope = std::abs(h1 - h0) > 1e-12 ? (e1 - e0) / (h1 - h0) : 1.0;
    // A slope far from 1 or 2 (a still racket reflects, turning twice the normal's angle) is a
    // step across a discontinuity in the model (the ball grazing the face): give up there.
    if (slope < 0.2 || slope > 5.0) break;
    h0 = h1;
    e0 = e1;
    h1 = clamp(h1 - e1 / slope);
    e1 = heading_error(h1);
  }
  if (std::abs(e1) < kHeadingTolerance) {
    face.heading = h1;  // where the next speed starts
    return normal;
  }
  // Gave up: the best heading seen (normal and hit again for it); the next speed starts from the
  // aim again.
  if (std::abs(e1) > std::abs(best_e)) heading_error(best_h);
  face.heading = aimed;
  return normal;
}

double StrikeSolver::LandingError(const BallState& ball, TableHalf striker, Face& face,
                                  double speed, double depth, Stroke* stroke) {
  physics::ContactOutcome hit;
  const Eigen::Vector3d normal = AimedNormal(ball, face, speed, hit);
  const BallState out{ball.p, hit.v, hit.w};
  if (stroke != nullptr) *stroke = {normal, speed, out};
  if (predictor_.CheckStart(out)) return kLong;
  // The stroke's first contact decides: the far half's table (at some depth), the own half or
  // the net (short), the floor or nothing (long). The flight after it does not matter.
  BallState state = out;
  double t = 0.0;
  std::optional<physics::ContactEvent> contact;
  predictor_.AdvanceToContact(state, t, kHorizon, contact);
  if (!contact) return kLong;
  const physics::ContactEvent& first = *contact;
  if (first.surface == physics::ContactSurface::kNet) return kShort;
  if (first.surface != physics::ContactSurface::kTable) return kLong;
  const bool far_half = (first.p.x() > 0.0) == (striker == TableHalf::kRobot);
  return far_half ? std::abs(first.p.x()) - depth : kShort;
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

std::optional<Stroke> StrikeSolver::SolveQuickly(const BallState& ball, TableHalf striker,
                                                 const StrikeTarget& target, const Stroke* hint,
                                                 TiltScan* scan) {
  used_hint_ = false;
  if (hint != nullptr) {
    if (auto stroke = SolveNear(ball, striker, target, *hint)) {
      used_hint_ = true;
      if (scan != nullptr) scan->next = 0;
      return stroke;
    }
  }
  constexpr int kTilts = 2 * kTiltSteps + 1;
  int k = scan != nullptr ? scan->next : 0;
  const int budget = scan != nullptr ? scan->per_call : kTilts;
  for (int tried = 0; tried < budget && k < kTilts; ++tried, ++k) {
    const double change = (k % 2 == 1 ? 1.0 : -1.0) * ((k + 1) / 2) * kTiltStep;
    if (auto stroke = SolveAtTilt(ball, striker, target, target.face_tilt + change, true)) {
      if (scan != nullptr) scan->next = 0;
      return stroke;
    }
  }
  // Where the next call goes on; after the last tilt, from the first again.
  if (scan != nullptr) scan->next = k < kTilts ? k : 0;
  return std::nullopt;
}

std::optional<Stroke> StrikeSolver::SolveNear(const BallState& ball, TableHalf striker,
                                              const StrikeTarget& target, const Stroke& hint) {
  // The hint's tilt, aimed at the target from where this ball is; its heading to start from.
  Face face = FaceFor(ball, target, std::asin(std::clamp(hint.normal.z(), -1.0, 1.0)));
  face.heading = std::atan2(hint.normal.y(), hint.normal.x());  // corrected for a nearby ball
  const double depth = std::abs(target.landing.x());
  double lo = std::max(kMinSpeed, hint.racket_speed - kHintBracket);
  double hi = std::min(kMaxSpeed, hint.racket_speed + kHintBracket);
  double f_lo = LandingError(ball, striker, face, lo, depth, nullptr);
  double f_hi = LandingError(ball, striker, face, hi, depth, nullptr);
  // Short at lo, long at hi; otherwise the bracket walks towards the sign change, doubling.
  double width = hi - lo;
  for (int i = 0; i < kHintExpansions && !(f_lo < 0.0 && f_hi > 0.0); ++i) {
    width *= 2.0;
    if (f_lo >= 0.0 && lo > kMinSpeed) {
      hi = lo;
      f_hi = f_lo;
      lo = std::max(kMinSpeed, lo - width);
      f_lo = LandingError(ball, striker, face, lo, depth, nullptr);
    } else if (f_hi <= 0.0 && hi < kMaxSpeed) {
      lo = hi;
      f_lo = f_hi;
      hi = std::min(kMaxSpeed, hi + width);
      f_hi = LandingError(ball, striker, face, hi, depth, nullptr);
    } else {
      break;
    }
  }
  if (!(f_lo < 0.0 && f_hi > 0.0)) return std::nullopt;
  return Close(ball, striker, face, depth, lo, hi, f_lo, f_hi);
}

std::optional<Stroke> StrikeSolver::Close(const BallState& ball, TableHalf striker, Face face,
                                          double depth, double lo, double hi, double f_lo,
                                          double f_hi) {
  Stroke stroke;
  double f = 1.0;
  int side = 0;  // which end stayed last time (Illinois: halve its value when it stays again)
  for (int i = 0; i < 40; ++i) {
    // Regula falsi between two landings; bisection while an end did not land (its error is a
    // marker, not a distance, and the error may jump between them).
    const bool landings = std::abs(f_lo) < kLandingBound && std::abs(f_hi) < kLandingBound;
    const double speed = landings ? (lo * f_hi - hi * f_lo) / (f_hi - f_lo) : 0.5 * (lo + hi);
    f = LandingError(ball, striker, face, speed, depth, &stroke);
    if (std::abs(f) < kDepthTolerance || hi - lo < kSpeedTolerance) break;
    // Still no landing at either end this close: a jump (the net's edge), not a stroke.
    if (hi - lo < kJumpWidth && std::abs(f) >= kLandingBound) break;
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
  // A bracket around a jump (the net's edge, the floor beyond a ball that clips the table's
  // end) closes without a landing there.
  if (std::abs(f) > kLandingCheck) return std::nullopt;
  return stroke;
}

std::optional<Stroke> StrikeSolver::SolveAtTilt(const BallState& ball, TableHalf striker,
                                                const StrikeTarget& target, double tilt,
                                                bool regula_falsi) {
  Face face = FaceFor(ball, target, tilt);
  const double depth = std::abs(target.landing.x());
  double lo = kMinSpeed;
  double hi = kMaxSpeed;
  const double f_lo = LandingError(ball, striker, face, lo, depth, nullptr);
  if (f_lo > 0.0) return std::nullopt;
  const double f_hi = LandingError(ball, striker, face, hi, depth, nullptr);
  if (f_hi < 0.0) return std::nullopt;
  if (regula_falsi) return Close(ball, striker, face, depth, lo, hi, f_lo, f_hi);
  for (int i = 0; i < 50 && hi - lo > kSpeedTolerance; ++i) {
    const double mid = 0.5 * (lo + hi);
    (LandingError(ball, striker, face, mid, depth, nullptr) < 0.0 ? lo : hi) = mid;
  }
  // A bracket around a jump (the net's edge, the floor beyond a ball that clips the table's
  // end) closes without a landing there: no stroke at this tilt.
  Stroke stroke;
  const double error = LandingError(ball, striker, face, 0.5 * (lo + hi), depth, &stroke);
  if (std::abs(error) > kLandingCheck) return std::nullopt;
  return stroke;
}

}  // namespace ace::sim
