// The JSON front end of the QP solver.
#include "qp_command.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "ace/control/qp_solver.hpp"
#include "json_input.hpp"

namespace ace::tool {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

struct QpFile {
  MatrixXd H;
  VectorXd f;
  MatrixXd A;
  VectorXd bl, bu;
  int ms = 0;
};

std::string Where(const std::filesystem::path& file, const std::string& key) {
  return file.string() + ": " + key;
}

// A number, or null for "no bound" (-inf or +inf as `missing`).
double Entry(const nlohmann::json& value, const std::string& where, double missing) {
  if (value.is_null()) {
    if (std::isinf(missing)) return missing;
    throw InputError(where + ": expected a number, got null");
  }
  if (!value.is_number()) throw InputError(where + ": expected a number, got " + value.dump());
  return value.get<double>();
}

VectorXd Vector(const nlohmann::json& j, const std::filesystem::path& file, const char* key,
                int size, double missing) {
  if (!j.contains(key)) throw InputError(Where(file, key) + ": missing");
  const nlohmann::json& a = j[key];
  if (!a.is_array() || static_cast<int>(a.size()) != size) {
    throw InputError(Where(file, key) + ": expected an array of " + std::to_string(size) +
                     " numbers");
  }
  VectorXd v(size);
  for (int i = 0; i < size; ++i)
    v(i) = Entry(a[static_cast<std::size_t>(i)], Where(file, key) + "[" + std::to_string(i) + "]",
                 missing);
  return v;
}

MatrixXd Matrix(const nlohmann::json& j, const std::filesystem::path& file, const char* key,
                int rows, int cols) {
  if (!j.contains(key)) {
    if (rows == 0) return MatrixXd(0, cols);
    throw InputError(Where(file, key) + ": missing");
  }
  const nlohmann::json& a = j[key];
  const std::string shape = std::to_string(rows) + " rows of " + std::to_string(cols);
  if (!a.is_array() || static_cast<int>(a.size()) != rows)
    throw InputError(Where(file, key) + ": expected " + shape + " numbers");
  MatrixXd m(rows, cols);
  for (int r = 0; r < rows; ++r) {
    const nlohmann::json& row = a[static_cast<std::size_t>(r)];
    const std::string where = Where(file, key) + "[" + std::to_string(r) + "]";
    if (!row.is_array() || static_cast<int>(row.size()) != cols)
      throw InputError(where + ": expected " + std::to_string(cols) + " numbers");
    for (int c = 0; c < cols; ++c)
      m(r, c) = Entry(row[static_cast<std::size_t>(c)], where + "[" + std::to_string(c) + "]", 0.0);
  }
  return m;
}

QpFile ReadQpFile(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file.string() + ": cannot be read");
  std::stringstream text;
  text << in.rdbuf();
  nlohmann::json j;
  try {
    j = ParseJsonObject(text.str());
  } catch (const InputError& e) {
    throw InputError(file.string() + ": " + e.what());
  }
  ExpectOnlyKeys(j, {"n", "m", "ms", "H", "f", "A", "bl", "bu"}, file.string());
  const auto integer = [&](const char* key, int fallback) {
    if (!j.contains(key)) return fallback;
    if (!j[key].is_number_integer() || j[key].get<long long>() < 0 ||
        j[key].get<long long>() > 100000)
      throw InputError(Where(file, key) + ": expected a whole number in [0, 100000]");
    return j[key].get<int>();
  };
  QpFile qp;
  if (!j.contains("f") || !j["f"].is_array()) throw InputError(Where(file, "f") + ": missing");
  const int n = integer("n", static_cast<int>(j["f"].size()));
  if (n < 1) throw InputError(Where(file, "n") + ": expected at least 1 variable");
  qp.ms = integer("ms", 0);
  if (qp.ms > n)
    throw InputError(Where(file, "ms") + ": expected at most n = " + std::to_string(n));
  const int general = j.contains("A") && j["A"].is_array() ? static_cast<int>(j["A"].size()) : 0;
  const int m = integer("m", qp.ms + general);
  if (m < qp.ms) throw InputError(Where(file, "m") + ": expected at least ms");
  qp.H = Matrix(j, file, "H", n, n);
  qp.f = Vector(j, file, "f", n, 0.0);
  qp.A = Matrix(j, file, "A", m - qp.ms, n);
  qp.bl = Vector(j, file, "bl", m, -std::numeric_limits<double>::infinity());
  qp.bu = Vector(j, file, "bu", m, std::numeric_limits<double>::infinity());
  return qp;
}

