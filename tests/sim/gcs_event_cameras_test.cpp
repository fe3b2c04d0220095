// The GCS units of the simulator in closed loop: a shot of the human stand-in set flown by the
// physics, measured by the default ball-position sensor, tracked, followed by the three default
// units' mirrors and rendered by their event cameras.
#include "ace/sim/gcs_event_cameras.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "ace/core/config.hpp"
#include "ace/physics/predictor.hpp"
#include "ace/sim/shots.hpp"
#include "source_tree.hpp"
#include "test_scale.hpp"

namespace ace::sim {
namespace {

constexpr double kStep = 0.001;  // the simulator's command period

struct Flight {
  std::size_t steps = 0;
  std::vector<std::size_t> commands;   // per unit
  std::vector<std::size_t> seen;       // per unit: events of the checked steps
  std::vector<std::size_t> on_ball;    // of them, on the true ball's image
  std::vector<std::size_t> events;     // per unit
  std::vector<double> command_errors;  // every unit's tracking error at its commands [px]
  bool ordered = true;                 // every step's events in time order, inside the step
};

// Flies shot `shot` of config/shots/human.csv for `duration`, as the simulator's log writer
// drives the units: the measurements at their arrival, then the step.
Flight Fly(std::size_t shot, double duration) {
  const core::ConfigDocument doc = core::ConfigDocument::FromFile(test::DefaultConfigPath());
  const core::ConfigNode sim = doc.Root().Child("sim");
  const SensorModelsConfig sensors = ParseSensorModelsConfig(sim);
  const spin::GazeConfig gaze = spin::ParseGazeConfig(doc.Root().Child("gcs"));
  const EventCamerasConfig cameras = ParseEventCamerasConfig(sim.Child("event_cameras"));
  const physics::PhysicsParams physics;
  const physics::BallPredictor predictor(physics);
  const std::vector<Shot> shots =
      ReadShotsCsv(std::string(ACE_SOURCE_DIR) + "/config/shots/human.csv");
  GcsEventCameras units(gaze, cameras, physics, perception::BallTrackerSettings{}, kStep,
                        sensors.ball_position.noise_std, 7);
  BallPositionSensor sensor(sensors.ball_position, core::Rng(7).Fork(kBallPositionStream));
  // The spin reaches the tracker as the pipeline's fusion would give it (the flight model needs
  // it: docs/spin.md, gaze control).
  SpinSensor spin_sensor(sensors.spin, core::Rng(7).Fork(kSpinStream));
  std::deque<SpinMeasurement> spin_in_flight;
  const int sample_every = static_cast<int>(std::lround(sensors.ball_position.period / kStep));
  const EventCameraParams& p = cameras.camera;
  const double cx = p.crop_x + (p.crop_width - 1) / 2.0;
  const double cy = p.crop_y + (p.crop_height - 1) / 2.0;

  Flight f;
  f.commands.assign(units.units(), 0);
  f.seen.assign(units.units(), 0);
  f.on_ball.assign(units.units(), 0);
  f.events.assign(units.units(), 0);
  std::deque<BallPositionMeasurement> in_flight;
  std::vector<GcsUnitStep> out;
  physics::BallState ball = shots[shot].State();
  double track_start = -1.0;
  for (int step = 0; step * kStep <= duration; ++step) {
    const double t = step * kStep;
    double flown = t - kStep;
    if (step > 0 &&
        predictor.Advance(ball, flown, t, nullptr) != physics::TrajectoryEnd::kTimeLimit)
      break;
    if (step % sample_every == 0) {
      if (auto m = sensor.Measure(t, ball.p)) in_flight.push_back(*m);
      if (auto m = spin_sensor.Measure(t, ball.w)) spin_in_flight.push_back(*m);
    }
    while (!spin_in_flight.empty() && spin_in_flight.front().arrival_time <= t) {
      units.OnSpin(spin_in_flight.front());
      spin_in_flight.pop_front();
    }
    while (!in_flight.empty() && in_flight.front().arrival_time <= t) {
      units.OnBallPosition(in_flight.front());
      in_flight.pop_front();
    }
    if (track_start < 0.0 && units.tracker().Status(t) == perception::TrackStatus::kTracking)
      track_start = t;
    units.Step(t, ball, out);
    ++f.steps;
    for (std::size_t k = 0; k < out.size(); ++k) {
      const std::vector<spin::Event>& events = out[k].events;
      f.events[k] += events.size();
      for (std::size_t i = 0; i < events.size(); ++i) {
        const bool inside = events[i].t_us >= static_cast<std::int64_t>((t - kStep) * 1e6) - 1 &&
                            events[i].t_us <= static_cast<std::int64_t>(t * 1e6);
        const bool after = i == 0 || events[i].t_us >= events[i - 1].t_us;
        f.ordered = f.ordered && inside && after;
      }
      if (out[k].commanded) {
        ++f.commands[k];
        if (track_start >= 0.0 && t > track_start + 0.05)
          f.command_errors.push_back(out[k].tracking_error_px);
      }
      // At a command the step's end state is known: the events must lie on the true ball's
      // image through the mirrors as they were then (its disc, widened by the ball's motion
      // against the mirrors over the step).
      if (!out[k].commanded || track_start < 0.0 || t < track_start + 0.05) continue;
      const spin::GcsGeometry& g = units.gaze().systems[k];
      const Eigen::Vector2d centre =
          spin::ImageOffset(g, out[k].state, ball.p) + Eigen::Vector2d(cx, cy);
      const double radius =
          g.focal_px * physics.ball.radius / (ball.p - spin::VirtualCentre(g, out[k].state)).norm();
      for (const spin::Event& e : events) {
        ++f.seen[k];
        if ((Eigen::Vector2d(e.x, e.y) - centre).norm() <= radius + 8.0) ++f.on_ball[k];
      }
    }
  }
  return f;
}

TEST(GcsEventCameras, TheUnitsFollowTheBallAndTheirEventsLieOnItsImage) {
  if (test::kSweepDivisor > 1)
    GTEST_SKIP() << "the renderer takes minutes under the sanitizers: the Release build runs it";
  const Flight f = Fly(0, 0.2);
  ASSERT_GT(f.steps, 200u);
  EXPECT_TRUE(f.ordered);
  for (std::size_t k = 0; k < f.commands.size(); ++k) {
    SCOPED_TRACE("unit " + std::to_string(k));
    // 500 Hz on the 1 ms steps: every second step, the first included.
    EXPECT_EQ(f.commands[k], (f.steps + 1) / 2);
    EXPECT_GT(f.events[k], 100000u);
    ASSERT_GT(f.seen[k], 10000u);
    EXPECT_GE(static_cast<double>(f.on_ball[k]) / static_cast<double>(f.seen[k]), 0.99)
        << f.on_ball[k] << " of " << f.seen[k] << " events";
  }
  std::vector<double> errors = f.command_errors;
  std::sort(errors.begin(), errors.end());
  ASSERT_FALSE(errors.empty());
  EXPECT_LT(errors[errors.size() / 2], 10.0);
  EXPECT_LT(errors[errors.size() * 9 / 10], 20.0);
}

TEST(GcsEventCameras, ConfigErrorsNameTheKey) {
  const core::ConfigDocument doc = core::ConfigDocument::FromText(
      "threshold: 0.25\nthreshold_sigma: 0.03\nmin_threshold: 0.05\nrefractory_us: -1\n"
      "noise_rate: 0.1\n",
      "cameras.yaml");
  try {
    ParseEventCamerasConfig(doc.Root());
    FAIL() << "a negative refractory period was taken";
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("refractory_us"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cameras.yaml"), std::string::npos) << e.what();
  }
  const spin::GazeConfig gaze = spin::ParseGazeConfig(
      core::ConfigDocument::FromFile(test::DefaultConfigPath()).Root().Child("gcs"));
  // 500 Hz commands do not fit a 0.3 ms step.
  EXPECT_THROW(GcsEventCameras(gaze, EventCamerasConfig{}, physics::PhysicsParams{},
                               perception::BallTrackerSettings{}, 0.0003, 0.002, 1),
               core::ConfigError);
}

}  // namespace
}  // namespace ace::sim
