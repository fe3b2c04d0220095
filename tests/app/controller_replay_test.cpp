// ace-controller's replay mode: a simulator log with every camera's masks, run through the
// controller's pipeline on the simulated clock. Twice the same gives the same file, byte for byte;
// its perception output is the offline replay's; the CAN cycle ran every millisecond of the log
// and, armed, ends with the controlled stop.
#include "ace/app/controller_replay.hpp"

#include <RobotState.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "ace/app/can_cycle.hpp"
#include "ace/app/gcs_stage.hpp"
#include "ace/app/perception_replay.hpp"
#include "ace/io/mcap_diff.hpp"
#include "ace/io/mcap_reader.hpp"
#include "ace/msgs/cdr.hpp"
#include "mask_log.hpp"
#include "source_tree.hpp"

namespace ace::app {
namespace {

std::filesystem::path TempPath(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("ace_controller_replay_test_" + std::to_string(::getpid()) + "_" + name);
}

AceConfig Config(std::vector<std::string> overrides = {}) {
  std::vector<std::string> all = test::SourceTreeDataPaths();
  all.push_back("daemon.mode=replay");
  all.insert(all.end(), overrides.begin(), overrides.end());
  return LoadAceConfig(std::nullopt, all);
}

std::string Bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

class ControllerReplay : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    log_ = new std::filesystem::path(TempPath("sim.mcap"));
    test::RecordMaskLog(Config(), 1, *log_);
  }
  static void TearDownTestSuite() {
    std::filesystem::remove(*log_);
    delete log_;
  }
  static std::filesystem::path* log_;
};
std::filesystem::path* ControllerReplay::log_ = nullptr;

TEST_F(ControllerReplay, TheSameLogAndConfigurationGiveTheSameFile) {
  const AceConfig config = Config();
  const auto a = TempPath("a.mcap");
  const auto b = TempPath("b.mcap");
  const ControllerReplayReport ra = ReplayController(config, *log_, a);
  const ControllerReplayReport rb = ReplayController(config, *log_, b);
  EXPECT_GT(ra.points, 100u);
  EXPECT_EQ(ra.recorded, rb.recorded);
  const std::string bytes_a = Bytes(a);
  ASSERT_FALSE(bytes_a.empty());
  EXPECT_TRUE(bytes_a == Bytes(b)) << "two replays wrote different files";
  const io::McapDifference same = io::DiffMcap(a, b);
  EXPECT_TRUE(same.identical) << same.what;
  EXPECT_EQ(same.compared, ra.recorded);

  // Another configuration of the perception changes the output, and the diff finds where.
  const auto c = TempPath("c.mcap");
  ReplayController(Config({"perception.pipeline.gate=5.0"}), *log_, c);
  const io::McapDifference other = io::DiffMcap(a, c);
  EXPECT_FALSE(other.identical);
  EXPECT_THAT(other.what, ::testing::HasSubstr("/perception/"));
  EXPECT_THAT(other.notes, ::testing::Contains(::testing::HasSubstr("ace.config")));
  for (const auto& p : {a, b, c})
    std::filesystem::remove(p);
}

TEST_F(ControllerReplay, ThePerceptionOutputIsTheOfflineReplays) {
  const AceConfig config = Config();
  const auto controller = TempPath("controller.mcap");
  const auto offline = TempPath("offline.mcap");
  ReplayController(config, *log_, controller);
  ReplayPerception(*log_, offline, config);
  auto from_controller = test::MessagesByTopic(controller);
  auto from_offline = test::MessagesByTopic(offline);
  for (const std::string_view topic : {kPerceptionPointTopic, kPerceptionStateTopic}) {
    const std::string t(topic);
    EXPECT_FALSE(from_controller[t].empty()) << t;
    EXPECT_TRUE(from_controller[t] == from_offline[t]) << t;
  }
  std::filesystem::remove(controller);
  std::filesystem::remove(offline);
}

