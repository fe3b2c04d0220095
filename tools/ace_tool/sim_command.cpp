// The simulator's commands: sampling initial states, recording episodes, and the statistics of a
// recorded run.
#include "sim_command.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <vector>

#include "ace/app/sim_log.hpp"
#include "ace/app/sim_stats.hpp"
#include "ace/core/random.hpp"
#include "ace/physics/predictor.hpp"
#include "ace/policy/striker_controller.hpp"
#include "ace/sim/episode.hpp"
#include "ace/sim/shots.hpp"

namespace ace::tool {
namespace {

std::string Format(const char* format, double a, double b = 0.0, double c = 0.0) {
  char line[160];
  std::snprintf(line, sizeof line, format, a, b, c);
  return line;
}

// " name      count" in the tables of counts.
std::string Row(const std::string& name, std::size_t count) {
  return " " + name + std::string(name.size() < 19 ? 19 - name.size() : 1, ' ') +
         std::to_string(count) + "\n";
}

}  // namespace

int RunSimShots(const app::AceConfig& config, std::size_t count, std::optional<std::uint64_t> seed,
                std::ostream& out) {
  const physics::BallPredictor predictor(config.physics);
  const sim::InitialStateSampler sampler(config.shots, predictor);
  core::Rng rng = core::Rng(seed.value_or(config.sim.seed)).Fork(sim::kShotSamplingStream);
  std::vector<sim::Shot> shots;
  shots.reserve(count);
  for (std::size_t i = 0; i < count; ++i)
    shots.push_back(sampler.Sample(rng).shot);
  out << sim::ShotsCsvText(shots);
  return 0;
}

int RunSimRun(const app::AceConfig& config, std::size_t count, const std::string& robot,
              const std::filesystem::path& output, const std::vector<std::string>& render,
              std::ostream& out) {
  sim::Simulator simulator(config.physics, config.joint_dynamics, config.joint_limits, config.sim,
                           config.world);
  const sim::InitialStateSampler sampler(config.shots, simulator.world().predictor());
  std::unique_ptr<sim::RobotController> controller;
  policy::StrikerController* striker = nullptr;  // the controller, when it is the striker
  if (robot == "scripted") {
    controller = std::make_unique<sim::ScriptedStriker>(simulator.world(), config.world.scripted);
  } else if (robot == "striker") {
    auto s = std::make_unique<policy::StrikerController>(
        simulator.world(), config.physics, config.perception.pipeline.tracker,
        config.sim.ball_position.noise_std, config.policy.striker,
        static_cast<int>(sim::CommandPeriodsIn(
            config.policy.period, config.joint_dynamics.command_period, "policy.period")));
    striker = s.get();
    controller = std::move(s);
  } else {
    controller = std::make_unique<sim::HoldController>(simulator.world());
  }
  app::SimLogWriter log(output, config.log, config.resolved_yaml);
  // The striker hears the sensors before the log does.
  std::optional<sim::ObserverPair> pair;
  if (striker != nullptr) pair.emplace(*striker, log);
  sim::EpisodeObserver& observer = striker != nullptr ? static_cast<sim::EpisodeObserver&>(*pair)
                                                      : static_cast<sim::EpisodeObserver&>(log);
  const bool cameras = std::find(render.begin(), render.end(), "cameras") != render.end();
  if (cameras) {
    std::vector<perception::CameraModel> rig;
    for (const perception::CameraCalibration& c :
         perception::ReadRigCalibrations(config.cameras.calibration))
      rig.emplace_back(c);
    log.EnableCameraMasks(std::move(rig), config.cameras, config.joint_dynamics.command_period,
                          config.physics.ball.radius, config.world.robot, config.sim.seed);
  }
  if (std::find(render.begin(), render.end(), "events") != render.end()) {
    log.EnableGcsEvents(std::make_unique<sim::GcsEventCameras>(
        config.gaze, config.event_cameras, config.physics, config.perception.pipeline.tracker,
        simulator.world().period(), config.sim.ball_position.noise_std, config.sim.seed));
  }
  core::Rng rng = core::Rng(config.sim.seed).Fork(sim::kShotSamplingStream);
  std::map<std::string, std::size_t> outcomes;
  std::map<std::string, std::size_t> ends;
  double simulated = 0.0;
  double reward = 0.0;
  const auto wall_start = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < count; ++i) {
    const sim::EpisodeResult result =
        simulator.RunEpisode(sampler.Sample(rng), *controller, &observer);
    ++outcomes[sim::ToString(result.outcome)];
    ++ends[sim::ToString(result.end)];
    simulated += result.t_end - result.t_start;
    reward += result.reward;
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  log.Close();

  out << "Ace simulator: " << count << " episodes, robot " << robot << ", seed " << config.sim.seed
      << "\n\n outcome            episodes\n";
  for (const char* name : {"miss", "hit_not_returned", "hit_returned"})
    out << Row(name, outcomes[name]);
  out << "\n end reason         episodes\n";
  for (const auto& [name, n] : ends)
    out << Row(name, n);
  out << "\n mean reward:      "
      << Format("%.4f", count > 0 ? reward / static_cast<double>(count) : 0.0)
      << "\n simulated:        "
      << Format("%.3f s of play in %.3f s wall time, with logging (%.3gx real time)", simulated,
                wall, wall > 0.0 ? simulated / wall : 0.0)
      << "\n log:              " << std::filesystem::absolute(output).string() << '\n';
  if (log.gcs_events() > 0) out << " GCS events:       " << log.gcs_events() << '\n';
  if (striker != nullptr) {
    const policy::StrikerControllerCounts& c = striker->counts();
    out << "\n policy steps:     " << c.policy_steps << " (" << c.no_ball << " without a ball, "
        << c.held << " holding a plan or the ball going away)\n";
    out << " hit plans:\n";
    for (int k = 0; k < sim::kHitPlanStatusCount; ++k) {
      if (c.hit_plans[static_cast<std::size_t>(k)] == 0) continue;
      out << Row(std::string("  ") + sim::ToString(static_cast<sim::HitPlanStatus>(k)),
                 c.hit_plans[static_cast<std::size_t>(k)]);
    }
    out << " step plans:\n";
    for (int k = 0; k < static_cast<int>(c.plans.size()); ++k) {
      if (c.plans[static_cast<std::size_t>(k)] == 0) continue;
      out << Row(std::string("  ") + control::ToString(static_cast<control::StepStatus>(k)),
                 c.plans[static_cast<std::size_t>(k)]);
    }
    out << " reset commands:   " << c.reset_commands << '\n';
    out << " targets into F:   " << striker->striker().clamped_targets()
        << " (joint references out of reach within a horizon)\n";
  }
  return 0;
}

int RunSimStats(const std::filesystem::path& log, std::ostream& out) {
  const app::SimLogStats s = app::ComputeSimLogStats(log);
  const sim::SensorModelsConfig& c = s.config.sim;
  out << "Ace simulator log: " << log.string() << "\n\n " << s.episodes << " episodes, "
      << s.contacts << " contacts, mean reward " << Format("%.4f", s.reward_mean) << "\n";
  out << "\n outcome            episodes\n";
  for (const auto& [name, n] : s.outcomes)
    out << Row(name, n);
  out << "\n end reason         episodes\n";
  for (const auto& [name, n] : s.ends)
    out << Row(name, n);

  const auto dropout = [](const app::DropoutStats& d) {
    return Format("%.4f", d.rate()) + " (" + std::to_string(d.expected - d.received) + " of " +
           std::to_string(d.expected) + ")";
  };
  out << "\n ball position (" << s.position_dropout.received << " measurements)"
      << "\n   quantity               measured                      configured"
      << "\n   dropout                " << dropout(s.position_dropout) << "    "
      << Format("%.4f", c.ball_position.dropout) << "\n   latency mean [s]       "
      << Format("%.5f", s.position_latency.mean) << "                       "
      << Format("%.5f", 0.5 * (c.ball_position.latency_min + c.ball_position.latency_max))
      << "\n   latency min, max [s]   "
      << Format("%.5f, %.5f", s.position_latency.min, s.position_latency.max) << "              "
      << Format("%.5f, %.5f", c.ball_position.latency_min, c.ball_position.latency_max)
      << "\n   noise std x, y, z [m]  "
      << Format("%.5f, %.5f, %.5f", s.position_error[0].std, s.position_error[1].std,
                s.position_error[2].std)
      << "       " << Format("%.5f", c.ball_position.noise_std) << "\n   noise mean x, y, z [m] "
      << Format("%+.5f, %+.5f, %+.5f", s.position_error[0].mean, s.position_error[1].mean,
                s.position_error[2].mean)
      << "    0\n";
  out << "\n spin (" << s.spin_dropout.received + s.spin_dropout_blackout.received << " estimates, "
      << s.spin_error.samples << " with |w| large enough for the errors, in "
      << s.spin_error.stretches << " stretches between contacts)"
      << "\n   quantity                   measured                      configured"
      << "\n   dropout                    " << dropout(s.spin_dropout) << "    "
      << Format("%.4f", c.spin.dropout) << "\n   dropout after racket       "
      << dropout(s.spin_dropout_blackout) << "    " << Format("%.4f", c.spin.dropout_after_contact)
      << "\n   latency mean [s]           " << Format("%.5f", s.spin_latency.mean)
      << "                       "
      << Format("%.5f", 0.5 * (c.spin.latency_min + c.spin.latency_max))
      << "\n   latency min, max [s]       "
      << Format("%.5f, %.5f", s.spin_latency.min, s.spin_latency.max) << "              "
      << Format("%.5f, %.5f", c.spin.latency_min, c.spin.latency_max)
      << "\n   magnitude noise [rad/s]    " << Format("%.3f", s.spin_error.magnitude_noise)
      << "                         " << Format("%.3f", c.spin.magnitude_noise_std)
      << "\n   magnitude bias [rad/s]     " << Format("%.3f", s.spin_error.magnitude_bias)
      << "                         " << Format("%.3f", c.spin.magnitude_bias_std)
      << "\n   axis noise [rad]           " << Format("%.4f", s.spin_error.axis_noise)
      << "                        " << Format("%.4f", c.spin.axis_noise_std)
      << "\n   axis bias [rad]            " << Format("%.4f", s.spin_error.axis_bias)
      << "                        " << Format("%.4f", c.spin.axis_bias_std) << '\n';
  if (s.unmatched > 0)
    out << "\n " << s.unmatched << " measurements had no truth sample at their capture time\n";
  return 0;
}

}  // namespace ace::tool
