// Benchmarks of the dual active-set QP solver on random dense problems of the size DAQP's paper
// reports (n = 20 variables, m = 40 general constraints): cold (Setup, the Cholesky factor and
// the least-distance rows, plus Solve from an empty working set) and warm (Solve of a nearby
// problem from the previous working set, the matrices kept). 64 problems, cycled; all feasible.
#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>
#include <Eigen/Core>

#include "ace/control/jerk_trajectory.hpp"
#include "ace/control/qp_solver.hpp"
#include "ace/core/random.hpp"

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

struct Problem {
  MatrixXd H, A;
  VectorXd f, f_next, bl, bu;
};

// H = Q'Q + 0.1 I with Q Gaussian; A Gaussian; bounds within 1 of A x0 for a Gaussian x0; f
// Gaussian times 3 (so that several constraints are active); f_next = f + 0.01 N(0, 1).
std::vector<Problem> RandomProblems(int n, int m, int count) {
  ace::core::Rng rng(2026);
  const auto gaussian = [&rng](int rows, int cols) {
    MatrixXd a(rows, cols);
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j)
        a(i, j) = rng.Normal();
    return a;
  };
  std::vector<Problem> problems;
  for (int k = 0; k < count; ++k) {
    Problem p;
    const MatrixXd q = gaussian(n, n);
    p.H = q.transpose() * q + 0.1 * MatrixXd::Identity(n, n);
    p.A = gaussian(m, n);
    p.f = 3.0 * gaussian(n, 1);
    p.f_next = p.f + 0.01 * gaussian(n, 1);
    const VectorXd center = p.A * gaussian(n, 1);
    p.bl.resize(m);
    p.bu.resize(m);
    for (int i = 0; i < m; ++i) {
      p.bl(i) = center(i) - rng.Uniform();
      p.bu(i) = center(i) + rng.Uniform();
    }
    problems.push_back(p);
  }
  return problems;
}

void BM_QpRandomDenseCold(benchmark::State& state) {
  const auto problems = RandomProblems(20, 40, 64);
  ace::control::QpSolver solver(20, 40);
  std::size_t k = 0;
  std::int64_t iterations = 0;
  for (auto _ : state) {
    const Problem& p = problems[k];
    solver.Setup(p.H, p.A, 0);
    const ace::control::QpExit exit = solver.Solve(p.f, p.bl, p.bu);
    benchmark::DoNotOptimize(exit);
    iterations += solver.iterations();
    k = (k + 1) % problems.size();
  }
  state.counters["iterations"] =
      static_cast<double>(iterations) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_QpRandomDenseCold);

void BM_QpRandomDenseWarm(benchmark::State& state) {
  const auto problems = RandomProblems(20, 40, 64);
  std::vector<ace::control::QpSolver> solvers;
  for (const Problem& p : problems) {
    solvers.emplace_back(20, 40);
    solvers.back().Setup(p.H, p.A, 0);
    solvers.back().Solve(p.f, p.bl, p.bu);
  }
  std::size_t k = 0;
  std::int64_t iterations = 0;
  bool next = true;
  for (auto _ : state) {
    const Problem& p = problems[k];
    // Alternate between the two nearby problems, each from the other's working set.
    const ace::control::QpExit exit = solvers[k].Solve(next ? p.f_next : p.f, p.bl, p.bu, true);
    benchmark::DoNotOptimize(exit);
    iterations += solvers[k].iterations();
    k = (k + 1) % problems.size();
    if (k == 0) next = !next;
  }
  state.counters["iterations"] =
      static_cast<double>(iterations) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_QpRandomDenseWarm);

// One joint's 32 ms jerk QP (32 jerks, 32 jerk bounds, 2 terminal equalities, 93 limit rows)
// along a chain of plans: each starts from the previous plan's terminal state and aims at the
// next point of a target moving like 0.5 sin(w t) (within the default shoulder's limits), as
// the policy's mapped actions would move. Warm: from the previous plan's working set.
void RunJerkPlans(benchmark::State& state, bool warm) {
  ace::control::JerkTrajectoryPlanner planner(32, 0.001);
  const ace::control::JointTrajectoryLimits limits{-2.0, 2.0, 4.5, 40.0, 2000.0};
  std::vector<ace::control::JointSample> out(32);
  const double w = 2.0;  // [rad/s] of the target's motion
  ace::control::JointSample start{0.0, 0.5 * w, 0.0};
  double t = 0.0;
  std::int64_t iterations = 0, failures = 0;
  for (auto _ : state) {
    t += 0.032;
    const ace::control::QpExit exit =
        planner.Plan(start, 0.5 * std::sin(w * t), 0.5 * w * std::cos(w * t), limits, out, warm);
    if (exit == ace::control::QpExit::kOptimal) {
      start = out.back();
    } else {
      ++failures;
    }
    iterations += planner.solver().iterations();
  }
  state.counters["iterations"] =
      static_cast<double>(iterations) / static_cast<double>(state.iterations());
  state.counters["failures"] = static_cast<double>(failures);
}

void BM_QpJerkPlanWarm(benchmark::State& state) {
  RunJerkPlans(state, true);
}
BENCHMARK(BM_QpJerkPlanWarm);

void BM_QpJerkPlanCold(benchmark::State& state) {
  RunJerkPlans(state, false);
}
BENCHMARK(BM_QpJerkPlanCold);

}  // namespace
