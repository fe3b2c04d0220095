// `ace-tool sim run --render cameras`, `replay perception` and `eval perception` end to end:
// the masks are recorded, replayed into points and states, and evaluated against the truth; bad
// arguments and files are refused with their names.
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "source_tree.hpp"
#include "tool_runner.hpp"

namespace ace::test {
namespace {

using ::testing::HasSubstr;

std::string Datasets() {
  std::string args;
  for (const std::string& assignment : SourceTreeDataPaths())
    args += "--set " + assignment + " ";
  return args;
}

TEST(PerceptionCli, RecordReplayAndEvaluate) {
  const auto log = TestDir() / "cameras.mcap";
  const auto replayed = TestDir() / "replayed.mcap";
  const ToolResult run = RunTool(
      Datasets() + "sim run --shots 4 --robot scripted --render cameras --out " + log.string());
  ASSERT_EQ(run.status, 0) << run.err;
  const ToolResult info = RunTool("log info " + log.string());
  EXPECT_THAT(info.out, HasSubstr("/camera/8/mask"));
  EXPECT_THAT(info.out, HasSubstr("ace.mask.v1"));

  const ToolResult replay = RunTool(Datasets() + "replay perception --log " + log.string() +
                                    " --out " + replayed.string());
  ASSERT_EQ(replay.status, 0) << replay.err;
  const nlohmann::json r = nlohmann::json::parse(replay.out);
  EXPECT_GT(r["frames"].get<int>(), 500);
  EXPECT_GT(r["triangulation"]["ok"].get<int>(), 500);
  EXPECT_EQ(r["assembly"]["late"].get<int>(), 0);

  const ToolResult eval = RunTool("eval perception " + replayed.string());
  ASSERT_EQ(eval.status, 0) << eval.err;
  const nlohmann::json e = nlohmann::json::parse(eval.out);
  EXPECT_LT(e["point_error_mm"]["rms"].get<double>(), 2.0);
  EXPECT_GT(e["detection_rate"].get<double>(), 0.99);
  EXPECT_GT(e["processing_us"]["count"].get<int>(), 500);
  EXPECT_EQ(e["hitting_plane"]["x"].get<double>(), -1.5);

  const ToolResult cat =
      RunTool("log cat " + replayed.string() + " --topic /perception/ball_state");
  EXPECT_THAT(cat.out, HasSubstr("\"track_length\""));

  const ToolResult dropped =
      RunTool(Datasets() + "replay perception --drop-cameras 0,2,4,6 --log " + log.string() +
              " --out " + replayed.string());
  ASSERT_EQ(dropped.status, 0) << dropped.err;
  EXPECT_GT(nlohmann::json::parse(dropped.out)["dropped_datagrams"].get<int>(), 1000);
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
      RunTool(Datasets() + "sim run --shots 1 --render events --out " + plain.string());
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
