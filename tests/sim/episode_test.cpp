// Episodes: the rules that end them, outcomes, rewards (eq. 10), the scripted robot, the
// sensors' timing in the simulator, and reproducibility.
#include "ace/sim/episode.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "ace/physics/flight.hpp"
#include "sim_test_config.hpp"

namespace ace::test {
namespace {

using physics::BallState;
using sim::EpisodeEnd;
using sim::EpisodeResult;
using sim::InitialState;
using sim::Outcome;
using sim::ShotKind;

InitialState Opening(ShotKind kind, const BallState& s) {
  InitialState initial;
  initial.shot.kind = kind;
  initial.shot.p = s.p;
  initial.shot.v = s.v;
  initial.shot.w = s.w;
  return initial;
}

sim::Simulator MakeSimulator(const SimTestConfig& c) {
  return sim::Simulator(c.physics, c.dynamics, c.limits, c.sensors, c.sim);
}

// ---- Rewards ---------------------------------------------------------------------------------

TEST(Reward, EachOutcomeHasItsTermsOfEquation10) {
  const sim::RewardParams p;  // miss -1, weight 1/m, cap 1 m, collision -2, 0, returned 1
  EpisodeResult r;
  r.outcome = Outcome::kMiss;
  r.end = EpisodeEnd::kPassed;
  r.closest_approach = 0.3;
  EXPECT_DOUBLE_EQ(sim::Reward(r, p), -1.3);
  r.closest_approach = 4.0;  // capped
  EXPECT_DOUBLE_EQ(sim::Reward(r, p), -2.0);
  r.end = EpisodeEnd::kCollision;
  EXPECT_DOUBLE_EQ(sim::Reward(r, p), p.collision);
  r.outcome = Outcome::kHitNotReturned;
  EXPECT_DOUBLE_EQ(sim::Reward(r, p), p.collision);  // a collision after the hit too
  r.end = EpisodeEnd::kHit;
  EXPECT_DOUBLE_EQ(sim::Reward(r, p), p.hit_not_returned);

  r.outcome = Outcome::kHitReturned;
  r.landing = physics::ContactEvent{};
  r.landing->p = {0.9, 0.2, 0.02};
  r.initial.skill = {0.5, 0.8, -0.6};
  r.landing_spin_y = 50.0;
  // 1 + 0.8 (1 - 0.3 / 1.525) - 0.6 (50 / 100)
  EXPECT_NEAR(sim::Reward(r, p), 1.0 + 0.8 * (1.0 - 0.3 / 1.525) - 0.6 * 0.5, 1e-15);
  r.landing_spin_y = -500.0;  // the spin term saturates at 1
  EXPECT_NEAR(sim::Reward(r, p), 1.0 + 0.8 * (1.0 - 0.3 / 1.525) + 0.6, 1e-15);
}

TEST(Reward, BallFrameSpinIsPositiveForTopspinInEitherDirection) {
  EXPECT_DOUBLE_EQ(sim::BallFrameSpinY({5.0, 0.0, 1.0}, {0.0, 10.0, 0.0}), 10.0);
  EXPECT_DOUBLE_EQ(sim::BallFrameSpinY({-5.0, 0.0, 1.0}, {0.0, -10.0, 0.0}), 10.0);
  EXPECT_DOUBLE_EQ(sim::BallFrameSpinY({0.0, 3.0, 0.0}, {-10.0, 0.0, 0.0}), 10.0);
  EXPECT_DOUBLE_EQ(sim::BallFrameSpinY({0.0, 0.0, -3.0}, {1.0, 2.0, 3.0}), 0.0);
  // "Topspin" is what the flight model pushes down: the Magnus force of that spin.
  physics::PhysicsParams params;
  params.gravity.setZero();
  params.ball.c_d = 0.0;
  const physics::FlightModel flight(params);
  EXPECT_LT(flight.Acceleration({5.0, 0.0, 0.0}, {0.0, 100.0, 0.0}).z(), 0.0);
  EXPECT_LT(flight.Acceleration({-5.0, 0.0, 0.0}, {0.0, -100.0, 0.0}).z(), 0.0);
}

// ---- Rules -----------------------------------------------------------------------------------

TEST(Episode, HeldRacketReturnsABallAimedAtIt) {
  const SimTestConfig c = LoadSimTestConfig();
  sim::Simulator simulator = MakeSimulator(c);
  sim::HoldController hold(simulator.world());
  const Eigen::Vector3d face = simulator.world().robot().racket.translation();
  // A return from the robot's half that bounces and then meets the racket's centre: the launch
  // angle found on the predictor.
  const physics::BallPredictor& predictor = simulator.world().predictor();
  const double plane = face.x() + c.physics.ball.radius + 0.5 * c.sim.robot.racket.thickness;
  BallState best;
  double best_dz = 1e9;
  physics::Trajectory trajectory;
  for (double vz = -3.0; vz <= 3.0; vz += 0.01) {
    const BallState s{{-0.4, face.y(), 0.25}, {-4.0, 0.0, vz}, Eigen::Vector3d::Zero()};
    predictor.Predict(s, 0.0, 2.0, 0.01, trajectory);
    const auto bounce = predictor.Landing(trajectory, physics::TableHalf::kRobot);
    const auto crossing = predictor.FirstCrossingX(trajectory, plane);
    if (!bounce || !crossing || crossing->t < bounce->t) continue;
    const double dz = std::abs(crossing->state.p.z() - face.z());
    if (dz < best_dz) {
      best_dz = dz;
      best = s;
    }
  }
  ASSERT_LT(best_dz, 0.02);
  const EpisodeResult r = simulator.RunEpisode(Opening(ShotKind::kReturn, best), hold);
  ASSERT_TRUE(r.hit.has_value());
  EXPECT_EQ(r.end, EpisodeEnd::kHit);
  EXPECT_NE(r.outcome, Outcome::kMiss);
  ASSERT_TRUE(r.landing.has_value());  // the episode ends at the contact after the hit
  EXPECT_GT(r.landing->t, r.hit->t);
  EXPECT_DOUBLE_EQ(r.t_end, simulator.world().time());
  EXPECT_LT(r.closest_approach, 0.05);
  EXPECT_EQ(r.reward, sim::Reward(r, c.sim.reward));
}

TEST(Episode, BallBesideTheRacketPassesAndIsAMissWithItsClosestDistance) {
  const SimTestConfig c = LoadSimTestConfig();
  sim::Simulator simulator = MakeSimulator(c);
  sim::HoldController hold(simulator.world());
  // A return far to the side of the racket, bouncing on the robot's half.
  const EpisodeResult r = simulator.RunEpisode(
      Opening(ShotKind::kReturn, {{1.0, 0.6, 0.2}, {-6.0, 0.0, 1.0}, Eigen::Vector3d::Zero()}),
      hold);
  EXPECT_EQ(r.end, EpisodeEnd::kPassed);
  EXPECT_EQ(r.outcome, Outcome::kMiss);
  EXPECT_FALSE(r.hit.has_value());
  EXPECT_GT(r.closest_approach, 0.5);
  EXPECT_NEAR(r.reward, -1.0 - std::min(r.closest_approach, 1.0), 1e-15);
}

TEST(Episode, IllegalBouncesEndThePlay) {
  const SimTestConfig c = LoadSimTestConfig();
  sim::Simulator simulator = MakeSimulator(c);
  sim::HoldController hold(simulator.world());
  // A return that lands on the opponent's half; a serve that does not bounce on the server's half
  // first; a slow return that bounces twice on the robot's half.
  const std::vector<InitialState> cases = {
      Opening(ShotKind::kReturn, {{0.8, 0.0, 0.3}, {-0.5, 0.0, 0.0}, Eigen::Vector3d::Zero()}),
      Opening(ShotKind::kServe, {{-0.2, 0.0, 0.3}, {-3.0, 0.0, 0.0}, Eigen::Vector3d::Zero()}),
      Opening(ShotKind::kReturn, {{-0.1, 0.5, 0.15}, {-1.2, 0.0, 0.0}, Eigen::Vector3d::Zero()}),
  };
  for (const InitialState& initial : cases) {
    const EpisodeResult r = simulator.RunEpisode(initial, hold);
    EXPECT_EQ(r.end, EpisodeEnd::kIllegal) << initial.shot.p.transpose();
    EXPECT_EQ(r.outcome, Outcome::kMiss);
  }
  // A serve that bounces on the server's half and then the robot's is legal: it plays on.
  const EpisodeResult serve = simulator.RunEpisode(
      Opening(ShotKind::kServe, {{1.2, 0.6, 0.1}, {-4.0, 0.0, 0.5}, Eigen::Vector3d::Zero()}),
      hold);
  EXPECT_NE(serve.end, EpisodeEnd::kIllegal);
}

// Commands one fixed pose.
class FixedPose : public sim::RobotController {
 public:
  explicit FixedPose(robot::JointVector q) : q_(std::move(q)) {}
  void BeginEpisode(const sim::World&, const InitialState&) override {}
  void Command(double, std::span<robot::JointCommand> out) override {
    for (std::size_t j = 0; j < out.size(); ++j)
      out[j] = {q_(static_cast<Eigen::Index>(j)), 0.0};
  }

