// Loading and reading the process configuration.
#include "ace/app/config.hpp"

namespace ace::app {

using core::NumberRange;

core::ConfigDocument LoadConfigDocument(const std::optional<std::filesystem::path>& file,
                                        const std::vector<std::string>& overrides) {
  core::ConfigDocument doc =
      core::ConfigDocument::FromText(DefaultConfigText(), "config/default.yaml (built in)");
  if (file) doc.Merge(core::ConfigDocument::FromFile(*file));
  for (const std::string& assignment : overrides)
    doc.Set(assignment);
  return doc;
}

namespace {

io::McapWriterOptions ParseLogOptions(const core::ConfigNode& log) {
  io::McapWriterOptions options;
  options.compression = log.Choice("compression", {"zstd", "none"}) == "zstd"
                            ? io::McapCompression::kZstd
                            : io::McapCompression::kNone;
  options.zstd_level = static_cast<int>(log.Integer("zstd_level", 1, 19));
  options.chunk_size = static_cast<std::uint64_t>(log.Integer("chunk_size", 1024, 1 << 30));
  log.ExpectNoOtherKeys();
  return options;
}

DemoConfig ParseDemoConfig(const core::ConfigNode& demo) {
  DemoConfig c;
  c.output = demo.String("output");
  c.duration = demo.Number("duration", NumberRange::Positive(600.0), "s");
  c.sample_period = demo.Number("sample_period", NumberRange::Closed(1e-4, 1.0), "s");
  const core::ConfigNode start = demo.Child("start");
  c.start_p = start.Vector3("p", NumberRange::Closed(-20.0, 20.0), "m");
  c.start_v = start.Vector3("v", NumberRange::Closed(-60.0, 60.0), "m/s");
  c.start_w = start.Vector3("w", NumberRange::Closed(-1500.0, 1500.0), "rad/s");
  start.ExpectNoOtherKeys();
  const core::ConfigNode strike = demo.Child("strike");
  c.strike_plane_x = strike.Number("plane_x", NumberRange::Positive(5.0), "m");
  c.target_depth = strike.Number("target_depth", NumberRange::Positive(1.37), "m");
  c.target_y = strike.Number("target_y", NumberRange::NonNegative(0.76), "m");
  c.face_tilt_deg = strike.Number("face_tilt_deg", NumberRange::Closed(-80.0, 80.0), "deg");
  c.max_strikes = static_cast<int>(strike.Integer("max_strikes", 0, 1000));
  strike.ExpectNoOtherKeys();
  demo.ExpectNoOtherKeys();
  return c;
}

}  // namespace

AceConfig ParseAceConfig(const core::ConfigDocument& document) {
  const core::ConfigNode root = document.Root();
  AceConfig config;
  config.physics = physics::ParsePhysicsParams(root.Child("physics"));
  const core::ConfigNode robot = root.Child("robot");
  config.joint_dynamics = robot::ParseJointDynamicsConfig(robot.Child("joint_dynamics"));
  config.joint_limits = robot::ParseJointLimits(robot.Child("limits"));
  robot.ExpectNoOtherKeys();
  const core::ConfigNode sim = root.Child("sim");
  config.sim = sim::ParseSensorModelsConfig(sim);
  config.shots = sim::ParseShotSamplingConfig(sim.Child("shots"));
  config.world = sim::ParseSimConfig(sim, config.sim);
  config.cameras = sim::ParseCameraMasksConfig(sim.Child("cameras"));
  config.event_cameras = sim::ParseEventCamerasConfig(sim.Child("event_cameras"));
  sim.ExpectNoOtherKeys();
  const core::ConfigNode perception = root.Child("perception");
  config.placement = perception::ParsePlacementConfig(perception.Child("placement"));
  config.perception = perception::ParsePerceptionConfig(perception);
  perception.ExpectNoOtherKeys();
  config.log = ParseLogOptions(root.Child("log"));
  config.gaze = spin::ParseGazeConfig(root.Child("gcs"));
  config.spin = spin::ParseSpinConfig(root.Child("spin"));
  config.policy =
      policy::ParsePolicyConfig(root.Child("policy"), config.joint_dynamics.command_period);
  config.demo = ParseDemoConfig(root.Child("demo"));
  config.daemon =
      ParseDaemonConfig(root.Child("daemon"), config.joint_dynamics, config.gaze.systems.size());
  root.ExpectNoOtherKeys();
  config.resolved_yaml = document.Dump();
  return config;
}

}  // namespace ace::app