nlohmann::json Array(const Eigen::Ref<const VectorXd>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i)
    a.push_back(v(i));
  return a;
}

const char* SideName(control::QpSide side) {
  switch (side) {
    case control::QpSide::kLower:
      return "lower";
    case control::QpSide::kEquality:
      return "equality";
    case control::QpSide::kUpper:
      return "upper";
  }
  return "?";
}

// Median and 99th percentile of `samples` [us].
std::pair<double, double> MedianAndP99(std::vector<double> samples) {
  std::sort(samples.begin(), samples.end());
  const auto at = [&](double q) {
    return samples[std::min(samples.size() - 1,
                            static_cast<std::size_t>(q * static_cast<double>(samples.size())))];
  };
  return {at(0.5), at(0.99)};
}

}  // namespace

int RunQpSolve(const std::filesystem::path& file, std::ostream& out) {
  const QpFile qp = ReadQpFile(file);
  control::QpSolver solver(static_cast<int>(qp.H.rows()), static_cast<int>(qp.bl.size()));
  control::QpExit exit = solver.Setup(qp.H, qp.A, qp.ms);
  if (exit == control::QpExit::kOptimal) exit = solver.Solve(qp.f, qp.bl, qp.bu);
  nlohmann::json result = {{"exit", control::ToString(exit)},
                           {"exit_code", static_cast<int>(exit)},
                           {"iterations", solver.iterations()}};
  if (exit == control::QpExit::kOptimal) {
    result["x"] = Array(solver.x());
    result["y"] = Array(solver.y());
    result["objective"] = solver.objective();
    nlohmann::json set = nlohmann::json::array();
    for (const control::QpActiveConstraint& c : solver.working_set())
      set.push_back({{"index", c.index}, {"side", SideName(c.side)}});
    result["working_set"] = set;
  }
  out << result.dump() << '\n';
  return exit == control::QpExit::kOptimal ? 0 : 1;
}

int RunQpBench(const std::filesystem::path& file, int repeat, std::ostream& out) {
  const QpFile qp = ReadQpFile(file);
  const int n = static_cast<int>(qp.H.rows());
  const int m = static_cast<int>(qp.bl.size());
  control::QpSolver solver(n, m);
  std::vector<double> cold, warm;
  cold.reserve(static_cast<std::size_t>(repeat));
  warm.reserve(static_cast<std::size_t>(repeat));
  control::QpExit exit = control::QpExit::kOptimal;
  int iterations_cold = 0, iterations_warm = 0;
  for (int r = 0; r < repeat; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    exit = solver.Setup(qp.H, qp.A, qp.ms);
    if (exit == control::QpExit::kOptimal) exit = solver.Solve(qp.f, qp.bl, qp.bu);
    const auto t1 = std::chrono::steady_clock::now();
    iterations_cold = solver.iterations();
    if (exit != control::QpExit::kOptimal) break;
    const control::QpExit warm_exit = solver.Solve(qp.f, qp.bl, qp.bu, true);
    const auto t2 = std::chrono::steady_clock::now();
    iterations_warm = solver.iterations();
    if (warm_exit != control::QpExit::kOptimal) exit = warm_exit;
    cold.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    warm.push_back(std::chrono::duration<double, std::micro>(t2 - t1).count());
  }
  if (exit != control::QpExit::kOptimal) {
    out << file.string() << ": the solver ends with " << control::ToString(exit) << '\n';
    return 1;
  }
  const auto [cold_median, cold_p99] = MedianAndP99(cold);
  const auto [warm_median, warm_p99] = MedianAndP99(warm);
  char text[256];
  std::snprintf(text, sizeof text,
                "n %d, m %d (%d simple bounds), %d repeats\n"
                " cold (setup + solve): median %.2f us, p99 %.2f us, %d iterations\n"
                " warm (same problem, previous working set): median %.2f us, p99 %.2f us, %d "
                "iterations\n",
                n, m, qp.ms, repeat, cold_median, cold_p99, iterations_cold, warm_median, warm_p99,
                iterations_warm);
  out << text;
  return 0;
}

}  // namespace ace::tool
