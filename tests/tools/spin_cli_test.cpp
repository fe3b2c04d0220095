// `ace-tool sim run --render events`, `replay spin` and `eval spin` end to end through a shell:
// the GCS units' events recorded, the spin estimated from them and measured against the truth;
// logs without what is needed refused with their names.
#include <filesystem>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "source_tree.hpp"
#include "test_scale.hpp"
#include "tool_runner.hpp"

namespace ace::test {
namespace {

using ::testing::HasSubstr;

TEST(SpinCli, RecordReplayAndEvaluate) {
  if (test::kSweepDivisor > 1)
    GTEST_SKIP() << "the renderer takes minutes under the sanitizers: the Release build runs it";
  const auto log = TestDir() / "events.mcap";
  const auto replayed = TestDir() / "spin.mcap";
  // A 0.12 s episode: the three units acquire the ball and follow it for some 20 windows.
  const ToolResult run = RunTool(Datasets() + "--set sim.episode.max_duration=0.12 sim run " +
                                 "--shots 1 --render events --out " + log.string());
  ASSERT_EQ(run.status, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("GCS events:"));
  const ToolResult info = RunTool("log info " + log.string());
  EXPECT_THAT(info.out, HasSubstr("/gcs/2/events"));
  EXPECT_THAT(info.out, HasSubstr("ace.evt3"));
  EXPECT_THAT(info.out, HasSubstr("ace::msgs::GazeState"));

  const ToolResult replay =
      RunTool(Datasets() + "replay spin --log " + log.string() + " --out " + replayed.string());
  ASSERT_EQ(replay.status, 0) << replay.err;
  const nlohmann::json r = nlohmann::json::parse(replay.out);
  EXPECT_EQ(r["views"].get<int>(), 3);
  EXPECT_GT(r["statuses"]["ok"].get<int>(), 10);
  EXPECT_FALSE(r["decoding"][0]["repaired"].get<bool>());

  const ToolResult eval = RunTool("eval spin " + replayed.string());
  ASSERT_EQ(eval.status, 0) << eval.err;
  const nlohmann::json e = nlohmann::json::parse(eval.out);
  ASSERT_EQ(e["views"].size(), 3u);
  EXPECT_GT(e["fused"]["magnitude_error_pct"]["count"].get<int>(), 5);
  EXPECT_GT(e["latency_ms"]["median"].get<double>(), 0.0);
  EXPECT_EQ(e["gcs_tracking"].size(), 3u);

  const ToolResult cat = RunTool("log cat " + replayed.string() + " --topic /spin/fused");
  EXPECT_THAT(cat.out, HasSubstr("\"source\":\"cmax\""));  // the fusion took CMax's estimates
}

TEST(SpinCli, LogsWithoutWhatIsNeededAreRefusedByName) {
  const auto plain = TestDir() / "plain.mcap";
  ASSERT_EQ(RunTool(Datasets() + "--set sim.episode.max_duration=0.05 sim run --shots 1 --out " +
                    plain.string())
                .status,
            0);
  const ToolResult replay = RunTool(Datasets() + "replay spin --log " + plain.string() + " --out " +
                                    (TestDir() / "x.mcap").string());
  EXPECT_NE(replay.status, 0);
  EXPECT_THAT(replay.err, HasSubstr(plain.string()));
  EXPECT_THAT(replay.err, HasSubstr("--render events"));
  const ToolResult eval = RunTool("eval spin " + plain.string());
  EXPECT_NE(eval.status, 0);
  EXPECT_THAT(eval.err, HasSubstr("replay spin"));
}

}  // namespace
}  // namespace ace::test
