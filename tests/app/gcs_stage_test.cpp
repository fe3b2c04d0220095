// The gaze control as the controller runs it: from the perception's track snapshots, every unit's
// command aims at where the ball will be when the mirrors get there; without a track, or once it
// is lost, the units look at the home point; the recorded message says what the controller
// cannot know; a step does not allocate.
#include "ace/app/gcs_stage.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "ace/core/random.hpp"
#include "ace/physics/predictor.hpp"
#include "allocation_counter.hpp"
#include "source_tree.hpp"

namespace ace::app {
namespace {

constexpr std::int64_t kFrameNs = 5'000'000;  // the cameras' 200 Hz

AceConfig Config() {
  return LoadAceConfig(std::nullopt, test::SourceTreeDataPaths());
}

double MirrorLag(const spin::GcsGeometry& g) {
  return std::max(g.mirror_dynamics[0].Lag(), g.mirror_dynamics[1].Lag());
}

TEST(GcsStage, AimsEveryUnitWhereTheBallWillBeWhenTheMirrorsGetThere) {
  const AceConfig config = Config();
  const physics::BallPredictor predictor(config.physics);
  // A topspin return from the opponent towards the robot, bouncing on the robot's half.
  physics::BallState start;
  start.p = {1.6, 0.2, 0.3};
  start.v = {-7.0, -0.3, 2.2};
  start.w = {0.0, -150.0, 10.0};
  physics::Trajectory truth;
  predictor.Predict(start, 0.0, 0.7, 0.0005, truth);
  ASSERT_EQ(truth.events.front().surface, physics::ContactSurface::kTable);  // at 0.44 s
  ASSERT_FALSE(truth.events.empty());

  // The perception's tracker as the perception thread runs it (1 mm noise), its snapshot after
  // every frame; the stage steps at its own rate between them.
  perception::BallTracker tracker(config.physics, config.perception.pipeline.tracker);
  tracker.SetSpin(start.w);
  GcsStage stage(config);
  ASSERT_EQ(stage.units(), 3u);
  core::Rng rng(3);
  std::vector<double> errors_px;
  std::int64_t next_frame = 0;
  for (std::int64_t now = 0; now <= 520'000'000; now += stage.period_ns()) {
    while (next_frame <= now) {
      const double t = static_cast<double>(next_frame) * 1e-9;
      const Eigen::Vector3d noise(rng.Normal(), rng.Normal(), rng.Normal());
      tracker.Update(t, predictor.StateAt(truth, t)->p + 1e-3 * noise,
                     Eigen::Matrix3d::Identity() * 1e-6);
      stage.SetTrack(tracker.Snapshot());
      next_frame += kFrameNs;
    }
    const auto commands = stage.Step(now);
    ASSERT_EQ(commands.size(), 3u);
    for (const GcsCommandSample& c : commands) {
      EXPECT_EQ(c.stamp_ns, now);
      ASSERT_TRUE(c.command.tracking) << now;
      // Once the track has converged (10 frames): the true ball, a mirror lag after the command,
      // seen through the commanded mirrors.
      if (now < 50'000'000) continue;
      const spin::GcsGeometry& g = stage.controller(c.unit).geometry();
      const double t_there = static_cast<double>(now) * 1e-9 + MirrorLag(g);
      const auto ball = predictor.StateAt(truth, t_there);
      ASSERT_TRUE(ball.has_value());
      errors_px.push_back(spin::ImageOffset(g, c.command.state, ball->p).norm());
    }
  }
  ASSERT_GT(errors_px.size(), 400u);
  std::sort(errors_px.begin(), errors_px.end());
  const double median = errors_px[errors_px.size() / 2];
  const double p99 = errors_px[errors_px.size() * 99 / 100];
  RecordProperty("median_px", std::to_string(median));
  RecordProperty("p99_px", std::to_string(p99));
  // The crop is 320 px across; measured 1.9 px median, 4.6 px p99 (the bounce at 0.44 s included).
  EXPECT_LT(median, 5.0);
  EXPECT_LT(p99, 15.0);
}

TEST(GcsStage, LooksAtTheHomePointWithoutATrackAndOnceItIsLost) {
  const AceConfig config = Config();
  GcsStage stage(config);
  const auto home = stage.Step(0);
  for (const GcsCommandSample& c : home) {
    EXPECT_FALSE(c.command.tracking);
    const spin::GcsGeometry& g = stage.controller(c.unit).geometry();
    EXPECT_LT(spin::ImageOffset(g, c.command.state, config.gaze.home_point).norm(), 1e-2);
  }
  perception::BallTracker tracker(config.physics, config.perception.pipeline.tracker);
  tracker.Update(0.010, {0.5, 0.0, 0.4}, Eigen::Matrix3d::Identity() * 1e-6);
  tracker.Update(0.015, {0.47, 0.0, 0.4}, Eigen::Matrix3d::Identity() * 1e-6);
  stage.SetTrack(tracker.Snapshot());
  for (const GcsCommandSample& c : stage.Step(16'000'000))
    EXPECT_TRUE(c.command.tracking);
  // No newer snapshot: lost after perception.pipeline.tracker.lost_after.
  const auto lost_at = static_cast<std::int64_t>(
      (0.015 + config.perception.pipeline.tracker.lost_after) * 1e9 + 2e6);
  for (const GcsCommandSample& c : stage.Step(lost_at))
    EXPECT_FALSE(c.command.tracking);
  for (std::size_t k = 0; k < stage.units(); ++k) {
    EXPECT_EQ(stage.controller(k).counters().commands, 3u);
    EXPECT_EQ(stage.controller(k).counters().home, 2u);
  }
  EXPECT_EQ(stage.tracking_commands(), 3u);  // one per unit
  EXPECT_EQ(stage.unit_names(), (std::vector<std::string>{"side_right", "side_left", "robot_end"}));
}

TEST(GcsStage, TheRecordedCommandLeavesWhatTheControllerCannotKnowUnknown) {
  GcsCommandSample s;
  s.stamp_ns = 123;
  s.unit = 2;
  s.command.state.mirror = {0.1, -0.2};
  s.command.state.focus = 0.4;
  s.command.rate.mirror = {1.0, 2.0};
  s.command.rate.focus = 3.0;
  s.command.tracking = true;
  s.command.within_limits = false;
  const msgs::GazeState m = ToGazeStateMessage(s, "robot_end");
  EXPECT_EQ(m.stamp_ns(), 123);
  EXPECT_EQ(m.unit(), 2);
  EXPECT_EQ(m.name(), "robot_end");
  EXPECT_EQ(m.command_mirror()[0], 0.1);
  EXPECT_EQ(m.command_mirror()[1], -0.2);
  EXPECT_EQ(m.command_focus(), 0.4);
  EXPECT_EQ(m.command_rate()[2], 3.0);
  EXPECT_TRUE(m.tracking());
  EXPECT_FALSE(m.within_limits());
  EXPECT_TRUE(std::isnan(m.mirror()[0]) && std::isnan(m.mirror()[1]) && std::isnan(m.focus()));
  EXPECT_TRUE(std::isnan(m.tracking_error_px()));
  EXPECT_TRUE(std::isnan(m.blur_px()));
}

TEST(GcsStage, AStepDoesNotAllocate) {
  const AceConfig config = Config();
  GcsStage stage(config);
  perception::BallTracker tracker(config.physics, config.perception.pipeline.tracker);
  tracker.Update(0.000, {1.5, 0.0, 0.3}, Eigen::Matrix3d::Identity() * 1e-6);
  tracker.Update(0.005, {1.46, 0.0, 0.31}, Eigen::Matrix3d::Identity() * 1e-6);
  const perception::TrackSnapshot snapshot = tracker.Snapshot();
  stage.Step(1'000'000);
  const std::uint64_t before = test::AllocationCount();
  for (std::int64_t now = 6'000'000; now < 40'000'000; now += stage.period_ns()) {
    stage.SetTrack(snapshot);
    stage.Step(now);
  }
  EXPECT_EQ(test::AllocationCount(), before);
}

}  // namespace
}  // namespace ace::app
