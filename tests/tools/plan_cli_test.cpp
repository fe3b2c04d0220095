// `ace-tool plan` through the shell: a request from rest gives the summary, 32 setpoints that
// start where the joints are and end on the mapped targets, and the reset that ends at rest at
// the ready pose or the requested configuration; malformed requests exit with status 2 naming
// the field, unsafe states with status 1.
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "source_tree.hpp"
#include "tool_runner.hpp"

namespace ace::test {
namespace {

using ::testing::HasSubstr;

// `ace-tool plan` with the robot files of the source tree (the tests run in the build tree).
std::string Plan(const std::string& options = "") {
  std::string command = "plan";
  for (const std::string& set : SourceTreeDataPaths())
    command += " --set " + set;
  return command + " " + options;
}

std::vector<nlohmann::json> Lines(const std::string& text) {
  std::vector<nlohmann::json> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    lines.push_back(nlohmann::json::parse(line));
  return lines;
}

// The default robot at its ready pose (config/default.yaml), at rest.
const char* kReady = R"({"joints": [{"q": 0}, {"q": 0.4}, {"q": -0.06}, {"q": 0},
    {"q": 1.5708}, {"q": 1.5708}, {"q": 0}, {"q": 3.0}],)";

TEST(PlanCli, PrintsTheSetpointsAndTheResetAsJsonLines) {
  const ToolResult r =
      RunTool(Plan(), std::string(kReady) +
                          R"( "action": [0.5, 0, 0, 0, 0, 0, 0, 0, 1, -1, 0, 0, 0, 0, 0, 0.3]})");
  ASSERT_EQ(r.status, 0) << r.err;
  const std::vector<nlohmann::json> lines = Lines(r.out);
  ASSERT_GT(lines.size(), 33u);
  const nlohmann::json& summary = lines[0];
  EXPECT_EQ(summary["status"], "ok");
  EXPECT_EQ(summary["segments"], 32);
  ASSERT_EQ(summary["targets"].size(), 8u);
  EXPECT_EQ(summary["targets"][0]["joint"], "rail_y");
  // The plan and its reset were checked for collisions (the ready pose is clear).
  EXPECT_EQ(summary["collision"]["verdict"], "clear");
  EXPECT_GE(summary["collision"]["queries"].get<int>(), 1);
  EXPECT_NEAR(summary["collision"]["margin"].get<double>(), 0.005, 1e-15);
  // a_qd = 1 for rail_y: the fastest terminal velocity it can reach from rest, forwards.
  EXPECT_GT(summary["targets"][0]["qd"].get<double>(), 0.0);
  // The 32 setpoints, the last on the targets.
  for (int k = 1; k <= 32; ++k) {
    EXPECT_NEAR(lines[static_cast<std::size_t>(k)]["t"].get<double>(), 0.001 * k, 1e-12);
    EXPECT_FALSE(lines[static_cast<std::size_t>(k)].contains("reset"));
  }
  for (int j = 0; j < 8; ++j) {
    EXPECT_NEAR(lines[32]["q"][j].get<double>(), summary["targets"][j]["q"].get<double>(), 1e-10);
    EXPECT_NEAR(lines[32]["qd"][j].get<double>(), summary["targets"][j]["qd"].get<double>(), 1e-7);
  }
  // Joints with a zero action component and a centred range stay close to their start.
  EXPECT_NEAR(lines[1]["q"][2].get<double>(), -0.06, 1e-3);
  // The reset follows, 1 ms apart, and ends with every joint at rest at the ready pose of
  // config/default.yaml.
  const std::vector<double> ready = {0.0, 0.4, -0.06, 0.0, 1.5708, 1.5708, 0.0, 3.0816};
  EXPECT_EQ(summary["reset"]["configuration"].get<std::vector<double>>(), ready);
  const double duration = summary["reset"]["duration"].get<double>();
  EXPECT_EQ(lines.size(), 33u + static_cast<std::size_t>(std::ceil(duration / 0.001)));
  EXPECT_TRUE(lines[33]["reset"].get<bool>());
  EXPECT_NEAR(lines[33]["t"].get<double>(), 0.033, 1e-12);
  for (int j = 0; j < 8; ++j) {
    EXPECT_EQ(lines.back()["q"][j].get<double>(), ready[static_cast<std::size_t>(j)]);
    EXPECT_EQ(lines.back()["qd"][j].get<double>(), 0.0);
  }
  // Continuous from the last setpoint to the held configuration: no line moves a joint further
  // than its velocity limit (config/default.yaml) allows in 1 ms (the last line is held, so a
  // reset that stopped short of it would jump there).
  const double velocity[8] = {2.5, 2.0, 4.5, 4.5, 5.5, 7.5, 7.5, 9.5};
  for (std::size_t k = 33; k < lines.size(); ++k) {
    for (int j = 0; j < 8; ++j) {
      EXPECT_LE(std::abs(lines[k]["q"][j].get<double>() - lines[k - 1]["q"][j].get<double>()),
                velocity[j] * 1e-3 * (1.0 + 1e-9))
          << "line " << k << " joint " << j;
    }
  }
}

