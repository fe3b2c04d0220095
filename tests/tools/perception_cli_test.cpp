// `ace-tool sim run --render cameras`, `replay perception`, `eval perception`, `calib observe`
// and `calib solve` end to end: the masks are recorded, replayed into points and states and
// evaluated against the truth, and a perturbed rig is calibrated back from them; bad arguments
// and files are refused with their names.
#include <cmath>
#include <filesystem>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "ace/perception/camera_model.hpp"

#include "source_tree.hpp"
#include "test_scale.hpp"
#include "tool_runner.hpp"

namespace ace::test {
namespace {

using ::testing::HasSubstr;

// Episodes recorded per test: fewer under the sanitizers, whose tool renders some 100 times
// slower (test_scale.hpp).
std::string Shots(int release) {
  return std::to_string(test::kSweepDivisor > 1 ? std::max(1, release / 3) : release);
}

TEST(PerceptionCli, RecordReplayAndEvaluate) {
  const auto log = TestDir() / "cameras.mcap";
  const auto replayed = TestDir() / "replayed.mcap";
  const ToolResult run = RunTool(Datasets() + "sim run --shots " + Shots(4) +
                                 " --robot scripted --render cameras --out " + log.string());
  ASSERT_EQ(run.status, 0) << run.err;
  const ToolResult info = RunTool("log info " + log.string());
  EXPECT_THAT(info.out, HasSubstr("/camera/8/mask"));
  EXPECT_THAT(info.out, HasSubstr("ace.mask.v1"));

  const ToolResult replay = RunTool(Datasets() + "replay perception --log " + log.string() +
                                    " --out " + replayed.string());
  ASSERT_EQ(replay.status, 0) << replay.err;
  const nlohmann::json r = nlohmann::json::parse(replay.out);
  EXPECT_GT(r["frames"].get<int>(), 100);
  EXPECT_GT(r["triangulation"]["ok"].get<int>(), 100);
  EXPECT_EQ(r["assembly"]["late"].get<int>(), 0);

  const ToolResult eval = RunTool("eval perception " + replayed.string());
  ASSERT_EQ(eval.status, 0) << eval.err;
  const nlohmann::json e = nlohmann::json::parse(eval.out);
  EXPECT_LT(e["point_error_mm"]["rms"].get<double>(), 2.0);
  EXPECT_GT(e["detection_rate"].get<double>(), 0.99);
  EXPECT_GT(e["processing_us"]["count"].get<int>(), 100);
  EXPECT_EQ(e["hitting_plane"]["x"].get<double>(), -1.5);

  const ToolResult cat =
      RunTool("log cat " + replayed.string() + " --topic /perception/ball_state");
  EXPECT_THAT(cat.out, HasSubstr("\"track_length\""));

  const ToolResult dropped =
      RunTool(Datasets() + "replay perception --drop-cameras 0,2,4,6 --log " + log.string() +
              " --out " + replayed.string());
  ASSERT_EQ(dropped.status, 0) << dropped.err;
  EXPECT_GT(nlohmann::json::parse(dropped.out)["dropped_datagrams"].get<int>(), 200);
}

// The rig's calibration from a recorded session: the ball's centres in the masks, then the bundle
// adjustment from a rig whose seven free cameras are 2 cm and 0.2 degrees off.
TEST(PerceptionCli, CalibObserveAndSolveBringAPerturbedRigBack) {
  const auto log = TestDir() / "calib.mcap";
  ASSERT_EQ(RunTool(Datasets() + "sim run --shots " + Shots(6) +
                    " --robot scripted --render cameras --out " + log.string())
                .status,
            0);
  const auto csv = TestDir() / "observations.csv";
  const ToolResult observe =
      RunTool(Datasets() + "calib observe --log " + log.string() + " --out " + csv.string());
  ASSERT_EQ(observe.status, 0) << observe.err;
  EXPECT_GT(nlohmann::json::parse(observe.out)["observations"].get<int>(), 1000);

  const std::filesystem::path truth_dir = std::filesystem::path(ACE_SOURCE_DIR) / "calibration";
  const auto start_dir = TestDir() / "start";
  std::filesystem::create_directories(start_dir);
  const auto truth = perception::ReadRigCalibrations(truth_dir);
  for (perception::CameraCalibration c : truth) {
    if (c.id >= 2) {
      const Eigen::Matrix3d turn =
          Eigen::AngleAxisd(0.2 * M_PI / 180.0, Eigen::Vector3d(1, 2, 3).normalized())
              .toRotationMatrix();
      const Eigen::Vector3d centre =
          -c.rotation.transpose() * c.translation + Eigen::Vector3d(0.02, -0.01, 0.015);
      c.rotation = turn * c.rotation;
      c.translation = -c.rotation * centre;
    }
    perception::WriteCalibration(start_dir / (c.name + ".yaml"), c);
  }
  const auto solved_dir = TestDir() / "solved";
  const ToolResult solve =
      RunTool(Datasets() + "--set perception.calibration=" + start_dir.string() +
              " calib solve --observations " + csv.string() + " --out " + solved_dir.string());
  ASSERT_EQ(solve.status, 0) << solve.err;
  const nlohmann::json j = nlohmann::json::parse(solve.out);
  for (const auto& camera : j["cameras"]) {
    EXPECT_LT(camera["rms_after_px"].get<double>(), 0.3) << camera.dump();
    if (!camera["fixed"].get<bool>()) {
      EXPECT_GT(camera["rms_before_px"].get<double>(), 2.0) << camera.dump();
    }
  }
  const auto solved = perception::ReadRigCalibrations(solved_dir);
  ASSERT_EQ(solved.size(), truth.size());
  for (std::size_t k = 0; k < truth.size(); ++k) {
    const Eigen::Vector3d a = perception::CameraModel(solved[k]).centre();
    const Eigen::Vector3d b = perception::CameraModel(truth[k]).centre();
    EXPECT_LT((a - b).norm(), 5e-3) << solved[k].name;  // from 2.7 cm
  }
}

TEST(PerceptionCli, FilesWithoutWhatIsNeededAreRefusedByName) {
  const auto plain = TestDir() / "plain.mcap";
  ASSERT_EQ(RunTool(Datasets() + "sim run --shots 1 --out " + plain.string()).status, 0);
  const ToolResult replay = RunTool(Datasets() + "replay perception --log " + plain.string() +
                                    " --out " + (TestDir() / "x.mcap").string());
  EXPECT_NE(replay.status, 0);
  EXPECT_THAT(replay.err, HasSubstr(plain.string()));
  EXPECT_THAT(replay.err, HasSubstr("--render cameras"));
  const ToolResult eval = RunTool("eval perception " + plain.string());
  EXPECT_NE(eval.status, 0);
  EXPECT_THAT(eval.err, HasSubstr("replay perception"));
  const ToolResult render =
      RunTool(Datasets() + "sim run --shots 1 --render lidar --out " + plain.string());
  EXPECT_NE(render.status, 0);
  const ToolResult rig = RunTool(Datasets() +
                                 "--set sim.cameras.calibration=/nonexistent sim run "
                                 "--shots 1 --render cameras --out " +
                                 plain.string());
  EXPECT_NE(rig.status, 0);
  EXPECT_THAT(rig.err, HasSubstr("/nonexistent"));
}

}  // namespace
}  // namespace ace::test
