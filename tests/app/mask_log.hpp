// Simulator logs as `ace-tool sim run --render cameras` (every camera's mask datagrams: the input
// of the perception and controller replay tests) and `--render events` (the GCS units' events
// and commands: the spin replay's) record them; and a log's messages by topic, to compare
// outputs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "ace/app/config.hpp"
#include "ace/app/sim_log.hpp"
#include "ace/io/mcap_reader.hpp"
#include "ace/perception/camera_model.hpp"
#include "ace/sim/episode.hpp"
#include "ace/sim/shots.hpp"

namespace ace::test {

// `episodes` scripted episodes with every camera's masks, as `ace-tool sim run --render
// cameras` records them.
inline void RecordMaskLog(const app::AceConfig& config, std::size_t episodes,
                          const std::filesystem::path& path) {
  sim::Simulator simulator(config.physics, config.joint_dynamics, config.joint_limits, config.sim,
                           config.world);
  const sim::InitialStateSampler sampler(config.shots, simulator.world().predictor());
  sim::ScriptedStriker striker(simulator.world(), config.world.scripted);
  app::SimLogWriter log(path, config.log, config.resolved_yaml);
  std::vector<perception::CameraModel> rig;
  for (const auto& c : perception::ReadRigCalibrations(config.cameras.calibration))
    rig.emplace_back(c);
  log.EnableCameraMasks(std::move(rig), config.cameras, config.joint_dynamics.command_period,
                        config.physics.ball.radius, config.world.robot, config.sim.seed);
  core::Rng rng = core::Rng(config.sim.seed).Fork(sim::kShotSamplingStream);
  for (std::size_t i = 0; i < episodes; ++i)
    simulator.RunEpisode(sampler.Sample(rng), striker, &log);
  log.Close();
}

// `episodes` episodes of the robot holding its ready pose, with the GCS units of
// `config.gaze` (trim its systems for a faster log) rendering their events, as `ace-tool sim
// run --render events` records them. Returns the events written.
inline std::uint64_t RecordGcsEventLog(const app::AceConfig& config, std::size_t episodes,
                                       const std::filesystem::path& path) {
  sim::Simulator simulator(config.physics, config.joint_dynamics, config.joint_limits, config.sim,
                           config.world);
  const sim::InitialStateSampler sampler(config.shots, simulator.world().predictor());
  sim::HoldController hold(simulator.world());
  app::SimLogWriter log(path, config.log, config.resolved_yaml);
  log.EnableGcsEvents(std::make_unique<sim::GcsEventCameras>(
      config.gaze, config.event_cameras, config.physics, config.perception.pipeline.tracker,
      simulator.world().period(), config.sim.ball_position.noise_std, config.sim.seed));
  core::Rng rng = core::Rng(config.sim.seed).Fork(sim::kShotSamplingStream);
  for (std::size_t i = 0; i < episodes; ++i)
    simulator.RunEpisode(sampler.Sample(rng), hold, &log);
  log.Close();
  return log.gcs_events();
}

// Every message's bytes by topic.
inline std::map<std::string, std::vector<std::vector<std::byte>>> MessagesByTopic(
    const std::filesystem::path& path) {
  io::McapReader reader(path);
  std::map<std::string, std::vector<std::vector<std::byte>>> out;
  reader.ReadMessages([&](const io::McapMessage& m) {
    out[m.channel->topic].emplace_back(m.data.begin(), m.data.end());
  });
  return out;
}

}  // namespace ace::test
