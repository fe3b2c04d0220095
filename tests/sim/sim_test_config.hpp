// The built-in configuration (config/default.yaml) read with the sim module's own parsers, its
// data paths made absolute in the source tree (tests do not run from the repository root).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "ace/core/config.hpp"
#include "ace/core/random.hpp"
#include "ace/physics/params.hpp"
#include "ace/physics/predictor.hpp"
#include "ace/robot/joint_dynamics.hpp"
#include "ace/robot/joint_limits.hpp"
#include "ace/sim/episode.hpp"
#include "ace/sim/sensor_models.hpp"
#include "ace/sim/shots.hpp"
#include "source_tree.hpp"

namespace ace::test {

struct SimTestConfig {
  physics::PhysicsParams physics;
  robot::JointDynamicsConfig dynamics;
  robot::JointLimits limits;
  sim::SensorModelsConfig sensors;
  sim::ShotSamplingConfig shots;
  sim::SimConfig sim;
};

// `overrides` are "key.path=value" assignments applied after the paths.
inline SimTestConfig LoadSimTestConfig(const std::vector<std::string>& overrides = {}) {
  core::ConfigDocument doc =
      core::ConfigDocument::FromFile(std::filesystem::path(ACE_SOURCE_DIR) / "config/default.yaml");
  for (const std::string& assignment : SourceTreeDataPaths())
    doc.Set(assignment);
  for (const std::string& assignment : overrides)
    doc.Set(assignment);
  const core::ConfigNode root = doc.Root();
  SimTestConfig c;
  c.physics = physics::ParsePhysicsParams(root.Child("physics"));
  c.dynamics = robot::ParseJointDynamicsConfig(root.Child("robot").Child("joint_dynamics"));
  c.limits = robot::ParseJointLimits(root.Child("robot").Child("limits"));
  const core::ConfigNode sim = root.Child("sim");
  c.sensors = sim::ParseSensorModelsConfig(sim);
  c.shots = sim::ParseShotSamplingConfig(sim.Child("shots"));
  c.sim = sim::ParseSimConfig(sim, c.sensors);
  return c;
}

// n initial states drawn as the simulator's tools draw them (the shot-sampling stream of `seed`).
inline std::vector<sim::InitialState> SampleShots(const SimTestConfig& c,
                                                  const physics::BallPredictor& predictor,
                                                  std::size_t n, std::uint64_t seed) {
  const sim::InitialStateSampler sampler(c.shots, predictor);
  core::Rng rng = core::Rng(seed).Fork(sim::kShotSamplingStream);
  std::vector<sim::InitialState> out;
  for (std::size_t i = 0; i < n; ++i)
    out.push_back(sampler.Sample(rng));
  return out;
}

}  // namespace ace::test