TEST_F(ControllerReplay, TheCanCycleRunsEveryMillisecondAndStopsUnderControlAtTheEnd) {
  const auto out = TempPath("armed.mcap");
  const ControllerReplayReport r =
      ReplayController(Config({"daemon.arm_on_start=true"}), *log_, out);
  EXPECT_TRUE(r.fault.empty()) << r.fault;
  io::McapReader reader(out);
  std::vector<msgs::RobotState> states;
  std::vector<std::uint64_t> times;
  reader.ReadMessages(
      [&](const io::McapMessage& m) {
        msgs::RobotState s;
        ASSERT_TRUE(msgs::DecodeCdr(m.data, s));
        states.push_back(s);
        times.push_back(m.log_time_ns);
      },
      "/robot/state");
  ASSERT_EQ(states.size(), r.cycles);
  // The simulated clock misses nothing: one state per millisecond, from the first deadline.
  for (std::size_t k = 0; k < times.size(); ++k) {
    ASSERT_EQ(times[k], static_cast<std::uint64_t>(r.start_ns) + (k + 1) * 1'000'000) << k;
  }
  EXPECT_GE(static_cast<double>(r.cycles) * 1e-3,
            0.9 * static_cast<double>(r.end_ns - r.start_ns) * 1e-9);
  bool armed = false;
  for (const msgs::RobotState& s : states)
    armed = armed || s.motion() == static_cast<std::uint8_t>(Motion::kArmed);
  EXPECT_TRUE(armed);
  EXPECT_EQ(states.back().motion(), static_cast<std::uint8_t>(Motion::kDisarmed));
  for (const std::uint8_t d : states.back().drive_state())
    EXPECT_EQ(d, 1) << "switch on disabled";
  std::filesystem::remove(out);
}

// With daemon.gcs.ports set, the replay runs the gaze control as the daemon's gcs thread would:
// every unit's command at gcs.rate_hz on the log's clock, recorded (same file twice); and the
// commands that follow the track, from the cameras' masks through the perception, put the true
// ball a mirror lag later within a few pixels of the crop centre.
TEST_F(ControllerReplay, TheGazeControlAimsTheUnitsAtTheTrueBall) {
  const AceConfig config = Config({"daemon.gcs.ports=[1,2,3]"});
  const auto out = TempPath("gcs.mcap");
  const auto again = TempPath("gcs_again.mcap");
  const ControllerReplayReport r = ReplayController(config, *log_, out);
  ReplayController(config, *log_, again);
  EXPECT_TRUE(Bytes(out) == Bytes(again));
  const double seconds = static_cast<double>(r.end_ns - r.start_ns) * 1e-9;
  EXPECT_NEAR(static_cast<double>(r.gcs_commands), 3 * config.gaze.rate_hz * seconds, 3.0);

  // The replay's output has no truth: the commands are scored against the input log's.
  std::uint64_t commands = 0;
  for (const GazeUnitEvaluation& u : EvaluateGaze(out, *log_, config.gaze)) {
    commands += u.commands;
    ASSERT_GT(u.aim_px.count, 50u) << u.name;
    RecordProperty(u.name + "_median_px", std::to_string(u.aim_px.median));
    RecordProperty(u.name + "_p99_px", std::to_string(u.aim_px.p99));
    RecordProperty(u.name + "_within_20px", std::to_string(u.within_20px));
    // The crop is 320 px across. The tail is the track's: its first frames, at the episode's
    // start and after the racket's hit, have no velocity yet, and for 16 ms after the hit the
    // tracker predicts the incoming flight until its gate restarts it (docs/spin.md, "Gaze
    // control in the controller").
    EXPECT_LT(u.aim_px.median, 5.0) << u.name;
    EXPECT_GT(u.within_20px, 0.95) << u.name;
  }
  EXPECT_EQ(commands, r.gcs_commands);
  std::filesystem::remove(out);
  std::filesystem::remove(again);
}

TEST(ControllerReplayInput, ALogWithoutMasksIsAClearError) {
  const auto empty = TempPath("empty.mcap");
  {
    io::McapWriter writer(empty, {});
    writer.Close();
  }
  try {
    ReplayController(Config(), empty, std::nullopt);
    FAIL() << "replayed a log without masks";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), ::testing::AllOf(::testing::HasSubstr(empty.string()),
                                           ::testing::HasSubstr("no camera masks")));
  }
  std::filesystem::remove(empty);
}

}  // namespace
}  // namespace ace::app
