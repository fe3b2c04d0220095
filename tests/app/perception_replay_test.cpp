// The perception pipeline on recorded simulator logs: the replay reproduces its output bit for
// bit, meets issue 4's accuracy on the default noise, degrades by a measured amount with four
// of nine cameras dropped, and survives damaged datagrams in the log.
#include "ace/app/perception_replay.hpp"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "ace/app/sim_log.hpp"
#include "ace/io/mcap_reader.hpp"
#include "ace/io/mcap_writer.hpp"
#include "ace/robot/collision.hpp"
#include "ace/robot/kinematics.hpp"
#include "mask_log.hpp"
#include "source_tree.hpp"
#include "test_scale.hpp"

namespace ace::app {
namespace {

using ::testing::HasSubstr;

std::filesystem::path TempPath(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("ace_perception_replay_test_" + std::to_string(::getpid()) + "_" + name);
}

AceConfig Config() {
  return LoadAceConfig(std::nullopt, test::SourceTreeDataPaths());
}

class PerceptionReplay : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    log_ = new std::filesystem::path(TempPath("sim.mcap"));
    // (one episode under the sanitizers, whose unoptimised renderer is some 100 times slower)
    test::RecordMaskLog(Config(), test::kSweepDivisor > 1 ? 1 : 8, *log_);
  }
  static void TearDownTestSuite() {
    std::filesystem::remove(*log_);
    delete log_;
  }
  static std::filesystem::path* log_;
};
std::filesystem::path* PerceptionReplay::log_ = nullptr;

// (one test for the recording and the replay's reproduction: each test process records anew)
TEST_F(PerceptionReplay, TheMasksAreRecordedInOrderAndReplayedBitForBit) {
  io::McapReader reader(*log_);
  std::set<std::string> mask_topics;
  std::uint64_t last = 0;
  std::size_t out_of_order = 0;
  std::size_t masks = 0;
  reader.ReadMessages([&](const io::McapMessage& m) {
    out_of_order += m.log_time_ns < last;
    last = std::max(last, m.log_time_ns);
    if (m.channel->message_encoding == kCameraMaskEncoding) {
      mask_topics.insert(m.channel->topic);
      ++masks;
      // Arrival 3 ms (sim.cameras.latency) after the exposure.
      EXPECT_EQ(m.log_time_ns - m.publish_time_ns, 3'000'000u);
    }
  });
  EXPECT_EQ(out_of_order, 0u);
  EXPECT_EQ(mask_topics.size(), 9u);
  EXPECT_TRUE(mask_topics.count("/camera/8/mask"));
  EXPECT_GT(masks, 500u);

  const AceConfig config = Config();
  const auto a = TempPath("a.mcap");
  const auto b = TempPath("b.mcap");
  const PerceptionReplayReport report = ReplayPerception(*log_, a, config);
  ReplayPerception(*log_, b, config);
  EXPECT_GT(report.datagrams, 500u);
  EXPECT_GT(report.spin_measurements, 50u);
  auto ma = test::MessagesByTopic(a);
  auto mb = test::MessagesByTopic(b);
  ASSERT_GT(ma[std::string(kPerceptionPointTopic)].size(), 50u);
  EXPECT_EQ(ma[std::string(kPerceptionPointTopic)], mb[std::string(kPerceptionPointTopic)]);
  EXPECT_EQ(ma[std::string(kPerceptionStateTopic)], mb[std::string(kPerceptionStateTopic)]);
  // (the timing channel holds wall times: the one thing a replay does not reproduce)
  EXPECT_EQ(ma[std::string(kPerceptionTimingTopic)].size(),
            mb[std::string(kPerceptionTimingTopic)].size());
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

TEST_F(PerceptionReplay, MeetsTheAccuracyTargetsAndLosesAMeasuredAmountWithFourCamerasDropped) {
  const AceConfig config = Config();
  const auto all = TempPath("all.mcap");
  const auto five = TempPath("five.mcap");
  ReplayPerception(*log_, all, config);
  const PerceptionReplayReport dropped = ReplayPerception(*log_, five, config, {0, 2, 4, 6});
  EXPECT_GT(dropped.dropped_datagrams, 200u);
  const PerceptionEvaluation e = EvaluatePerception(all, -1.5, 0.1);
  const PerceptionEvaluation d = EvaluatePerception(five, -1.5, 0.1);
  // Issue 4: 3D RMS <= 2 mm, velocity RMS <= 0.05 m/s at the hitting plane.
  EXPECT_LT(e.point_error.rms, 2e-3);
  ASSERT_GT(e.plane_velocity_error.count, test::kSweepDivisor > 1 ? 0u : 20u);
  EXPECT_LT(e.plane_velocity_error.rms, 0.05);
  EXPECT_GT(e.frames_detected, 0.99 * static_cast<double>(e.frames_in_view));
  // Five cameras: still within the targets, the points measurably worse.
  EXPECT_LT(d.point_error.rms, 2e-3);
  // (the sanitizer build's single episode is too few for the comparison: there a dropped
  // camera's partly occluded views can weigh more than the views lost)
  if (test::kSweepDivisor == 1) {
    EXPECT_GT(d.point_error.rms, e.point_error.rms);
  }
  EXPECT_LT(d.plane_velocity_error.rms, 0.05);
  EXPECT_GT(d.frames_detected, 0.95 * static_cast<double>(d.frames_in_view));
  RecordProperty("point_rms_mm_nine", std::to_string(1e3 * e.point_error.rms));
  RecordProperty("point_rms_mm_five", std::to_string(1e3 * d.point_error.rms));
  RecordProperty("plane_v_rms_nine", std::to_string(e.plane_velocity_error.rms));
  RecordProperty("plane_v_rms_five", std::to_string(d.plane_velocity_error.rms));
  std::filesystem::remove(all);
  std::filesystem::remove(five);
}

TEST(PerceptionReplayInput, DamagedDatagramsAreCountedAndALogWithoutMasksIsRefused) {
  const AceConfig config = Config();
  const auto damaged = TempPath("damaged.mcap");
  {
    io::McapWriter writer(damaged);
    const std::uint16_t channel = writer.AddChannel(0, CameraMaskTopic(0), kCameraMaskEncoding);
    const std::vector<std::byte> garbage(30, std::byte{0x41});
    const std::vector<std::byte> empty;
    writer.Write(channel, 1000, 1000, garbage);
    writer.Write(channel, 2000, 2000, empty);
    writer.Close();
  }
  const auto out = TempPath("out.mcap");
  const PerceptionReplayReport r = ReplayPerception(damaged, out, config);
  EXPECT_EQ(r.datagrams, 2u);
  EXPECT_EQ(r.assembly.decode_errors[static_cast<int>(perception::MaskPacketError::kTruncated)],
            2u);
  EXPECT_EQ(r.pipeline.frames, 0u);
  // Nothing to evaluate against: no truth in that log.
  EXPECT_THROW(EvaluatePerception(out, -1.5, 0.1), std::runtime_error);

  const auto no_masks = TempPath("no_masks.mcap");
  {
    io::McapWriter writer(no_masks);
    writer.Close();
  }
  try {
    ReplayPerception(no_masks, out, config);
    FAIL() << "replayed a log without masks";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(no_masks.string()));
    EXPECT_THAT(e.what(), HasSubstr("--render cameras"));
  }
  std::filesystem::remove(damaged);
  std::filesystem::remove(no_masks);
  std::filesystem::remove(out);
}