 private:
  robot::JointVector q_;
};

TEST(Episode, CollidingCommandEndsTheEpisodeWithTheCollisionReward) {
  const SimTestConfig c = LoadSimTestConfig();
  sim::Simulator simulator = MakeSimulator(c);
  robot::JointVector into_table(8);
  into_table << 0.0, 0.4, 0.0, 1.0, 1.4, 0.74, 0.0, 0.0;
  FixedPose controller(into_table);
  const EpisodeResult r = simulator.RunEpisode(
      Opening(ShotKind::kReturn, {{1.0, 0.0, 0.2}, {-6.0, 0.0, 1.0}, Eigen::Vector3d::Zero()}),
      controller);
  EXPECT_EQ(r.end, EpisodeEnd::kCollision);
  EXPECT_EQ(r.t_end, r.t_start);  // refused before the first step
  EXPECT_EQ(r.reward, c.sim.reward.collision);
}

TEST(Episode, TimeLimitEndsALongEpisode) {
  const SimTestConfig c = LoadSimTestConfig({"sim.episode.max_duration=0.01"});
  sim::Simulator simulator = MakeSimulator(c);
  sim::HoldController hold(simulator.world());
  const EpisodeResult r = simulator.RunEpisode(
      Opening(ShotKind::kReturn, {{1.0, 0.0, 0.2}, {-6.0, 0.0, 1.0}, Eigen::Vector3d::Zero()}),
      hold);
  EXPECT_EQ(r.end, EpisodeEnd::kTimeLimit);
  EXPECT_NEAR(r.t_end - r.t_start, 0.01, 1e-12);
}

// ---- The scripted robot, sensors, reproducibility ---------------------------------------------

TEST(ScriptedStriker, HitsMostBallsItPlansForAndReturnsMany) {
  const SimTestConfig c = LoadSimTestConfig();
  sim::Simulator simulator = MakeSimulator(c);
  sim::ScriptedStriker striker(simulator.world(), c.sim.scripted);
  int planned = 0, planned_hits = 0, returned = 0;
  std::vector<double> lateness;  // of the hit after the planned time [s]
  const auto episodes = SampleShots(c, simulator.world().predictor(), 40, 3);
  for (const InitialState& initial : episodes) {
    const EpisodeResult r = simulator.RunEpisode(initial, striker);
    if (striker.planned()) {
      ++planned;
      planned_hits += r.hit.has_value();
      if (r.hit) {
        lateness.push_back(r.hit->t - striker.planned_hit_time());
        // The racket meets the ball off the face's centre where the swing lags (measured up
        // to 16 ms; most within 2 ms).
        EXPECT_NEAR(lateness.back(), 0.0, 0.02);
      }
    } else {
      EXPECT_STRNE(striker.plan_status(), "planned");
    }
    returned += r.outcome == Outcome::kHitReturned;
  }
  ASSERT_FALSE(lateness.empty());
  std::nth_element(lateness.begin(), lateness.begin() + lateness.size() / 2, lateness.end());
  EXPECT_LT(std::abs(lateness[lateness.size() / 2]), 0.002);
  // Measured: 27 of 40 planned, 26 hit, 25 returned (before the strike window and the aimed
  // heading: 19 hit, 19 returned).
  EXPECT_GE(planned, 24);
  EXPECT_GE(planned_hits, planned * 9 / 10);
  EXPECT_GE(returned, planned * 8 / 10);
}

// Collects what the simulator reports.
struct Recorder : sim::EpisodeObserver {
  struct Measurement {
    std::uint32_t episode;
    double capture, arrival;
    bool spin;
  };
  std::vector<Measurement> measurements;
  std::vector<EpisodeResult> results;
  std::vector<double> starts;
  std::size_t truth = 0;
  void OnEpisodeStart(std::uint32_t, double t, const InitialState&) override {
    starts.push_back(t);
  }
  void OnTruth(std::uint32_t, double, const BallState&, bool, const sim::RobotState&) override {
    ++truth;
  }
  void OnEpisodeEnd(const EpisodeResult& r) override { results.push_back(r); }
  void OnBallPosition(std::uint32_t e, const sim::BallPositionMeasurement& m) override {
    measurements.push_back({e, m.capture_time, m.arrival_time, false});
  }
  void OnSpin(std::uint32_t e, const sim::SpinMeasurement& m) override {
    measurements.push_back({e, m.capture_time, m.arrival_time, true});
  }
};

TEST(Simulator, MeasurementsArriveInOrderFromTheGridWithinTheirEpisode) {
  const SimTestConfig c = LoadSimTestConfig();
  sim::Simulator simulator = MakeSimulator(c);
  sim::ScriptedStriker striker(simulator.world(), c.sim.scripted);
  Recorder recorder;
  for (const InitialState& initial : SampleShots(c, simulator.world().predictor(), 10, 5))
    simulator.RunEpisode(initial, striker, &recorder);
  ASSERT_EQ(recorder.results.size(), 10u);
  ASSERT_GT(recorder.measurements.size(), 1000u);
  double last_arrival = 0.0;
  for (const auto& m : recorder.measurements) {
    const EpisodeResult& r = recorder.results[m.episode];
    EXPECT_GE(m.arrival, last_arrival);
    last_arrival = m.arrival;
    EXPECT_GE(m.capture, r.t_start - 1e-12);
    EXPECT_LE(m.capture, r.t_end + 1e-12);
    const auto& p = m.spin ? c.sensors.spin.latency_min : c.sensors.ball_position.latency_min;
    const auto& q = m.spin ? c.sensors.spin.latency_max : c.sensors.ball_position.latency_max;
    EXPECT_GE(m.arrival - m.capture, p - 1e-12);
    EXPECT_LE(m.arrival - m.capture, q + 1e-12);
    const double grid = m.capture / 0.005;
    EXPECT_NEAR(grid, std::round(grid), 1e-6);
    // Delivered before the next episode starts.
    if (m.episode + 1 < recorder.starts.size()) {
      EXPECT_LE(m.arrival, recorder.starts[m.episode + 1]);
    }
  }
  // Episodes follow each other after the configured gap.
  for (std::size_t i = 1; i < recorder.results.size(); ++i)
    EXPECT_NEAR(recorder.starts[i] - recorder.results[i - 1].t_end, c.sim.episode.gap, 1e-9);
}

TEST(Simulator, SameSeedAndConfigReproduceEveryEpisodeBitForBit) {
  const SimTestConfig c = LoadSimTestConfig();
  const auto run = [&](const SimTestConfig& config) {
    sim::Simulator simulator = MakeSimulator(config);
    sim::ScriptedStriker striker(simulator.world(), config.sim.scripted);
    std::vector<EpisodeResult> results;
    for (const InitialState& initial : SampleShots(config, simulator.world().predictor(), 12, 9))
      results.push_back(simulator.RunEpisode(initial, striker));
    return results;
  };
  const auto a = run(c);
  const auto b = run(c);
  const auto other = run(LoadSimTestConfig({"sim.seed=99"}));
  ASSERT_EQ(a.size(), b.size());
  bool differs = false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].t_end, b[i].t_end);
    EXPECT_EQ(a[i].reward, b[i].reward);
    EXPECT_EQ(a[i].hit.has_value(), b[i].hit.has_value());
    if (a[i].hit && b[i].hit) {
      EXPECT_EQ(a[i].hit->v, b[i].hit->v);
    }
    differs = differs || a[i].reward != other[i].reward;
  }
  EXPECT_TRUE(differs);  // the sensors' and bounces' seed changes the play
}

