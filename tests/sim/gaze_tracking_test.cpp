// The gaze control in closed loop against the simulated optics: the shots of the human stand-in
// set flown by the physics, measured by the default sensor models (positions: 2 mm noise, 8 to
// 12 ms latency, 1 % dropout; the spin the tracker's flight model uses: 20 to 40 ms latency,
// 6 rad/s noise), tracked, and followed by the three default units.
#include "ace/sim/gcs_optics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "ace/core/random.hpp"
#include "ace/perception/ball_tracker.hpp"
#include "ace/physics/predictor.hpp"
#include "ace/sim/event_camera.hpp"
#include "ace/sim/sensor_models.hpp"
#include "ace/sim/shots.hpp"
#include "ace/spin/gcs_link.hpp"
#include "source_tree.hpp"
#include "test_scale.hpp"

namespace ace::sim {
namespace {

spin::GazeConfig DefaultGazeConfig() {
  const core::ConfigDocument doc = core::ConfigDocument::FromFile(test::DefaultConfigPath());
  return spin::ParseGazeConfig(doc.Root().Child("gcs"));
}

spin::GcsGeometry OneUnit() {
  return DefaultGazeConfig().systems[0];
}

TEST(SimulatedGcsOptics, AStepStartsAfterTheLatencyAndRisesWithTheTimeConstant) {
  const spin::GcsGeometry g = OneUnit();
  const spin::AxisDynamics& mirror = g.mirror_dynamics[0];
  SimulatedGcsOptics optics(g, spin::GcsState{}, 0.0);
  spin::GazeCommand command;
  command.state.mirror[0] = 0.01;  // small: the rate limit (50 rad/s) is not reached
  command.state.focus = 0.3;
  optics.Send(command);
  optics.Advance(mirror.latency - 1e-6);
  EXPECT_EQ(optics.state().mirror[0], 0.0);
  optics.Advance(mirror.latency + mirror.TimeConstant());
  EXPECT_NEAR(optics.state().mirror[0], 0.01 * (1.0 - std::exp(-1.0)), 1e-6);
  EXPECT_EQ(optics.state().mirror[1], 0.0);
  optics.Advance(0.2);
  EXPECT_NEAR(optics.state().mirror[0], 0.01, 1e-9);
  EXPECT_NEAR(optics.state().focus, 0.3, 1e-6);
}

TEST(SimulatedGcsOptics, ALargeStepIsRateLimitedAndTheLimitsHold) {
  const spin::GcsGeometry g = OneUnit();
  const spin::AxisDynamics& mirror = g.mirror_dynamics[1];
  SimulatedGcsOptics optics(g, spin::GcsState{}, 0.0);
  spin::GazeCommand command;
  command.state.mirror[1] = 5.0;  // beyond the 0.35 rad limit
  optics.Send(command);
  optics.Advance(mirror.latency + 0.002);
  EXPECT_NEAR(optics.state().mirror[1], mirror.max_rate * 0.002, 1e-9);
  optics.Advance(1.0);
  EXPECT_NEAR(optics.state().mirror[1], mirror.max, 1e-12);
  EXPECT_LE(optics.state().mirror[1], mirror.max);
  EXPECT_THROW(optics.Advance(0.5), std::invalid_argument);
}

TEST(SimulatedGcsOptics, ARampIsFollowedOneTimeConstantBehindUntilTheCommandTimesOut) {
  const spin::GcsGeometry g = OneUnit();
  const spin::AxisDynamics& mirror = g.mirror_dynamics[0];
  SimulatedGcsOptics optics(g, spin::GcsState{}, 0.0);
  spin::GazeCommand command;
  command.rate.mirror[0] = 2.0;  // [rad/s]
  optics.Send(command);
  const double tau = mirror.TimeConstant();
  const double t = mirror.latency + 8.0 * tau;  // the transient has died out (e^-8)
  ASSERT_LT(t, mirror.latency + g.command_timeout);
  optics.Advance(t);
  EXPECT_NEAR(optics.state().mirror[0], 2.0 * (t - mirror.latency - tau), 1e-5);
  // No newer command: the unit ramps for command_timeout, then holds.
  optics.Advance(mirror.latency + g.command_timeout + 20.0 * tau);
  EXPECT_NEAR(optics.state().mirror[0], 2.0 * g.command_timeout, 1e-7);
  optics.Advance(1.0);
  EXPECT_NEAR(optics.state().mirror[0], 2.0 * g.command_timeout, 1e-9);
}

// The event camera rendered through a unit's mirrors (its virtual camera): aimed at the ball,
// the events sit around the crop centre; with mirror 0 turned 1 mrad off, they move by what
// ImageOffset predicts (about 18 px).
TEST(GazeRendering, EventsThroughTheMirrorsSitWhereTheOpticsPutTheBall) {
  if (test::kSweepDivisor > 1)
    GTEST_SKIP() << "the renderer takes minutes under the sanitizers: the Release build runs it";
  const spin::GcsGeometry g = OneUnit();
  BallMotion motion;
  motion.p0 = Eigen::Vector3d(0.3, 0.1, 1.0);
  motion.v = Eigen::Vector3d(-4.0, 0.5, 0.2);
  motion.w = Eigen::Vector3d(20.0, -300.0, 100.0);
  const double t_mid = 0.0015;
  const spin::AimResult aim = spin::Aim(g, motion.Position(t_mid), spin::GcsState{});
  ASSERT_TRUE(aim.converged);
  spin::GcsState off = aim.state;
  off.mirror[0] += 0.001;
  // Where the events are: the middle of their 1st and 99th percentiles per axis (the ball's disc
  // swept over the window, centred on its middle; the lighting and the print make the events
  // lopsided, and the background noise lands anywhere in the crop).
  const auto centroid = [&](const spin::GcsState& state, std::size_t& count) {
    const EventCameraParams params;
    EventCameraRenderer renderer(
        spin::VirtualCamera(g, state, params.sensor.width, params.sensor.height), params,
        BallAppearance{}, SceneLighting{}, 5);
    std::vector<spin::Event> events;
    renderer.Render(motion, 0.0, 0.0, events);
    renderer.Render(motion, 0.0, 2.0 * t_mid, events);
    count = events.size();
    std::vector<double> xs, ys;
    for (const spin::Event& e : events) {
      xs.push_back(e.x);
      ys.push_back(e.y);
    }
    const auto middle = [](std::vector<double>& v) {
      std::sort(v.begin(), v.end());
      return 0.5 * (v[v.size() / 100] + v[v.size() - 1 - v.size() / 100]);
    };
    return Eigen::Vector2d(middle(xs), middle(ys));
  };
  std::size_t aimed_events = 0, off_events = 0;
  const Eigen::Vector2d aimed = centroid(aim.state, aimed_events);
  const Eigen::Vector2d moved = centroid(off, off_events);
  ASSERT_GT(aimed_events, 1000u);
  EXPECT_LT((aimed - Eigen::Vector2d(639.5, 359.5)).norm(), 5.0);
  const Eigen::Vector2d predicted = spin::ImageOffset(g, off, motion.Position(t_mid));
  EXPECT_GT(predicted.norm(), 10.0);
  EXPECT_LT((moved - aimed - predicted).norm(), 1.0)
      << "moved " << (moved - aimed).transpose() << ", predicted " << predicted.transpose();
}

struct TrackingFigures {
  std::size_t windows = 0;
  std::size_t within = 0;      // windows whose largest error is at most 20 px
  std::vector<double> errors;  // every 1 ms sample counted [px]
  std::vector<double> blur;    // defocus blur at those samples [px]
  // The error the tracker's estimate alone makes: the ball's offset with the mirrors aimed
  // perfectly at the tracker's position for now [px].
  std::vector<double> estimate_errors;
  double Fraction() const {
    return windows ? static_cast<double>(within) / static_cast<double>(windows) : 0.0;
  }
  double Quantile(std::vector<double> v, double q) const {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
  }
};

// Flies `shots` and follows them with every unit. A window is 15 ms, one every 5 ms (the time
// surface's); counted from 50 ms after the track starts (acquisition) while the ball is over the
// court in front of the robot (x > -1.6 m).
// With `through_udp`, every command crosses the GCS link (docs/protocols.md) over loopback
// sockets: encoded, sent, received, checked and decoded before the optics take it.
TrackingFigures FollowShots(const spin::GazeConfig& config, std::size_t shots_used,
                            bool through_udp = false) {
  constexpr double kSample = 0.001;
  constexpr double kWindow = 0.015;
  constexpr double kWindowStep = 0.005;
  constexpr double kAcquisition = 0.05;
  constexpr double kMaxErrorPx = 20.0;
  const physics::PhysicsParams physics;
  const physics::BallPredictor predictor(physics);
  const std::vector<Shot> shots =
      ReadShotsCsv(std::string(ACE_SOURCE_DIR) + "/config/shots/human.csv");
  const core::ConfigDocument doc = core::ConfigDocument::FromFile(test::DefaultConfigPath());
  const SensorModelsConfig sensors = ParseSensorModelsConfig(doc.Root().Child("sim"));
  const BallPositionSensorParams& sensor_params = sensors.ball_position;

  TrackingFigures figures;
  for (std::size_t s = 0; s < std::min(shots_used, shots.size()); ++s) {
    BallPositionSensor sensor(sensor_params, core::Rng(1000 + s).Fork(kBallPositionStream));
    // The spin estimate reaches the tracker as the pipeline's fusion would give it.
    SpinSensor spin_sensor(sensors.spin, core::Rng(1000 + s).Fork(kSpinStream));
    std::deque<SpinMeasurement> spin_in_flight;
    std::vector<physics::ContactEvent> contacts;
    perception::BallTracker tracker(physics, perception::BallTrackerSettings{});
    std::vector<spin::GazeController> controllers;
    std::vector<SimulatedGcsOptics> optics;
    std::vector<std::unique_ptr<spin::GcsCommandReceiver>> receivers;
    std::vector<std::unique_ptr<spin::GcsCommandSender>> senders;
    for (const spin::GcsGeometry& g : config.systems) {
      controllers.emplace_back(g, config);
      optics.emplace_back(g, controllers.back().Update(0.0, tracker).state, 0.0);
      if (through_udp) {
        receivers.push_back(std::make_unique<spin::GcsCommandReceiver>(
            "127.0.0.1", 0, static_cast<std::uint8_t>(receivers.size())));
        senders.push_back(
            std::make_unique<spin::GcsCommandSender>("127.0.0.1", receivers.back()->port()));
      }
    }
    const auto send = [&](std::size_t k, const spin::GazeCommand& command) {
      if (!through_udp) return optics[k].Send(command);
      const auto sent_ns = static_cast<std::int64_t>(std::llround(command.t * 1e9));
      EXPECT_TRUE(senders[k]->Send(command, static_cast<std::uint8_t>(k), sent_ns));
      int taken = 0;
      for (int tries = 0; tries < 100 && taken == 0; ++tries) {
        receivers[k]->Wait(100);
        taken = receivers[k]->Receive([&](const spin::GcsCommandDatagram& datagram) {
          optics[k].Send(spin::ToCommand(datagram));
        });
      }
      EXPECT_EQ(taken, 1);
    };
    std::deque<BallPositionMeasurement> in_flight;
    physics::BallState ball = shots[s].State();
    double t = 0.0;
    double track_start = -1.0;
    const int command_every = static_cast<int>(std::lround(1.0 / (config.rate_hz * kSample)));
    const int sample_every = static_cast<int>(std::lround(sensor_params.period / kSample));
    // Per unit, the errors of the samples of the current windows.
    std::vector<std::deque<double>> recent(config.systems.size());
    for (int step = 1; step < 2000; ++step) {
      const double t_next = step * kSample;
      contacts.clear();
      if (predictor.Advance(ball, t, t_next, &contacts) != physics::TrajectoryEnd::kTimeLimit)
        break;
      for (const physics::ContactEvent& contact : contacts)
        spin_sensor.OnContact(contact);
      if (ball.p.x() < -1.6) break;
      if (step % sample_every == 0) {
        if (auto m = sensor.Measure(t, ball.p)) in_flight.push_back(*m);
        if (auto m = spin_sensor.Measure(t, ball.w)) spin_in_flight.push_back(*m);
      }
      while (!spin_in_flight.empty() && spin_in_flight.front().arrival_time <= t) {
        tracker.SetSpin(spin_in_flight.front().w);
        spin_in_flight.pop_front();
      }
      while (!in_flight.empty() && in_flight.front().arrival_time <= t) {
        const auto m = in_flight.front();
        in_flight.pop_front();
        const double var = sensor_params.noise_std * sensor_params.noise_std;
        tracker.Update(m.capture_time, m.p, Eigen::Matrix3d::Identity() * var);
        if (track_start < 0.0 && tracker.Status(t) == perception::TrackStatus::kTracking)
          track_start = t;
      }
      for (std::size_t k = 0; k < optics.size(); ++k) {
        if (step % command_every == 0) send(k, controllers[k].Update(t, tracker));
        optics[k].Advance(t);
      }
      if (track_start < 0.0 || t < track_start + kAcquisition) continue;
      for (std::size_t k = 0; k < optics.size(); ++k) {
        const double error = optics[k].TrackingErrorPx(ball.p);
        figures.errors.push_back(std::isfinite(error) ? error : 1e9);
        figures.blur.push_back(optics[k].DefocusPx(ball.p));
        perception::TrackedBall now;
        if (tracker.StateAt(t, now)) {
          const spin::GcsState ideal =
              spin::Aim(optics[k].geometry(), now.p, optics[k].state()).state;
          figures.estimate_errors.push_back(
              spin::ImageOffset(optics[k].geometry(), ideal, ball.p).norm());
        }
        recent[k].push_back(std::isfinite(error) ? error : 1e9);
        if (recent[k].size() > static_cast<std::size_t>(std::lround(kWindow / kSample)))
          recent[k].pop_front();
        const bool window_full =
            recent[k].size() == static_cast<std::size_t>(std::lround(kWindow / kSample));
        if (window_full && step % static_cast<int>(std::lround(kWindowStep / kSample)) == 0) {
          ++figures.windows;
          if (*std::max_element(recent[k].begin(), recent[k].end()) <= kMaxErrorPx)
            ++figures.within;
        }
      }
    }
    for (const auto& receiver : receivers) {
      EXPECT_EQ(receiver->sequence().lost(), 0u);
      EXPECT_EQ(receiver->sequence().stale(), 0u);
    }
  }
  return figures;
}

TEST(GazeTracking, KeepsTheBallWithin20PxOfTheCropCentreIn95PercentOfWindows) {
  const spin::GazeConfig config = DefaultGazeConfig();
  // The sanitizer build flies one (the loop, mostly the tracker's predictions, runs some 400
  // times slower there: 17 s).
  const std::size_t shots = test::kSweepDivisor > 1 ? 1 : 60;
  const TrackingFigures with = FollowShots(config, shots);
  spin::GazeConfig plain = config;
  plain.compensate_delay = false;
  const TrackingFigures without = FollowShots(plain, shots);
  std::printf(
      "gaze tracking, %zu shots x 3 units: delay compensated %.1f %% of %zu windows within 20 px "
      "(median %.1f px, p95 %.1f px, defocus median %.2f px p95 %.2f px); uncompensated %.1f %% "
      "(median %.1f px, p95 %.1f px); the tracker's estimate alone: median %.1f px, p95 %.1f "
      "px\n",
      shots, 100.0 * with.Fraction(), with.windows, with.Quantile(with.errors, 0.5),
      with.Quantile(with.errors, 0.95), with.Quantile(with.blur, 0.5),
      with.Quantile(with.blur, 0.95), 100.0 * without.Fraction(),
      without.Quantile(without.errors, 0.5), without.Quantile(without.errors, 0.95),
      with.Quantile(with.estimate_errors, 0.5), with.Quantile(with.estimate_errors, 0.95));
  ASSERT_GT(with.windows, 100u * shots);
  EXPECT_GE(with.Fraction(), 0.95);
  // The compensation is what gets it there: aiming at the ball's present position trails it.
  EXPECT_GT(without.Quantile(without.errors, 0.5), 2.0 * with.Quantile(with.errors, 0.5));
}

}  // namespace
}  // namespace ace::sim

namespace ace::sim {
namespace {

TEST(GazeTracking, TheSameLoopThroughTheUdpLinkTracksAsWell) {
  if (test::kSweepDivisor > 1)
    GTEST_SKIP() << "16 s a shot under the sanitizers; tests/spin/gcs_link_test.cpp runs the link "
                    "there";
  const spin::GazeConfig config = DefaultGazeConfig();
  const std::size_t shots = 10;
  const TrackingFigures direct = FollowShots(config, shots);
  const TrackingFigures linked = FollowShots(config, shots, true);
  ASSERT_EQ(linked.windows, direct.windows);
  // The link carries float32: the angles differ by under 1e-7 rad, about 0.001 px. At most a
  // window or two on the 20 px edge may flip.
  EXPECT_NEAR(linked.Fraction(), direct.Fraction(), 2.5 / static_cast<double>(direct.windows));
  EXPECT_NEAR(linked.Quantile(linked.errors, 0.5), direct.Quantile(direct.errors, 0.5), 0.01);
  EXPECT_NEAR(linked.Quantile(linked.errors, 0.95), direct.Quantile(direct.errors, 0.95), 0.01);
}

}  // namespace
}  // namespace ace::sim
