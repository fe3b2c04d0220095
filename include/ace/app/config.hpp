// The whole configuration of an Ace process: the built-in config/default.yaml, an optional
// file layered on it (--config) and single-value overrides (--set), read into typed structs.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ace/app/daemon_config.hpp"
#include "ace/core/config.hpp"
#include "ace/io/mcap_writer.hpp"
#include "ace/perception/ball_pipeline.hpp"
#include "ace/perception/camera_placement.hpp"
#include "ace/physics/params.hpp"
#include "ace/policy/model_based_striker.hpp"
#include "ace/robot/joint_dynamics.hpp"
#include "ace/robot/joint_limits.hpp"
#include "ace/sim/camera_masks.hpp"
#include "ace/sim/episode.hpp"
#include "ace/sim/gcs_event_cameras.hpp"
#include "ace/sim/sensor_models.hpp"
#include "ace/sim/shots.hpp"
#include "ace/spin/gaze.hpp"
#include "ace/spin/spin_config.hpp"

namespace ace::app {

struct DemoConfig {
  std::string output;
  double duration = 0.0;       // [s]
  double sample_period = 0.0;  // [s]
  std::array<double, 3> start_p{}, start_v{}, start_w{};
  double strike_plane_x = 0.0;  // [m]
  double target_depth = 0.0;    // [m]
  double target_y = 0.0;        // [m]
  double face_tilt_deg = 0.0;   // [deg]
  int max_strikes = 0;
};

struct AceConfig {
  physics::PhysicsParams physics;
  robot::JointDynamicsConfig joint_dynamics;
  robot::JointLimits joint_limits;
  sim::SensorModelsConfig sim;
  sim::ShotSamplingConfig shots;
  sim::SimConfig world;                   // the simulated robot, episodes, rewards, scripted robot
  sim::CameraMasksConfig cameras;         // the simulated rig's masks (sim run --render cameras)
  sim::EventCamerasConfig event_cameras;  // the GCS event cameras (sim run --render events)
  perception::PlacementConfig placement;  // ace-tool calib place
  perception::PerceptionConfig perception;  // the rig and the ball pipeline
  spin::GazeConfig gaze;                    // the gaze-control units
  spin::SpinConfig spin;                    // CMax windows and fusion
  policy::PolicyConfig policy;              // the policy step and the model-based striker
  io::McapWriterOptions log;
  DemoConfig demo;
  DaemonConfig daemon;        // ace-controller
  std::string resolved_yaml;  // the merged document, recorded in logs
};

// The text of config/default.yaml as compiled into this binary.
std::string_view DefaultConfigText();

// Builds the configuration document: defaults, then `file` if given, then each override.
core::ConfigDocument LoadConfigDocument(const std::optional<std::filesystem::path>& file,
                                        const std::vector<std::string>& overrides);

// Reads a document into the typed configuration. Throws core::ConfigError.
AceConfig ParseAceConfig(const core::ConfigDocument& document);

inline AceConfig LoadAceConfig(const std::optional<std::filesystem::path>& file,
                               const std::vector<std::string>& overrides) {
  return ParseAceConfig(LoadConfigDocument(file, overrides));
}

}  // namespace ace::app
