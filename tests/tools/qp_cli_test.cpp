// `ace-tool qp solve|bench` on JSON problem files, through the shell.
#include <fstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tool_runner.hpp"

namespace ace::test {
namespace {

using ::testing::HasSubstr;

std::string Write(const std::string& name, const std::string& text) {
  const auto path = TestDir() / name;
  std::ofstream(path) << text;
  return path.string();
}

TEST(QpCli, SolvePrintsTheOptimumItsMultipliersAndWorkingSet) {
  // min (x0 - 2)^2 + (x1 - 2)^2 with x0 <= 0.5 (simple bound), x0 + x1 <= 1, x1 free below.
  const std::string file = Write("qp.json", R"({"H": [[2, 0], [0, 2]], "f": [-4, -4], "ms": 1,
      "A": [[1, 1]], "bl": [null, null], "bu": [0.5, 1]})");
  const ToolResult r = RunTool("qp solve " + file);
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["exit"], "optimal");
  EXPECT_EQ(j["exit_code"], 1);
  // On x0 + x1 = 1 the nearest point to (2, 2) is (0.5, 0.5), where x0 <= 0.5 is weakly active.
  EXPECT_NEAR(j["x"][0].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(j["x"][1].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(j["objective"].get<double>(), 0.5 * 2.0 * (0.25 + 0.25) - 4.0 * 1.0, 1e-12);
  // Stationarity: H x + f + [1 0; 1 1]' y = 0.
  const double y0 = j["y"][0], y1 = j["y"][1];
  EXPECT_NEAR(2 * 0.5 - 4 + y0 + y1, 0.0, 1e-12);
  EXPECT_NEAR(2 * 0.5 - 4 + y1, 0.0, 1e-12);
  EXPECT_FALSE(j["working_set"].empty());
}

TEST(QpCli, InfeasibleProblemsExitWithOneAndSayWhy) {
  const std::string file = Write("infeasible.json", R"({"H": [[1]], "f": [0], "A": [[1], [1]],
      "bl": [1, null], "bu": [null, -1]})");
  const ToolResult r = RunTool("qp solve " + file);
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(nlohmann::json::parse(r.out)["exit"], "infeasible");
}

TEST(QpCli, MalformedFilesNameTheField) {
  const ToolResult shape = RunTool("qp solve " + Write("bad.json", R"({"H": [[1, 0]], "f": [0],
      "bl": [], "bu": []})"));
  EXPECT_EQ(shape.status, 2);
  EXPECT_THAT(shape.err, HasSubstr("bad.json: H[0]: expected 1 numbers"));
  const ToolResult typo = RunTool("qp solve " + Write("typo.json", R"({"H": [[1]], "f": [0],
      "bl": [], "bu": [], "Aeq": []})"));
  EXPECT_EQ(typo.status, 2);
  EXPECT_THAT(typo.err, HasSubstr("Aeq"));
  const ToolResult missing = RunTool("qp solve /nonexistent.json");
  EXPECT_EQ(missing.status, 2);
  EXPECT_THAT(missing.err, HasSubstr("/nonexistent.json"));
}

// Degenerate problems (integer data, dependent rows, redundant equalities) that a stress review
// of the solver found reported infeasible although feasible (a known point satisfies every
// bound exactly), before the round-off handling of docs/control.md.
TEST(QpCli, DegenerateProblemsFoundByTheStressReviewAreOptimal) {
  for (const char* name :
       {"degenerate_807", "degenerate_1740", "degenerate_8448", "degenerate_18141"}) {
    const std::string file = std::string(ACE_SOURCE_DIR) + "/tests/data/qp/" + name + ".json";
    const ToolResult r = RunTool("qp solve " + file);
    ASSERT_EQ(r.status, 0) << name << ": " << r.out << r.err;
    EXPECT_THAT(r.out, HasSubstr("\"exit\":\"optimal\"")) << name;
    // And the x it prints is feasible for the file's constraints and stationary:
    // H x + f + C' y = 0 with C = [I_ms 0; A].
    const nlohmann::json problem = nlohmann::json::parse(ReadText(file));
    const nlohmann::json answer = nlohmann::json::parse(r.out);
    const auto& x = answer["x"];
    const auto& y = answer["y"];
    const std::size_t n = x.size();
    const int ms = problem.value("ms", 0);
    const auto& A = problem["A"];
    std::vector<double> row_values;  // C x
    for (int i = 0; i < ms; ++i)
      row_values.push_back(x[static_cast<std::size_t>(i)].get<double>());
    for (const auto& row : A) {
      double v = 0.0;
      for (std::size_t c = 0; c < n; ++c)
        v += row[c].get<double>() * x[c].get<double>();
      row_values.push_back(v);
    }
    for (std::size_t i = 0; i < row_values.size(); ++i) {
      const auto& lo = problem["bl"][i];
      const auto& hi = problem["bu"][i];
      if (!lo.is_null()) {
        EXPECT_GE(row_values[i], lo.get<double>() - 1e-7) << name << " row " << i;
      }
      if (!hi.is_null()) {
        EXPECT_LE(row_values[i], hi.get<double>() + 1e-7) << name << " row " << i;
      }
    }
    for (std::size_t c = 0; c < n; ++c) {
      double g = problem["f"][c].get<double>();
      for (std::size_t k = 0; k < n; ++k) {
        g += problem["H"][c][k].get<double>() * x[k].get<double>();
      }
      if (static_cast<int>(c) < ms) g += y[c].get<double>();
      for (std::size_t row = 0; row < A.size(); ++row) {
        g += A[row][c].get<double>() * y[static_cast<std::size_t>(ms) + row].get<double>();
      }
      EXPECT_NEAR(g, 0.0, 1e-6) << name << " stationarity " << c;
    }
  }
}

TEST(QpCli, BenchReportsColdAndWarmMediansAndP99) {
  const std::string file = Write("bench.json", R"({"H": [[2, 0], [0, 2]], "f": [-4, -4], "ms": 2,
      "A": [[1, 1]], "bl": [null, null, null], "bu": [0.5, 0.5, 1]})");
  const ToolResult r = RunTool("qp bench " + file + " --repeat 200");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("n 2, m 3 (2 simple bounds), 200 repeats"));
  EXPECT_THAT(r.out, HasSubstr("cold (setup + solve): median"));
  EXPECT_THAT(r.out, HasSubstr("warm (same problem, previous working set): median"));
}

}  // namespace
}  // namespace ace::test
