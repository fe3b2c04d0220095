// The ball's 3D position from its pixels in several cameras (issue 4, deliverable 5): the linear
// N-view DLT on undistorted coordinates, Gauss-Newton refinement of the reprojection error in
// pixels through the full camera model, consensus over views against wrong detections, and the
// covariance of the point from the refinement's normal equations. docs/perception.md gives the
// equations and the choice of Gauss-Newton over Ceres. Does not allocate.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include <Eigen/Core>

#include "ace/perception/camera_model.hpp"

namespace ace::perception {

inline constexpr int kMaxTriangulationViews = 32;

struct TriangulationView {
  const CameraModel* camera = nullptr;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // the detected centre [px]
  double sigma = 0.5;                               // its standard deviation per axis [px]
};

struct TriangulatorSettings {
  // A view agrees with a point when the point reprojects within this of its pixel [px].
  double inlier_threshold = 2.0;
  int max_iterations = 10;  // Gauss-Newton
  // Gauss-Newton stops when a step is below this [m].
  double step_tolerance = 1e-9;
};

enum class TriangulationStatus : int {
  kOk = 0,
  kTooFewViews,  // fewer than two views given
  kNoConsensus,  // no two views agree on a point in front of both
  kDegenerate,   // the agreeing views' rays are (nearly) parallel
};
inline constexpr int kTriangulationStatusCount = 4;
const char* ToString(TriangulationStatus status);

struct TriangulatedPoint {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();           // [m]
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // of p, from the views' sigmas [m^2]
  std::uint32_t inliers = 0;                             // bit i: view i agrees
  int inlier_count = 0;
  double rms = 0.0;  // of the inliers' reprojection errors [px]
  int iterations = 0;
  std::array<double, kMaxTriangulationViews> errors{};  // each view's reprojection error [px]
};

// Triangulates from up to kMaxTriangulationViews views (more are ignored). `out` is written
// only with kOk.
TriangulationStatus Triangulate(std::span<const TriangulationView> views,
                                const TriangulatorSettings& settings, TriangulatedPoint& out);

}  // namespace ace::perception
