// The ball's expected outline, the shape check and the candidate choice.
#include "ace/perception/ball_candidates.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/LU>

namespace ace::perception {

double BallOutline::Radius() const {
  return std::sqrt(major * minor);
}

std::optional<BallOutline> ProjectBallOutline(const CameraModel& camera,
                                              const Eigen::Vector3d& centre, double radius) {
  const Eigen::Vector3d c = camera.ToCamera(centre);
  const double d = c.norm();
  if (!(d > radius) || !(c.z() > 0.0)) return std::nullopt;
  const double sin_alpha = radius / d;
  const double cos_alpha = std::sqrt(1.0 - sin_alpha * sin_alpha);
  const double cos_theta = c.z() / d;
  const double denominator = cos_theta * cos_theta - sin_alpha * sin_alpha;
  if (!(denominator > 0.0)) return std::nullopt;  // the cone reaches the image plane's horizon
  // (Project refuses a centre beyond the model's one-to-one range, where the distortion folds)
  const auto pixel = camera.Project(centre);
  if (!pixel) return std::nullopt;
  const Eigen::Vector2d n = c.head<2>() / c.z();
  const Eigen::Matrix3d& k = camera.calibration().camera_matrix;
  const double magnification =
      std::sqrt(std::abs(camera.DistortionJacobian(n).determinant()) / (k(0, 0) * k(1, 1)));
  const double f = std::sqrt(k(0, 0) * k(1, 1)) * magnification;
  BallOutline outline;
  outline.pixel = *pixel;
  outline.major = f * sin_alpha * cos_alpha / denominator;
  outline.minor = f * sin_alpha / std::sqrt(denominator);
  return outline;
}

const char* ToString(BallShape shape) {
  switch (shape) {
    case BallShape::kBall:
      return "ball";
    case BallShape::kTooSmall:
      return "too small";
    case BallShape::kTooLarge:
      return "too large";
    case BallShape::kElongated:
      return "elongated";
    case BallShape::kNotElliptic:
      return "not elliptic";
  }
  return "unknown";
}

BallShape CheckBallShape(const MaskBlob& blob, double radius, double elongation,
                         const BallShapeLimits& limits) {
  const double blob_radius = std::sqrt(blob.area / M_PI);
  if (blob_radius < limits.min_radius_ratio * radius) return BallShape::kTooSmall;
  if (blob_radius > limits.max_radius_ratio * radius) return BallShape::kTooLarge;
  const MomentEllipse e = FitMomentEllipse(blob);
  if (!(e.major <= limits.max_elongation_ratio * elongation * e.minor)) {
    return BallShape::kElongated;
  }
  if (blob.area < limits.min_fill * M_PI * e.major * e.minor) return BallShape::kNotElliptic;
  return BallShape::kBall;
}

BallExpectation ExpectationFromOutline(const BallOutline& outline, double gate) {
  BallExpectation e;
  e.pixel = outline.pixel;
  e.gate = gate;
  e.min_radius = e.max_radius = outline.Radius();
  e.elongation = outline.major / outline.minor;
  return e;
}

std::optional<std::size_t> SelectBallCandidate(std::span<const MaskBlob> blobs,
                                               const BallExpectation& expectation,
                                               const BallShapeLimits& limits,
                                               BallCandidateCounts* counts) {
  std::optional<std::size_t> best;
  double best_key = 0.0;
  for (std::size_t i = 0; i < blobs.size(); ++i) {
    const MaskBlob& blob = blobs[i];
    double distance = 0.0;
    if (expectation.pixel) {
      distance = std::hypot(blob.u - expectation.pixel->x(), blob.v - expectation.pixel->y());
      if (!(distance <= expectation.gate)) {
        if (counts) ++counts->outside_gate;
        continue;
      }
    }
    if (expectation.width > 0 &&
        (blob.min_column == 0 || blob.min_row == 0 || blob.max_column + 1 >= expectation.width ||
         blob.max_row + 1 >= expectation.height)) {
      if (counts) ++counts->at_image_edge;
      continue;
    }
    const double blob_radius = std::sqrt(blob.area / M_PI);
    const double radius = std::clamp(blob_radius, expectation.min_radius, expectation.max_radius);
    const BallShape shape = CheckBallShape(blob, radius, expectation.elongation, limits);
    if (counts) ++counts->by_shape[static_cast<int>(shape)];
    if (shape != BallShape::kBall) continue;
    // Nearest to the prediction, or without one the largest.
    const double key = expectation.pixel ? distance : -static_cast<double>(blob.area);
    if (!best || key < best_key) {
      best = i;
      best_key = key;
    }
  }
  return best;
}

}  // namespace ace::perception
