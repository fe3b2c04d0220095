// The simulated cameras' detection masks (issue 4, deliverable 3): what each camera's FPGA would
// segment as foreground for the ball in flight. The ball's exact image through the camera model
// (the outline of a sphere, an ellipse off the optical axis, through the lens distortion),
// swept over the exposure (motion blur), with noise at its edge, hidden where the robot or the
// racket is in front of it, and false blobs elsewhere in the image. docs/perception.md,
// "Rendered masks", gives the model exactly.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ace/core/config.hpp"
#include "ace/core/random.hpp"
#include "ace/perception/camera_model.hpp"
#include "ace/perception/mask_packet.hpp"
#include "ace/robot/collision.hpp"

namespace ace::sim {

// The stream of camera k's mask noise: core::Rng(seed).Fork(kCameraMaskStream + k).
inline constexpr std::uint64_t kCameraMaskStream = 100;

struct CameraMaskParams {
  double exposure = 0.0002;  // the ball moves over this during a frame's exposure [s]
  // The segmentation threshold's jitter, as a standard deviation of where the edge falls across
  // the outline [px], independent per pixel.
  double edge_noise = 0.3;
  // False blobs per camera and frame (Poisson), each a digitised ellipse anywhere on the image,
  // of mean radius in [false_blob_min_radius, false_blob_max_radius] and axis ratio up to 3.
  double false_blobs = 0.1;
  double false_blob_min_radius = 1.0;  // [px]
  double false_blob_max_radius = 6.0;  // [px]
};

// What can hide the ball from a camera: shapes in the world frame. The racket's blade is a
// disc.
struct RacketDisc {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit
  double radius = 0.0;
};
struct CameraOccluders {
  std::span<const robot::Capsule> capsules;
  std::span<const robot::Box> boxes;
  std::span<const RacketDisc> discs;
};

// Renders the masks of a fixed set of cameras. Each camera draws its noise from its own stream,
// so a camera's masks do not depend on the others'. Not thread-safe.
class CameraMaskRenderer {
 public:
  // Throws std::invalid_argument for negative or non-finite parameters, or a false-blob radius
  // range that is empty.
  CameraMaskRenderer(std::vector<perception::CameraModel> cameras, const CameraMaskParams& params,
                     std::uint64_t seed);

  const std::vector<perception::CameraModel>& cameras() const { return cameras_; }

  // Camera `camera`'s mask for a ball of `radius` at `p` moving with `v` at the exposure's
  // mid-point: its runs, ordered by row and column and maximal (no two touch in a row), into
  // `runs` (replaced).
  void Render(std::size_t camera, const Eigen::Vector3d& p, const Eigen::Vector3d& v, double radius,
              const CameraOccluders& occluders, std::vector<perception::MaskRun>& runs);

 private:
  void RenderBall(const perception::CameraModel& camera, core::Rng& rng, const Eigen::Vector3d& p,
                  const Eigen::Vector3d& v, double radius, const CameraOccluders& occluders);
  void RenderFalseBlobs(const perception::CameraModel& camera, core::Rng& rng);

  std::vector<perception::CameraModel> cameras_;
  CameraMaskParams params_;
  std::vector<core::Rng> rngs_;
  std::vector<perception::MaskRun> scratch_;
};

// The `sim.cameras` section: the simulated rig and its masks, recorded by `ace-tool sim run
// --render cameras` (docs/configuration.md).
struct CameraMasksConfig {
  std::string calibration;  // directory of cam*.yaml, relative to the working directory
  double period = 0.005;    // between triggers, on the command-period grid [s]
  double latency = 0.003;   // from the exposure's mid-point to the datagrams' arrival [s]
  std::size_t max_datagram = perception::kDefaultMaskDatagramBytes;  // [bytes]
  CameraMaskParams masks;
};
// Throws core::ConfigError naming the key.
CameraMasksConfig ParseCameraMasksConfig(const core::ConfigNode& cameras);

// Sorts runs by row and column and merges those that overlap or touch in a row, in place.
void NormaliseRuns(std::vector<perception::MaskRun>& runs);

}  // namespace ace::sim