TEST(PlanCli, ResetsToTheRequestedConfiguration) {
  const ToolResult r = RunTool(
      Plan(), std::string(kReady) + R"( "action": [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0],
      "reset": [0.2, 0.4, -0.06, 0, 1.5708, 1.5708, 0, 3.0]})");
  ASSERT_EQ(r.status, 0) << r.err;
  const std::vector<nlohmann::json> lines = Lines(r.out);
  EXPECT_EQ(lines.back()["q"][0].get<double>(), 0.2);
  // Only the rail moves, 0.2 m from rest, in the time-optimal move within 20 m/s^2 and
  // 1000 m/s^3 (the peak speed v_p = 1.81 m/s stays below 2.5): 0.2 = v_p (v_p / a + a / j),
  // lasting 2 (v_p / a + a / j).
  const double peak = 0.5 * (-0.4 + std::sqrt(0.16 + 16.0));
  EXPECT_NEAR(lines[0]["reset"]["duration"].get<double>(), 2.0 * (peak / 20.0 + 0.02), 1e-9);
}

TEST(PlanCli, MalformedRequestsNameTheField) {
  ToolResult r = RunTool(Plan(), R"({"joints": [{"q": 0}], "action": []})");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("joints: expected an array of 8 joint states"));
  r = RunTool(Plan(), std::string(kReady) + R"( "action": [0, 0]})");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("action: expected an array of 16 numbers"));
  r = RunTool(Plan(), R"({"joints": [{"q": 0, "qdot": 1}, {}, {}, {}, {}, {}, {}, {}],
      "action": [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]})");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("joints[0]"));
  EXPECT_THAT(r.err, HasSubstr("qdot"));
  r = RunTool(Plan(), std::string(kReady) + R"( "action": [2, 0, 0, 0, 0, 0, 0, 0,
      0, 0, 0, 0, 0, 0, 0, 0]})");
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.out, HasSubstr("invalid_action"));
  const std::string still = R"( "action": [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0],)";
  r = RunTool(Plan(), std::string(kReady) + still + R"( "reset": [0, 0]})");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("reset: expected an array of 8 joint positions"));
  r = RunTool(Plan(), std::string(kReady) + still + R"( "reset": [5, 0.4, 0, 0, 0, 0, 0, 0]})");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("reset: the configuration is outside the joint limits"));
}

TEST(PlanCli, RefusesAPlanThatComesTooCloseToTheRobotItself) {
  // The ready pose keeps 20 mm between the racket handle and the wrist_1 capsule: a 30 mm
  // margin refuses any plan from it.
  const ToolResult r =
      RunTool(Plan("--margin 0.03"), std::string(kReady) + R"( "action": [0, 0, 0, 0, 0, 0, 0, 0,
      0, 0, 0, 0, 0, 0, 0, 0]})");
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_THAT(r.out, HasSubstr("\"status\":\"collision\""));
  EXPECT_THAT(r.out, HasSubstr("\"verdict\":\"collision\""));
}

TEST(PlanCli, RefusesAStateThatCannotBeStopped) {
  // The rail at full speed 1 cm before its end.
  const ToolResult r = RunTool(Plan(), R"({"joints": [{"q": 0.77, "qd": 2.5}, {"q": 0.4},
      {"q": -0.06}, {"q": 0}, {"q": 1.5708}, {"q": 1.5708}, {"q": 0}, {"q": 3.0}],
      "action": [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]})");
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.out, HasSubstr("outside_safe_set"));
}

}  // namespace
}  // namespace ace::test
