// `ace-tool sim shots`: sampled initial states come out as a shot CSV that reads back, every
// one valid, and the same seed gives the same file. `sim run` records episodes, `sim stats`
// reads them back.
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "ace/physics/predictor.hpp"
#include "ace/sim/shots.hpp"
#include "source_tree.hpp"
#include "tool_runner.hpp"

namespace ace::test {
namespace {

TEST(SimCli, ShotsAreValidCsvAndReproducible) {
  const ToolResult first = RunTool(Datasets() + "sim shots --n 50 --seed 11");
  ASSERT_EQ(first.status, 0) << first.err;
  const auto path = TestDir() / "shots.csv";
  std::ofstream(path) << first.out;
  const std::vector<sim::Shot> shots = sim::ReadShotsCsv(path);
  ASSERT_EQ(shots.size(), 50u);
  const physics::BallPredictor predictor{physics::PhysicsParams{}};
  for (const sim::Shot& shot : shots) {
    EXPECT_FALSE(sim::ShotInvalidReason(shot, predictor).has_value());
  }
  EXPECT_EQ(RunTool(Datasets() + "sim shots --n 50 --seed 11").out, first.out);
  EXPECT_NE(RunTool(Datasets() + "sim shots --n 50 --seed 12").out, first.out);
}

TEST(SimCli, RunRecordsEpisodesThatStatsReadsBack) {
  const auto log = TestDir() / "run.mcap";
  const ToolResult run =
      RunTool(Datasets() + "sim run --shots 8 --robot scripted --seed 3 --out " + log.string());
  ASSERT_EQ(run.status, 0) << run.err;
  EXPECT_THAT(run.out, ::testing::HasSubstr("8 episodes, robot scripted, seed 3"));
  EXPECT_THAT(run.out, ::testing::HasSubstr("hit_returned"));
  EXPECT_THAT(run.out, ::testing::HasSubstr("x real time"));
  const std::string first = ReadText(log);

  const ToolResult stats = RunTool("sim stats " + log.string());
  ASSERT_EQ(stats.status, 0) << stats.err;
  EXPECT_THAT(stats.out, ::testing::HasSubstr(" 8 episodes"));
  EXPECT_THAT(stats.out, ::testing::HasSubstr("ball position ("));
  EXPECT_THAT(stats.out, ::testing::HasSubstr("magnitude bias [rad/s]"));
  // The seed given on the command line is the one the log records and replays with.
  const ToolResult info = RunTool("log cat " + log.string() + " --topic /truth/events");
  EXPECT_EQ(info.status, 0);
  ASSERT_EQ(
      RunTool(Datasets() + "sim run --shots 8 --robot scripted --seed 3 --out " + log.string())
          .status,
      0);
  EXPECT_EQ(ReadText(log), first);
}

// The model-based striker plays through the sensors and the step planner, repeatably, and says
// how its hit plans and step plans went.
TEST(SimCli, TheStrikerPlaysThroughTheSensorsAndTheStepPlanner) {
  const auto log = TestDir() / "striker.mcap";
  const std::string args = Datasets() + "sim run --shots 2 --robot striker --seed 3 --out ";
  const ToolResult run = RunTool(args + log.string());
  ASSERT_EQ(run.status, 0) << run.err;
  EXPECT_THAT(run.out, ::testing::HasSubstr("2 episodes, robot striker, seed 3"));
  EXPECT_THAT(run.out, ::testing::HasSubstr("policy steps:"));
  EXPECT_THAT(run.out, ::testing::ContainsRegex("planned +[1-9]"));
  EXPECT_THAT(run.out, ::testing::ContainsRegex("ok +[1-9]"));
  EXPECT_THAT(run.out, ::testing::Not(::testing::HasSubstr("limit_violation")));
  // No episode ends in a collision (the end-reason table's row; refused plans are another's).
  EXPECT_THAT(run.out, ::testing::Not(::testing::ContainsRegex("\n collision +[0-9]")));
  const std::string first = ReadText(log);
  ASSERT_EQ(RunTool(args + log.string()).status, 0);
  EXPECT_EQ(ReadText(log), first);
}

TEST(SimCli, RunAndStatsRefuseBadArguments) {
  EXPECT_NE(RunTool(Datasets() + "sim run --shots 2").status, 0);  // no --out
  const ToolResult robot = RunTool(Datasets() + "sim run --shots 2 --robot dancing --out " +
                                   (TestDir() / "x.mcap").string());
  EXPECT_NE(robot.status, 0);
  EXPECT_THAT(robot.err, ::testing::HasSubstr("dancing"));
  const ToolResult missing = RunTool("sim stats /nonexistent.mcap");
  EXPECT_EQ(missing.status, 1);
  EXPECT_THAT(missing.err, ::testing::HasSubstr("/nonexistent.mcap"));
  const ToolResult urdf = RunTool(Datasets() + "--set sim.robot.urdf=/nonexistent.urdf sim run " +
                                  "--shots 1 --out " + (TestDir() / "y.mcap").string());
  EXPECT_EQ(urdf.status, 2);
  EXPECT_THAT(urdf.err, ::testing::HasSubstr("/nonexistent.urdf"));
  // The policy step must be a whole number of command periods within the 32 ms horizon.
  const ToolResult period = RunTool(Datasets() + "--set policy.period=0.0025 sim run --shots 1 " +
                                    "--robot striker --out " + (TestDir() / "z.mcap").string());
  EXPECT_EQ(period.status, 2);
  EXPECT_THAT(period.err, ::testing::HasSubstr("policy.period"));
  const ToolResult horizon = RunTool(Datasets() + "--set policy.period=0.05 config check");
  EXPECT_EQ(horizon.status, 2);
  EXPECT_THAT(horizon.err, ::testing::HasSubstr("policy.period"));
  // A strike window's near plane beyond its far one: the key, and the range it must be in.
  const ToolResult window =
      RunTool(Datasets() + "--set policy.striker.strike_x_near=-2.5 config check");
  EXPECT_EQ(window.status, 2);
  EXPECT_THAT(window.err, ::testing::HasSubstr("policy.striker.strike_x_near"));
  EXPECT_THAT(window.err, ::testing::HasSubstr("[-2.1, 0]"));
}

TEST(SimCli, MissingDatasetIsAConfigurationError) {
  const ToolResult result = RunTool("--set sim.shots.human_file=/nonexistent.csv sim shots");
  EXPECT_EQ(result.status, 2);
  EXPECT_THAT(result.err, ::testing::HasSubstr("/nonexistent.csv"));
}

}  // namespace
}  // namespace ace::test
