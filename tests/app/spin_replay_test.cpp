// `ace-tool replay spin` and `eval spin` on a rendered flight: the simulator's GCS units follow
// the ball and render its events; the replay estimates the spin from them, view by view, fuses
// the views, and reproduces itself bit for bit.
#include "ace/app/spin_replay.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "ace/app/sim_log.hpp"
#include "mask_log.hpp"
#include "source_tree.hpp"
#include "test_scale.hpp"

namespace ace::app {
namespace {

using ::testing::HasSubstr;

std::filesystem::path TempPath(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("ace_spin_replay_test_" + std::to_string(::getpid()) + "_" + name);
}

AceConfig Config(std::vector<std::string> overrides = {}) {
  std::vector<std::string> all = test::SourceTreeDataPaths();
  all.insert(all.end(), overrides.begin(), overrides.end());
  return LoadAceConfig(std::nullopt, all);
}

constexpr double kRps = 2.0 * std::numbers::pi;

// One unit (robot_end, which sees the whole flight) over one 0.3 s episode.
TEST(SpinReplay, EstimatesARenderedFlightsSpinAndRepeatsItselfBitForBit) {
  if (test::kSweepDivisor > 1)
    GTEST_SKIP() << "the renderer takes minutes under the sanitizers: the Release build runs it";
  AceConfig config = Config({"sim.episode.max_duration=0.3"});
  config.gaze.systems = {config.gaze.systems.back()};
  const auto log = TempPath("sim.mcap");
  const auto a = TempPath("a.mcap");
  const auto b = TempPath("b.mcap");
  ASSERT_GT(test::RecordGcsEventLog(config, 1, log), 100000u);
  const SpinReplayReport report = ReplaySpin(log, a, config);
  ReplaySpin(log, b, config);
  EXPECT_EQ(report.units, 1u);
  ASSERT_EQ(report.decoding.size(), 1u);
  EXPECT_FALSE(report.decoding[0].Repaired());
  EXPECT_GT(report.windows, 40u);
  EXPECT_GT(report.statuses.at("ok"), report.windows / 2);
  auto ma = test::MessagesByTopic(a);
  auto mb = test::MessagesByTopic(b);
  ASSERT_EQ(ma[SpinViewTopic(0)].size(), report.windows);
  EXPECT_EQ(ma[SpinViewTopic(0)], mb[SpinViewTopic(0)]);
  EXPECT_EQ(ma[std::string(kSpinFusedTopic)], mb[std::string(kSpinFusedTopic)]);
  // (the timing channel holds wall times: the one thing a replay does not reproduce)
  EXPECT_EQ(ma[std::string(kSpinTimingTopic)].size(), mb[std::string(kSpinTimingTopic)].size());

  const SpinEvaluation e = EvaluateSpin(a, 5.0 * kRps);
  ASSERT_EQ(e.views.size(), 1u);
  const SpinErrors& view = e.views[0];
  std::printf(
      "replay spin, robot_end: %llu windows, %llu estimates; magnitude error median %.2f %%, axis "
      "%.2f deg; fused median %.2f %%, %.2f deg; latency median %.2f ms; centre error median "
      "%.2f mm\n",
      static_cast<unsigned long long>(report.windows),
      static_cast<unsigned long long>(view.estimates), view.magnitude.median, view.axis.median,
      e.fused.magnitude.median, e.fused.axis.median, e.latency.median * 1e3, e.centre.median * 1e3);
  ASSERT_GT(view.magnitude.count, 20u);
  // The bars (medians 2 % and 3 degrees) through the whole path: the rays through the
  // moving mirrors, the tracker's centre refined from the events, the starts, the fusion
  // (docs/spin.md has the figures of a longer log). A ray or time off by a frame's worth gives
  // tens of percent and degrees; the tracker's centre alone gives about 2.6 % here.
  EXPECT_LT(view.magnitude.median, 2.0);
  EXPECT_LT(view.axis.median, 3.0);
  EXPECT_LT(e.centre.median, 1e-3);
  EXPECT_EQ(e.fused.estimates, report.fused_valid);
  EXPECT_LT(e.fused.magnitude.median, 2.0);
  EXPECT_LT(e.fused.axis.median, 3.0);
  ASSERT_EQ(e.tracking.size(), 1u);
  EXPECT_GT(e.tracking_within_20px[0], 0.8);
  EXPECT_GT(e.latency.median, 0.0);
  EXPECT_EQ(view.no_truth, 0u);

  // 5 ms windows put their middles between the truth's 1 ms samples: the nearest one is taken.
  AceConfig short_windows = config;
  short_windows.spin.window = 0.005;
  ReplaySpin(log, b, short_windows);
  const SpinEvaluation s = EvaluateSpin(b, 5.0 * kRps);
  ASSERT_EQ(s.views.size(), 1u);
  EXPECT_EQ(s.views[0].no_truth, 0u);
  EXPECT_GT(s.views[0].magnitude.count, 20u);
  for (const auto& p : {log, a, b})
    std::filesystem::remove(p);
}

TEST(SpinReplay, LogsWithoutWhatIsNeededAreRefusedByName) {
  const AceConfig config = Config({"sim.episode.max_duration=0.05"});
  const auto plain = TempPath("plain.mcap");
  {
    sim::Simulator simulator(config.physics, config.joint_dynamics, config.joint_limits, config.sim,
                             config.world);
    sim::HoldController hold(simulator.world());
    SimLogWriter writer(plain, config.log, config.resolved_yaml);
    const sim::InitialStateSampler sampler(config.shots, simulator.world().predictor());
    core::Rng rng(1);
    simulator.RunEpisode(sampler.Sample(rng), hold, &writer);
    writer.Close();
  }
  try {
    ReplaySpin(plain, TempPath("x.mcap"), config);
    FAIL() << "a log without GCS events was replayed";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(plain.string()));
    EXPECT_THAT(e.what(), HasSubstr("--render events"));
  }
  try {
    EvaluateSpin(plain, 0.0);
    FAIL() << "a log without spin estimates was evaluated";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("replay spin"));
  }
  EXPECT_THROW(ReplaySpin(TempPath("missing.mcap"), TempPath("y.mcap"), config),
               std::runtime_error);
  for (const auto& p : {plain, TempPath("x.mcap"), TempPath("y.mcap")})
    std::filesystem::remove(p);
}

}  // namespace
}  // namespace ace::app
