// The simulator's MCAP log: reproducible byte for byte, and its measured sensor statistics
// matching the configured models within sampling error on more than 10^4 samples.
#include "ace/app/sim_log.hpp"

#include <TruthEvent.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "ace/app/ball_log.hpp"
#include "ace/app/config.hpp"
#include "ace/app/sim_stats.hpp"
#include "ace/io/mcap_reader.hpp"
#include "ace/msgs/cdr.hpp"
#include "ace/spin/evt3.hpp"
#include "mask_log.hpp"
#include "source_tree.hpp"
#include "test_scale.hpp"

namespace ace::app {
namespace {

std::vector<std::string> SourceTreePaths(std::vector<std::string> overrides = {}) {
  std::vector<std::string> all = test::SourceTreeDataPaths();
  all.insert(all.end(), overrides.begin(), overrides.end());
  return all;
}

std::filesystem::path TempPath(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("ace_sim_log_test_" + std::to_string(::getpid()) + "_" + name);
}

std::string Bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Plays `episodes` episodes with the scripted robot into `path`, as `ace-tool sim run` does.
void Record(const AceConfig& config, std::size_t episodes, const std::filesystem::path& path) {
  sim::Simulator simulator(config.physics, config.joint_dynamics, config.joint_limits, config.sim,
                           config.world);
  const sim::InitialStateSampler sampler(config.shots, simulator.world().predictor());
  sim::ScriptedStriker striker(simulator.world(), config.world.scripted);
  SimLogWriter log(path, config.log, config.resolved_yaml);
  core::Rng rng = core::Rng(config.sim.seed).Fork(sim::kShotSamplingStream);
  for (std::size_t i = 0; i < episodes; ++i)
    simulator.RunEpisode(sampler.Sample(rng), striker, &log);
  log.Close();
}

TEST(SimLog, SameSeedAndConfigWriteTheSameFileByteForByte) {
  const AceConfig config = LoadAceConfig(std::nullopt, SourceTreePaths());
  const auto a = TempPath("a.mcap");
  const auto b = TempPath("b.mcap");
  const auto c = TempPath("c.mcap");
  Record(config, 6, a);
  Record(config, 6, b);
  Record(LoadAceConfig(std::nullopt, SourceTreePaths({"sim.seed=5"})), 6, c);
  EXPECT_EQ(Bytes(a), Bytes(b));
  EXPECT_NE(Bytes(a), Bytes(c));

  io::McapReader reader(a);
  std::map<std::string, std::size_t> counts;
  std::map<std::string, std::uint64_t> last_time;
  bool ordered = true;
  std::uint64_t previous = 0;
  reader.ReadMessages([&](const io::McapMessage& m) {
    ++counts[m.channel->topic];
    ordered = ordered && m.log_time_ns >= previous;  // the file is in log-time order
    previous = m.log_time_ns;
  });
  EXPECT_TRUE(ordered);
  EXPECT_GT(counts[std::string(kTruthBallTopic)], 1000u);
  EXPECT_EQ(counts[std::string(kTruthBallTopic)], counts[std::string(kTruthRobotTopic)]);
  EXPECT_GT(counts[std::string(kBallPositionTopic)], 100u);
  EXPECT_GT(counts[std::string(kSpinTopic)], 100u);
  EXPECT_GE(counts[std::string(kTruthEventsTopic)], 12u);  // a start and an end per episode
  for (const auto& p : {a, b, c})
    std::filesystem::remove(p);
}

// `sim run --render events`: each unit's events are one EVT 3.0 stream over its topic's messages,
// decoding without a fault to what the writer counted; one command per gaze period; and the same
// seed writes the same file. Two short episodes (the second starts the ball anew), one unit.
TEST(SimLog, TheGcsUnitsEventsDecodeAsOneStreamPerUnitAndRepeatByteForByte) {
  if (test::kSweepDivisor > 1)
    GTEST_SKIP() << "the renderer takes minutes under the sanitizers: the Release build runs it";
  AceConfig config =
      LoadAceConfig(std::nullopt, SourceTreePaths({"sim.episode.max_duration=0.06"}));
  config.gaze.systems.resize(1);
  const auto a = TempPath("gcs_a.mcap");
  const auto b = TempPath("gcs_b.mcap");
  const std::uint64_t events = test::RecordGcsEventLog(config, 2, a);
  EXPECT_EQ(test::RecordGcsEventLog(config, 2, b), events);
  EXPECT_EQ(Bytes(a), Bytes(b));
  EXPECT_GT(events, 10000u);

  io::McapReader reader(a);
  std::vector<std::uint8_t> stream;
  std::size_t states = 0, truths = 0;
  std::vector<std::int64_t> episode_starts, episode_ends;
  reader.ReadMessages([&](const io::McapMessage& m) {
    if (m.channel->topic == GcsEventsTopic(0)) {
      EXPECT_EQ(m.channel->message_encoding, kGcsEventsEncoding);
      const auto* bytes = reinterpret_cast<const std::uint8_t*>(m.data.data());
      stream.insert(stream.end(), bytes, bytes + m.data.size());
    }
    if (m.channel->topic == GcsStateTopic(0)) ++states;
    if (m.channel->topic == kTruthBallTopic) ++truths;
    if (m.channel->topic == kTruthEventsTopic) {
      msgs::TruthEvent e;
      ASSERT_TRUE(msgs::DecodeCdr(m.data, e));
      if (e.kind() == msgs::EVENT_EPISODE_START) episode_starts.push_back(e.stamp_ns());
      if (e.kind() == msgs::EVENT_EPISODE_END) episode_ends.push_back(e.stamp_ns());
    }
  });
  const spin::DecodedEvt3 decoded = spin::DecodeEvt3(stream, config.event_cameras.camera.sensor);
  EXPECT_EQ(decoded.events.size(), events);
  EXPECT_FALSE(decoded.counters.Repaired());
  // In the pause between the episodes the old ball lies still and the mirrors settle on their
  // last command (its ramp times out after 10 ms): after 50 ms, background noise only (0.1 Hz
  // per pixel of the 320 x 320 crop, some 500 events in the last 50 ms), no new ball flying in.
  ASSERT_EQ(episode_starts.size(), 2u);
  ASSERT_FALSE(episode_ends.empty());
  const std::int64_t gap_begin_us = episode_ends.front() / 1000 + 50'000;
  const std::int64_t gap_end_us = episode_starts.back() / 1000;
  ASSERT_GT(gap_end_us - gap_begin_us, 40'000);
  const auto in_gap = std::count_if(
      decoded.events.begin(), decoded.events.end(),
      [&](const spin::Event& e) { return e.t_us >= gap_begin_us && e.t_us < gap_end_us; });
  EXPECT_LT(in_gap, 1500) << "events while no ball flies";
  // 500 Hz commands on the 1 ms truth: one per two truth steps (an episode's start reports its
  // time twice).
  EXPECT_NEAR(static_cast<double>(states), static_cast<double>(truths) / 2.0, 4.0);
  for (const auto& p : {a, b})
    std::filesystem::remove(p);
}

// |measured - expected| within `sigmas` standard errors.
void ExpectWithin(double measured, double expected, double standard_error, const char* what,
                  double sigmas = 5.0) {
  EXPECT_LE(std::abs(measured - expected), sigmas * standard_error)
      << what << ": measured " << measured << ", configured " << expected << ", standard error "
      << standard_error;
}

void ExpectDropout(const DropoutStats& d, double p, const char* what) {
  ASSERT_GT(d.expected, 0u) << what;
  ExpectWithin(d.rate(), p, std::sqrt(p * (1.0 - p) / static_cast<double>(d.expected)), what);
}

void ExpectUniformLatency(const SampleStats& s, double lo, double hi, const char* what) {
  const double width = hi - lo;
  ExpectWithin(s.mean, 0.5 * (lo + hi), width / std::sqrt(12.0 * static_cast<double>(s.n)), what);
  EXPECT_GE(s.min, lo - 1e-9) << what;
  EXPECT_LE(s.max, hi + 1e-9) << what;
  // With 10^4 samples the extremes come within 0.1 % of the range of its ends.
  EXPECT_LT(s.min, lo + 1e-3 * width) << what;
  EXPECT_GT(s.max, hi - 1e-3 * width) << what;
}

// The relative standard error of a standard deviation estimated from n samples: 1 / sqrt(2n).
double StdError(double sigma, double n) {
  return sigma / std::sqrt(2.0 * n);
}

TEST(SimStats, MeasuredSensorStatisticsMatchTheConfigurationOnTenThousandSamples) {
  const AceConfig config = LoadAceConfig(std::nullopt, SourceTreePaths());
  const auto path = TempPath("stats.mcap");
  Record(config, 70, path);
  const SimLogStats s = ComputeSimLogStats(path);
  std::filesystem::remove(path);
  const sim::SensorModelsConfig& c = config.sim;
  EXPECT_EQ(s.episodes, 70u);
  EXPECT_EQ(s.unmatched, 0u);
  ASSERT_GE(s.position_dropout.received, 10000u);
  ASSERT_GE(s.spin_dropout.received, 10000u);
  EXPECT_EQ(s.config.resolved_yaml, config.resolved_yaml);

  ExpectDropout(s.position_dropout, c.ball_position.dropout, "position dropout");
  ExpectUniformLatency(s.position_latency, c.ball_position.latency_min, c.ball_position.latency_max,
                       "position latency");
  for (const SampleStats& axis : s.position_error) {
    const double n = static_cast<double>(axis.n);
    ExpectWithin(axis.mean, 0.0, c.ball_position.noise_std / std::sqrt(n), "position noise mean");
    ExpectWithin(axis.std, c.ball_position.noise_std, StdError(c.ball_position.noise_std, n),
                 "position noise std");
  }

  ExpectDropout(s.spin_dropout, c.spin.dropout, "spin dropout");
  ASSERT_GE(s.spin_dropout_blackout.expected, 100u);  // the scripted robot hits often
  ExpectDropout(s.spin_dropout_blackout, c.spin.dropout_after_contact, "spin dropout after racket");
  ExpectUniformLatency(s.spin_latency, c.spin.latency_min, c.spin.latency_max, "spin latency");
  const SpinErrorStats& e = s.spin_error;
  ASSERT_GE(e.samples, 10000u);
  ASSERT_GE(e.stretches, 100u);
  const double dof = static_cast<double>(e.samples - e.stretches);
  const double m = static_cast<double>(e.stretches);
  ExpectWithin(e.magnitude_noise, c.spin.magnitude_noise_std,
               StdError(c.spin.magnitude_noise_std, dof), "spin magnitude noise");
  ExpectWithin(e.axis_noise, c.spin.axis_noise_std, StdError(c.spin.axis_noise_std, dof),
               "spin axis noise");
  // A bias is one draw per stretch: m draws, each mean still carrying some noise (hence 1.5).
  ExpectWithin(e.magnitude_bias, c.spin.magnitude_bias_std,
               1.5 * StdError(c.spin.magnitude_bias_std, m), "spin magnitude bias");
  ExpectWithin(e.axis_bias, c.spin.axis_bias_std, 1.5 * StdError(c.spin.axis_bias_std, m),
               "spin axis bias");
}

TEST(SimStats, LogsThatAreNotFromTheSimulatorAreRefusedByName) {
  const auto path = TempPath("ball.mcap");
  {
    BallLogWriter log(path, {}, "");
    log.WriteState(0.0, {});
  }
  EXPECT_THAT(
      [&] { ComputeSimLogStats(path); },
      ::testing::ThrowsMessage<std::runtime_error>(::testing::AllOf(
          ::testing::HasSubstr(path.string()), ::testing::HasSubstr("not a simulator log"))));
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace ace::app
