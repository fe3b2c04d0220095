// Which blob of a camera's mask is the ball (issue 4, deliverable 4): the outline a ball of known
// radius casts at a predicted position, the shape check of a blob against it (size, elongation,
// and how elliptic it is), and the choice among the blobs that pass. Nothing here allocates.
#pragma once

#include <cstddef>
#include <optional>
#include <span>

#include <Eigen/Core>

#include "ace/perception/camera_model.hpp"
#include "ace/perception/mask_blobs.hpp"

namespace ace::perception {

// The outline of a sphere of radius `radius` centred at a world point, as the camera sees it:
// the tangent cone of half-angle alpha = asin(radius / d) around the centre's ray, at angle
// theta from the optical axis, cuts the image plane in an ellipse of semi-axes
//   major = f sin(alpha) cos(alpha) / (cos^2 theta - sin^2 alpha)   (radially)
//   minor = f sin(alpha) / sqrt(cos^2 theta - sin^2 alpha)
// with f = sqrt(fx fy), both scaled by the distortion's local linear magnification at the
// centre's pixel (the square root of its Jacobian's determinant).
struct BallOutline {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // the centre's projection [px]
  double major = 0.0;                               // semi-axes [px]
  double minor = 0.0;
  double Radius() const;  // the radius of the circle of the same area, sqrt(major minor) [px]
};
// None when the sphere is not wholly in front of the camera (the cone reaches past 90 degrees).
std::optional<BallOutline> ProjectBallOutline(const CameraModel& camera,
                                              const Eigen::Vector3d& centre, double radius);

struct BallShapeLimits {
  // sqrt(area / pi) over the expected radius: the edge's segmentation noise and quantisation
  // change the area by a pixel's width around the outline.
  double min_radius_ratio = 0.75;
  double max_radius_ratio = 1.35;
  // The moment ellipse's major / minor over the expected one's (motion blur during the
  // exposure stretches the blob along the ball's image velocity).
  double max_elongation_ratio = 1.5;
  // area / (pi major minor) of the moment ellipse: 1 for an ellipse, 0.955 for a rectangle, less
  // for notched, ring or merged shapes.
  double min_fill = 0.85;
};

enum class BallShape : int { kBall = 0, kTooSmall, kTooLarge, kElongated, kNotElliptic };
inline constexpr int kBallShapeCount = 5;
const char* ToString(BallShape shape);

// Checks a blob against the outline expected for it. `radius` is the expected radius [px]
// (BallOutline::Radius) and `elongation` the expected major / minor.
BallShape CheckBallShape(const MaskBlob& blob, double radius, double elongation,
                         const BallShapeLimits& limits);

// Where a camera expects the ball: a predicted outline and a gate around its centre, or, before
// the tracker has the ball, anywhere with a radius in a range.
struct BallExpectation {
  std::optional<Eigen::Vector2d> pixel;  // none: the whole image
  double gate = 0.0;                     // the largest distance from `pixel` [px]
  double min_radius = 0.0;               // [px]
  double max_radius = 0.0;
  double elongation = 1.0;  // expected major / minor
  // The image's size: when set, a blob touching its edge is refused (the edge cuts the ball,
  // and the cut blob's centroid is off the ball's centre by up to half its radius).
  int width = 0;
  int height = 0;
};
BallExpectation ExpectationFromOutline(const BallOutline& outline, double gate);

// What the choice saw: blobs by shape verdict and those outside the gate.
struct BallCandidateCounts {
  std::size_t by_shape[kBallShapeCount] = {};
  std::size_t outside_gate = 0;
  std::size_t at_image_edge = 0;
};

// The blob that is the ball: among the blobs inside the gate, off the image's edge, whose shape
// passes (against the nearest radius of the expected range), the nearest to the predicted
// pixel, or without a prediction the largest. None when no blob passes.
std::optional<std::size_t> SelectBallCandidate(std::span<const MaskBlob> blobs,
                                               const BallExpectation& expectation,
                                               const BallShapeLimits& limits,
                                               BallCandidateCounts* counts = nullptr);

}  // namespace ace::perception
