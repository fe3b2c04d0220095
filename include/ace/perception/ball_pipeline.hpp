// The perception thread's work on one assembled frame (issue 4): for every camera's mask, the
// blobs and the ball among them (gated around the tracker's predicted outline, or anywhere when
// there is no prediction or the gate found too few views), the triangulation of the chosen
// centres, and the tracker's update. Everything it needs is allocated at construction.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "ace/core/config.hpp"
#include "ace/perception/ball_candidates.hpp"
#include "ace/perception/ball_tracker.hpp"
#include "ace/perception/camera_model.hpp"
#include "ace/perception/frame_assembler.hpp"
#include "ace/perception/mask_blobs.hpp"
#include "ace/perception/triangulator.hpp"

namespace ace::perception {

struct BallPipelineSettings {
  double ball_radius = 0.02;  // [m]
  double gate = 30.0;         // around the predicted centre [px]
  // Without a prediction: the radii a ball can have in the rig's images [px].
  double acquisition_min_radius = 2.0;
  double acquisition_max_radius = 60.0;
  double pixel_sigma = 0.3;  // of a detected centre, per axis [px]
  std::uint32_t max_runs_per_mask = 4096;
  BallShapeLimits shape;
  TriangulatorSettings triangulator;
  BallTrackerSettings tracker;
};

struct BallFrameResult {
  double t = 0.0;            // the frame's exposure time [s]
  std::size_t views = 0;     // cameras whose ball was found
  bool acquisition = false;  // searched without the prediction's gate
  TriangulationStatus status = TriangulationStatus::kTooFewViews;
  TriangulatedPoint point;            // with kOk
  std::optional<TrackUpdate> update;  // when a point went to the tracker
};

struct BallPipelineCounts {
  std::uint64_t frames = 0;
  std::uint64_t by_status[kTriangulationStatusCount] = {};
  std::uint64_t acquisitions = 0;
  std::uint64_t overflowed_masks = 0;  // more runs than the blob extractor's capacity
  BallCandidateCounts candidates;
};

// The `perception` section's rig and pipeline (docs/configuration.md).
struct PerceptionConfig {
  std::string calibration;  // directory of the rig's cam*.yaml, relative to the working directory
  std::int64_t deadline_ns = 1'000'000;  // the frame assembler's
  BallPipelineSettings pipeline;
};
// Reads `calibration` and `pipeline` of the `perception` node (not `placement`). Throws
// core::ConfigError naming the key.
PerceptionConfig ParsePerceptionConfig(const core::ConfigNode& perception);

class BallPipeline {
 public:
  // `cameras` in the order of the frame assembler's camera ids.
  BallPipeline(std::vector<CameraModel> cameras, const physics::PhysicsParams& physics,
               const BallPipelineSettings& settings);

  // One frame, its exposure at time t [s] (the tracker's clock). The result stays valid until
  // the next call. Does not allocate.
  const BallFrameResult& Process(const AssembledFrame& frame, double t);

  BallTracker& tracker() { return tracker_; }
  const BallTracker& tracker() const { return tracker_; }
  const BallPipelineCounts& counts() const { return counts_; }
  const std::vector<CameraModel>& cameras() const { return cameras_; }

 private:
  // The views found in the frame; with `predicted` gated around its outlines.
  std::size_t FindViews(const AssembledFrame& frame, const Eigen::Vector3d* predicted);

  std::vector<CameraModel> cameras_;
  BallPipelineSettings settings_;
  BallTracker tracker_;
  MaskBlobExtractor extractor_;
  std::vector<TriangulationView> views_;
  BallFrameResult result_;
  BallPipelineCounts counts_;
};

}  // namespace ace::perception