TEST(SimConfig, GapShorterThanALatencyAndOffGridPeriodsAreRefused) {
  EXPECT_THAT([] { LoadSimTestConfig({"sim.episode.gap=0.01"}); },
              ::testing::ThrowsMessage<core::ConfigError>(::testing::HasSubstr("sim.episode.gap")));
  // Longer than every latency (spin's cut to 25 ms) but shorter than the spin's 30 ms contact
  // blackout: refused when the configuration is read, not only when a simulator is built.
  EXPECT_NO_THROW(
      LoadSimTestConfig({"sim.sensors.spin.latency_max=0.025", "sim.episode.gap=0.03"}));
  EXPECT_THAT(
      [] {
        LoadSimTestConfig({"sim.sensors.spin.latency_max=0.025", "sim.episode.gap=0.027"});
      },
      ::testing::ThrowsMessage<core::ConfigError>(::testing::HasSubstr("sim.episode.gap")));
  const SimTestConfig off_grid = LoadSimTestConfig({"sim.sensors.ball_position.period=0.0055"});
  EXPECT_THAT([&] { MakeSimulator(off_grid); },
              ::testing::ThrowsMessage<core::ConfigError>(
                  ::testing::HasSubstr("sim.sensors.ball_position.period")));
}

}  // namespace
}  // namespace ace::test