// A ball right behind one of the robot's links, as camera 0 sees it, is hidden; moved aside it
// is seen.
TEST(CameraMaskRecording, TheRobotsLinksHideTheBall) {
  std::vector<std::string> overrides = test::SourceTreeDataPaths();
  overrides.push_back("sim.cameras.false_blobs=0");
  const AceConfig config = LoadAceConfig(std::nullopt, overrides);
  const auto rig = perception::ReadRigCalibrations(config.cameras.calibration);
  const perception::CameraModel camera(rig[0]);
  sim::RobotState robot;
  robot.q = Eigen::Map<const Eigen::VectorXd>(
      config.world.robot.ready.data(), static_cast<Eigen::Index>(config.world.robot.ready.size()));
  robot.qd = robot::JointVector::Zero(robot.q.size());
  robot.racket = robot::RobotKinematics(config.world.robot.urdf).RacketPose(robot.q);
  const robot::CollisionModel model(config.world.robot.urdf, config.world.robot.collision);
  std::vector<robot::CollisionModel::PosedShape> shapes;
  model.PosedShapes(robot.q, shapes);
  const robot::Capsule* link = nullptr;
  for (const auto& s : shapes) {
    if (s.shape->name == "forearm") link = &s.shape->capsule;
  }
  ASSERT_NE(link, nullptr);
  const Eigen::Vector3d middle = 0.5 * (link->a + link->b);
  const Eigen::Vector3d away = (middle - camera.centre()).normalized();
  const Eigen::Vector3d hidden = middle + 0.3 * away;
  const Eigen::Vector3d aside = hidden + 0.3 * away.cross(Eigen::Vector3d::UnitZ()).normalized();

  const auto path = TempPath("occlusion.mcap");
  {
    SimLogWriter log(path, config.log, config.resolved_yaml);
    std::vector<perception::CameraModel> models(rig.begin(), rig.end());
    log.EnableCameraMasks(std::move(models), config.cameras, config.joint_dynamics.command_period,
                          config.physics.ball.radius, config.world.robot, config.sim.seed);
    physics::BallState ball;
    ball.p = hidden;
    log.OnTruth(0, 0.0, ball, true, robot);
    ball.p = aside;
    log.OnTruth(0, 0.005, ball, true, robot);
    log.Close();
  }
  std::vector<std::uint32_t> runs;
  io::McapReader reader(path);
  reader.ReadMessages(
      [&](const io::McapMessage& m) {
        perception::MaskFragment f;
        ASSERT_EQ(perception::DecodeMaskFragment(
                      {reinterpret_cast<const std::uint8_t*>(m.data.data()), m.data.size()}, f),
                  perception::MaskPacketError::kNone);
        runs.push_back(f.run_count);
      },
      CameraMaskTopic(rig[0].id));
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0], 0u);  // behind the forearm
  EXPECT_GT(runs[1], 5u);  // beside it
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace ace::app
