// Benchmarks of the dual active-set QP solver on random dense problems of the size DAQP's paper
// reports (n = 20 variables, m = 40 general constraints): cold (Setup, the Cholesky factor and
// the least-distance rows, plus Solve from an empty working set) and warm (Solve of a nearby
// problem from the previous working set, the matrices kept). 64 problems, cycled; all feasible.
#include <vector>

#include <benchmark/benchmark.h>
#include <Eigen/Core>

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

}  // namespace
