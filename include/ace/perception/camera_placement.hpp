// Where to mount the rig's cameras (issue 4, deliverable 2): CMA-ES over each camera's lens,
// mounting height and aim, the cameras on configured towers, maximising the coverage of the
// playing volume (rig_coverage.hpp). `ace-tool calib place` runs it and writes the calibration
// files. docs/perception.md, "Camera placement".
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ace/core/config.hpp"
#include "ace/perception/camera_model.hpp"
#include "ace/perception/cmaes.hpp"
#include "ace/perception/rig_coverage.hpp"

namespace ace::perception {

struct PlacementTower {
  std::string name;
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  // on the floor, world frame [m]
  int cameras = 0;                                     // mounted on it
};

struct PlacementConfig {
  std::vector<PlacementTower> towers;
  std::vector<double> focal_lengths_mm;  // the lenses to choose from
  double pixel_size_um = 3.45;
  int width = 1440;  // [px]
  int height = 1080;
  double min_height = 1.0;  // mounting heights on a tower, above the floor [m]
  double max_height = 4.0;
  CoverageRequirement need;
  double search_spacing = 0.2;  // the volume's grid during the search [m]
  double report_spacing = 0.1;  // and for the final report
  int max_evaluations = 6000;
  std::uint64_t seed = 1;
};

// perception.placement of the configuration (config/default.yaml).
PlacementConfig ParsePlacementConfig(const core::ConfigNode& node);

struct PlacementResult {
  std::vector<CameraCalibration> cameras;  // cam0 .. (tower by tower), without distortion
  CoverageReport report;                   // on the report grid
  CmaesResult search;
};

// Runs the search. Five variables per camera, each scaled to [0, 1] so that one sigma suits
// all: the mounting height, the aim point (over the volume grown by 0.5 m) and the lens, whose
// index in the list of L lenses is floor(L v) of its variable v. Deterministic for a seed.
PlacementResult PlaceCameras(const PlacementConfig& config);

}  // namespace ace::perception
