// Multi-camera calibration by bundle adjustment (issue 4, deliverable 7): from a ball's pixels in
// many frames as it is moved through the volume, the cameras' poses (and optionally their focal
// lengths, principal points and radial distortion) and the ball's positions that best explain
// the pixels, starting from the placement's rig, solved with Ceres. Cameras held fixed define
// the world frame and the scale (a ball alone carries no scale: at least two fixed cameras, the
// surveyed ones). docs/perception.md, "Calibration".
#pragma once

#include <cstdint>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "ace/perception/camera_model.hpp"

namespace ace::perception {

// One ball centre seen by one camera in one frame.
struct BallObservation {
  std::uint64_t frame = 0;
  int camera_id = 0;
  double u = 0.0;  // [px]
  double v = 0.0;
};

// Reads a CSV of `frame,camera_id,u,v` rows after a header line of exactly those names. Throws
// std::runtime_error naming the file, the line and what was expected.
std::vector<BallObservation> ReadBallObservations(const std::filesystem::path& path);
void WriteBallObservations(const std::filesystem::path& path,
                           const std::vector<BallObservation>& observations);

struct RigCalibrationSettings {
  std::set<int> fixed_cameras;  // ids held at their starting pose (at least two)
  bool intrinsics = false;      // also fx = fy, cx, cy, k1, k2 of the free cameras
  double huber = 1.0;           // the robust loss's scale [px]
  int max_iterations = 100;
};

struct CameraResidual {
  int camera_id = 0;
  std::size_t observations = 0;
  double rms_before = 0.0;  // reprojection error at the start, points triangulated [px]
  double rms_after = 0.0;
};

struct RigCalibrationResult {
  std::vector<CameraCalibration> cameras;  // the solved rig, in the starting rig's order
  std::vector<CameraResidual> residuals;   // per camera
  std::size_t frames = 0;                  // frames triangulated and adjusted
  std::size_t frames_dropped = 0;          // seen by fewer than two cameras, or no consensus
  int iterations = 0;
  std::string report;  // Ceres' brief report
};

// Throws std::invalid_argument for fewer than two fixed cameras or a fixed id not in the rig,
// and std::runtime_error when fewer than 10 frames can be triangulated.
RigCalibrationResult CalibrateRig(const std::vector<CameraCalibration>& start,
                                  const std::vector<BallObservation>& observations,
                                  const RigCalibrationSettings& settings);

}  // namespace ace::perception
