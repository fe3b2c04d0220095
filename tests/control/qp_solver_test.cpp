// The dual active-set QP solver, checked independently of itself: against brute-force
// enumeration of active sets on tiny problems (each candidate's KKT system solved by a dense LU),
// by KKT residuals on random dense problems, on degenerate, ill-conditioned, infeasible and
// equality-constrained problems, with warm starts, and for allocations.
#include "ace/control/qp_solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "ace/core/random.hpp"
#include "allocation_counter.hpp"
#include "known_solution_qp.hpp"

namespace ace::test {
namespace {

using control::QpExit;
using control::QpSettings;
using control::QpSolver;
using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Qp {
  MatrixXd H;
  VectorXd f;
  MatrixXd A;  // general rows
  VectorXd bl, bu;
  int ms = 0;  // simple bounds on x_0 .. x_(ms-1) come first in bl, bu

  int n() const { return static_cast<int>(H.rows()); }
  int m() const { return ms + static_cast<int>(A.rows()); }
  // All constraint rows: [I_ms 0; A].
  MatrixXd C() const {
    MatrixXd c = MatrixXd::Zero(m(), n());
    for (int i = 0; i < ms; ++i)
      c(i, i) = 1.0;
    if (A.rows() > 0) c.bottomRows(A.rows()) = A;
    return c;
  }
  double Objective(const VectorXd& x) const { return 0.5 * x.dot(H * x) + f.dot(x); }
};

double Normal(core::Rng& rng) {
  return rng.Normal();
}

MatrixXd RandomMatrix(int rows, int cols, core::Rng& rng) {
  MatrixXd a(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j)
      a(i, j) = Normal(rng);
  return a;
}

// H = Q'Q + 0.1 I; bounds around A x0 for a random x0 (so feasible), some one-sided, some
// equalities when `equalities`.
Qp RandomQp(int n, int m, int ms, core::Rng& rng, bool equalities = false) {
  Qp qp;
  const MatrixXd q = RandomMatrix(n, n, rng);
  qp.H = q.transpose() * q + 0.1 * MatrixXd::Identity(n, n);
  qp.f = RandomMatrix(n, 1, rng) * 3.0;
  qp.ms = ms;
  qp.A = RandomMatrix(m - ms, n, rng);
  const VectorXd x0 = RandomMatrix(n, 1, rng);
  const VectorXd c0 = qp.C() * x0;
  qp.bl.resize(m);
  qp.bu.resize(m);
  for (int i = 0; i < m; ++i) {
    const double u = rng.Uniform();
    qp.bl(i) = c0(i) - rng.Uniform(0.0, 1.0);
    qp.bu(i) = c0(i) + rng.Uniform(0.0, 1.0);
    if (u < 0.15) qp.bl(i) = -kInf;
    if (u > 0.85) qp.bu(i) = kInf;
    if (equalities && u > 0.4 && u < 0.5) qp.bl(i) = qp.bu(i) = c0(i);
  }
  return qp;
}

// The optimum by enumerating every choice of active constraints and sides: each candidate's KKT
// system [H C_W'; C_W 0] is solved by LU; a candidate is the optimum when it is primal feasible
// and its multipliers have the right signs. nullopt: no KKT point, the problem is infeasible.
struct Reference {
  VectorXd x;
  double objective;
};
std::optional<Reference> BruteForce(const Qp& qp) {
  const int n = qp.n();
  const int m = qp.m();
  const MatrixXd c = qp.C();
  std::vector<int> side(static_cast<std::size_t>(m), 0);  // 0 inactive, -1 lower, +1 upper
  std::optional<Reference> best;
  const auto next = [&]() {
    for (int i = 0; i < m; ++i) {
      int& s = side[static_cast<std::size_t>(i)];
      if (s == 0) {
        s = -1;
        return true;
      }
      if (s == -1) {
        s = 1;
        return true;
      }
      s = 0;
    }
    return false;
  };
  do {
    std::vector<int> active;
    bool valid = true;
    for (int i = 0; i < m; ++i) {
      const int s = side[static_cast<std::size_t>(i)];
      if (s == -1 && !std::isfinite(qp.bl(i))) valid = false;
      if (s == 1 && !std::isfinite(qp.bu(i))) valid = false;
      // An equality is active once (upper side) or, when it depends on others, left out and
      // checked as a constraint like the rest.
      if (qp.bl(i) == qp.bu(i) && s == -1) valid = false;
      if (s != 0) active.push_back(i);
    }
    if (!valid) continue;
    const int k = static_cast<int>(active.size());
    MatrixXd kkt = MatrixXd::Zero(n + k, n + k);
    VectorXd rhs(n + k);
    kkt.topLeftCorner(n, n) = qp.H;
    rhs.head(n) = -qp.f;
    for (int a = 0; a < k; ++a) {
      const int i = active[static_cast<std::size_t>(a)];
      kkt.block(n + a, 0, 1, n) = c.row(i);
      kkt.block(0, n + a, n, 1) = c.row(i).transpose();
      rhs(n + a) = side[static_cast<std::size_t>(i)] > 0 ? qp.bu(i) : qp.bl(i);
    }
    const Eigen::FullPivLU<MatrixXd> lu(kkt);
    if (lu.rank() < n + k) continue;
    const VectorXd z = lu.solve(rhs);
    const VectorXd x = z.head(n);
    const VectorXd cx = c * x;
    bool ok = true;
    for (int i = 0; i < m && ok; ++i)
      ok = cx(i) >= qp.bl(i) - 1e-9 && cx(i) <= qp.bu(i) + 1e-9;
    for (int a = 0; a < k && ok; ++a) {
      const int i = active[static_cast<std::size_t>(a)];
      // Hx + f + C'y = 0 with y = z(n + a): y >= 0 on an upper bound, <= 0 on a lower one.
      if (qp.bl(i) == qp.bu(i)) continue;
      ok = side[static_cast<std::size_t>(i)] > 0 ? z(n + a) >= -1e-9 : z(n + a) <= 1e-9;
    }
    if (ok && (!best || qp.Objective(x) < best->objective)) best = Reference{x, qp.Objective(x)};
  } while (next());
  return best;
}

// Largest violation of the KKT conditions of the solver's answer, relative to the data's scale.
struct Kkt {
  double stationarity = 0.0;
  double primal = 0.0;
  double dual_sign = 0.0;
  double complementarity = 0.0;
};
Kkt KktResiduals(const Qp& qp, const VectorXd& x, const VectorXd& y) {
  Kkt r;
  const MatrixXd c = qp.C();
  r.stationarity = (qp.H * x + qp.f + c.transpose() * y).lpNorm<Eigen::Infinity>() /
                   (1.0 + qp.f.lpNorm<Eigen::Infinity>());
  const VectorXd cx = c * x;
  // Complementarity relative to the multipliers' size: nearly dependent constraints can need
  // multipliers of 1e6 (to be exact, the product is measured against 1 + |y|).
  const double y_scale = 1.0 + (y.size() > 0 ? y.lpNorm<Eigen::Infinity>() : 0.0);
  for (int i = 0; i < qp.m(); ++i) {
    r.primal = std::max({r.primal, qp.bl(i) - cx(i), cx(i) - qp.bu(i)});
    if (qp.bl(i) == qp.bu(i)) continue;
    if (y(i) > 0.0) {
      r.dual_sign = std::max(r.dual_sign, std::isfinite(qp.bu(i)) ? 0.0 : y(i));
      r.complementarity = std::max(r.complementarity, y(i) * (qp.bu(i) - cx(i)) / y_scale);
    } else if (y(i) < 0.0) {
      r.dual_sign = std::max(r.dual_sign, std::isfinite(qp.bl(i)) ? 0.0 : -y(i));
      r.complementarity = std::max(r.complementarity, -y(i) * (cx(i) - qp.bl(i)) / y_scale);
    }
  }
  return r;
}

QpExit Solve(QpSolver& solver, const Qp& qp, bool warm = false) {
  const QpExit setup = solver.Setup(qp.H, qp.A, qp.ms);
  if (setup != QpExit::kOptimal) return setup;
  return solver.Solve(qp.f, qp.bl, qp.bu, warm);
}

void ExpectKkt(const Qp& qp, const QpSolver& solver, double tolerance, const char* what) {
  const Kkt r = KktResiduals(qp, solver.x(), solver.y());
  EXPECT_LE(r.stationarity, tolerance) << what;
  EXPECT_LE(r.primal, tolerance) << what;
  EXPECT_LE(r.dual_sign, 0.0) << what;
  EXPECT_LE(r.complementarity, tolerance) << what;
}

// Both ways of the violation check: M u directly, and through the Gram matrix (QpSettings::gram).
QpSettings WithGram(bool gram) {
  QpSettings settings;
  settings.gram = gram;
  return settings;
}

TEST(QpSolver, MatchesBruteForceEnumerationOnTinyProblems) {
  core::Rng rng(1);
  QpSolver plain(4, 6);
  QpSolver gram(4, 6, WithGram(true));
  int infeasible = 0, optimal = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    QpSolver& solver = trial % 2 == 0 ? plain : gram;
    const int n = 1 + static_cast<int>(rng.Uniform() * 4.0);
    const int m = static_cast<int>(rng.Uniform() * 7.0);
    const int ms = std::min(n, static_cast<int>(rng.Uniform() * 3.0));
    Qp qp = RandomQp(n, std::max(m, ms), ms, rng, trial % 3 == 0);
    // A third of the problems get random bounds that may contradict each other.
    if (trial % 3 == 1) {
      for (int i = 0; i < qp.m(); ++i) {
        qp.bl(i) = rng.Uniform(-2.0, 2.0);
        qp.bu(i) = qp.bl(i) + rng.Uniform(0.0, 0.5);
      }
    }
    const auto reference = BruteForce(qp);
    const QpExit exit = Solve(solver, qp);
    if (!reference) {
      EXPECT_EQ(exit, QpExit::kInfeasible) << "trial " << trial;
      ++infeasible;
      continue;
    }
    ASSERT_EQ(exit, QpExit::kOptimal) << "trial " << trial;
    ++optimal;
    EXPECT_LT((solver.x() - reference->x).lpNorm<Eigen::Infinity>(),
              1e-9 * (1.0 + reference->x.lpNorm<Eigen::Infinity>()))
        << "trial " << trial;
    EXPECT_NEAR(solver.objective(), reference->objective,
                1e-7 * (1.0 + std::abs(reference->objective)))
        << "trial " << trial;
    ExpectKkt(qp, solver, 1e-8, "tiny");
  }
  EXPECT_GT(infeasible, 100);
  EXPECT_GT(optimal, 2000);
}

TEST(QpSolver, KktResidualsAreSmallOnRandomDenseProblems) {
  core::Rng rng(2);
  QpSolver plain(20, 40);
  QpSolver gram(20, 40, WithGram(true));
  for (int trial = 0; trial < 300; ++trial) {
    QpSolver& solver = trial % 2 == 0 ? plain : gram;
    const Qp qp = RandomQp(20, 40, trial % 2 == 0 ? 0 : 20, rng, trial % 5 == 0);
    ASSERT_EQ(Solve(solver, qp), QpExit::kOptimal) << "trial " << trial;
    ExpectKkt(qp, solver, 1e-8, "dense");
  }
}

// The problems of DAQP's own tests and benchmarks, whose optimum and active set are known by
// construction: from 0 to n active constraints, cond(H) from 1e2 to 1e6.
TEST(QpSolver, FindsTheKnownOptimumOfDaqpStyleProblems) {
  core::Rng rng(5);
  QpSolver plain(20, 40);
  QpSolver gram(20, 40, WithGram(true));
  for (int trial = 0; trial < 400; ++trial) {
    QpSolver& solver = trial % 3 == 0 ? gram : plain;
    const int active = trial % 21;
    const double kappa = trial % 4 == 3 ? 1e6 : 1e2;
    const KnownSolutionQp qp = MakeKnownSolutionQp(20, 40, active, kappa, rng);
    ASSERT_EQ(solver.Setup(qp.H, qp.A, 0), QpExit::kOptimal);
    ASSERT_EQ(solver.Solve(qp.f, qp.bl, qp.bu), QpExit::kOptimal) << trial;
    EXPECT_LT((solver.x() - qp.x).norm(), (kappa > 1e3 ? 1e-5 : 1e-8) * (1.0 + qp.x.norm()))
        << trial;
    ASSERT_EQ(static_cast<int>(solver.working_set().size()), active) << trial;
    for (const auto& c : solver.working_set()) {
      const auto& expected = c.side == control::QpSide::kUpper ? qp.upper : qp.lower;
      EXPECT_NE(std::find(expected.begin(), expected.end(), c.index), expected.end()) << trial;
    }
  }
}

// Rows without a finite bound are skipped by the violation check: dropping inactive rows (their
// bounds made infinite) leaves the optimum and the active set as they were, with and without G.
TEST(QpSolver, RowsWithoutBoundsChangeNothing) {
  core::Rng rng(8);
  for (const bool with_gram : {false, true}) {
    QpSolver solver(20, 40, WithGram(with_gram));
    for (int trial = 0; trial < 50; ++trial) {
      KnownSolutionQp qp = MakeKnownSolutionQp(20, 40, trial % 15, 1e2, rng);
      for (int i = 0; i < 40; ++i) {
        const bool active = std::find(qp.upper.begin(), qp.upper.end(), i) != qp.upper.end() ||
                            std::find(qp.lower.begin(), qp.lower.end(), i) != qp.lower.end();
        if (!active && i % 2 == 0) {
          qp.bl(i) = -kInf;
          qp.bu(i) = kInf;
        }
      }
      ASSERT_EQ(solver.Setup(qp.H, qp.A, 0), QpExit::kOptimal);
      ASSERT_EQ(solver.Solve(qp.f, qp.bl, qp.bu), QpExit::kOptimal) << trial;
      EXPECT_LT((solver.x() - qp.x).norm(), 1e-8 * (1.0 + qp.x.norm())) << trial;
      EXPECT_EQ(static_cast<int>(solver.working_set().size()), trial % 15) << trial;
    }
  }
}

// Setup reads only H's upper triangle, whatever the lower one holds, through Eigen's LLT (n = 20)
// and through the loops (n = 100, beyond 8192 entries).
TEST(QpSolver, ReadsOnlyTheUpperTriangleOfH) {
  core::Rng rng(9);
  for (const int n : {20, 100}) {
    QpSolver solver(n, 2 * n);
    const KnownSolutionQp qp = MakeKnownSolutionQp(n, 2 * n, n / 4, 1e2, rng);
    MatrixXd h = qp.H;
    h.triangularView<Eigen::StrictlyLower>().setConstant(1e3);
    ASSERT_EQ(solver.Setup(h, qp.A, 0), QpExit::kOptimal);
    ASSERT_EQ(solver.Solve(qp.f, qp.bl, qp.bu), QpExit::kOptimal);
    EXPECT_LT((solver.x() - qp.x).norm(), 1e-8 * (1.0 + qp.x.norm())) << n;
  }
}

// Beyond 8192 entries of A the least-distance rows are formed row by row instead of by Eigen's
// product (qp_solver.cpp): the same optimum.
TEST(QpSolver, FindsTheKnownOptimumOfLargerProblems) {
  core::Rng rng(6);
  QpSolver solver(40, 240);
  for (int trial = 0; trial < 10; ++trial) {
    const KnownSolutionQp qp = MakeKnownSolutionQp(40, 240, 4 * trial, 1e2, rng);
    ASSERT_EQ(solver.Setup(qp.H, qp.A, 0), QpExit::kOptimal);
    ASSERT_EQ(solver.Solve(qp.f, qp.bl, qp.bu), QpExit::kOptimal) << trial;
    EXPECT_LT((solver.x() - qp.x).norm(), 1e-8 * (1.0 + qp.x.norm())) << trial;
    EXPECT_EQ(static_cast<int>(solver.working_set().size()), 4 * trial) << trial;
  }
}

TEST(QpSolver, DegenerateProblemsWithDependentActiveConstraints) {
  QpSolver solver(3, 8);
  // Minimise |x - (2, 2)|^2 under x0 + x1 <= 1, the same row again, x0 <= 0.5 and x1 <= 0.5 and
  // 2 x0 + 2 x1 <= 2: four constraints through the optimum (0.5, 0.5) in the plane.
  Qp qp;
  qp.H = 2.0 * MatrixXd::Identity(2, 2);
  qp.f = VectorXd::Constant(2, -4.0);
  qp.ms = 2;
  qp.A.resize(3, 2);
  qp.A << 1, 1, 1, 1, 2, 2;
  qp.bl = VectorXd::Constant(5, -kInf);
  qp.bu.resize(5);
  qp.bu << 0.5, 0.5, 1, 1, 2;
  ASSERT_EQ(Solve(solver, qp), QpExit::kOptimal);
  EXPECT_NEAR(solver.x()(0), 0.5, 1e-12);
  EXPECT_NEAR(solver.x()(1), 0.5, 1e-12);
  ExpectKkt(qp, solver, 1e-10, "degenerate vertex");

  // Two opposite inequalities on one row make an equality: 1 <= x0 - x1 <= 1, plus x0 <= 5.
  Qp eq;
  eq.H = MatrixXd::Identity(2, 2);
  eq.f = VectorXd::Zero(2);
  eq.A.resize(3, 2);
  eq.A << 1, -1, 1, -1, 1, 0;
  eq.bl.resize(3);
  eq.bu.resize(3);
  eq.bl << 1, -kInf, -kInf;
  eq.bu << kInf, 1, 5;
  ASSERT_EQ(Solve(solver, eq), QpExit::kOptimal);
  EXPECT_NEAR(solver.x()(0), 0.5, 1e-12);
  EXPECT_NEAR(solver.x()(1), -0.5, 1e-12);
}

TEST(QpSolver, IllConditionedHessianStillMeetsTheKktConditions) {
  core::Rng rng(3);
  QpSolver solver(8, 12);
  for (int trial = 0; trial < 100; ++trial) {
    Qp qp = RandomQp(8, 12, 4, rng);
    // Eigenvalues from 1e-6 to 1e2 (condition 1e8) in a random basis.
    const Eigen::HouseholderQR<MatrixXd> qr(RandomMatrix(8, 8, rng));
    const MatrixXd q = qr.householderQ();
    VectorXd eig(8);
    for (int i = 0; i < 8; ++i)
      eig(i) = std::pow(10.0, -6.0 + 8.0 * i / 7.0);
    qp.H = q * eig.asDiagonal() * q.transpose();
    qp.H = 0.5 * (qp.H + qp.H.transpose());
    ASSERT_EQ(Solve(solver, qp), QpExit::kOptimal) << "trial " << trial;
    // The least-distance rows carry R^-1 (condition 1e4 here): bounds hold to 1e-7, not 1e-9.
    const Kkt r = KktResiduals(qp, solver.x(), solver.y());
    EXPECT_LE(r.stationarity, 1e-6) << trial;
    EXPECT_LE(r.primal, 1e-6) << trial;
    EXPECT_LE(r.dual_sign, 0.0) << trial;
  }
}

TEST(QpSolver, EqualitiesHoldAndContradictionsAreInfeasible) {
  QpSolver solver(3, 6);
  Qp qp;
  qp.H = MatrixXd::Identity(3, 3);
  qp.f = VectorXd::Zero(3);
  qp.A.resize(3, 3);
  qp.A << 1, 1, 1, 1, 1, 1, 1, -1, 0;  // x0 + x1 + x2 = 3 twice (redundant), x0 - x1 >= 1
  qp.bl.resize(3);
  qp.bu.resize(3);
  qp.bl << 3, 3, 1;
  qp.bu << 3, 3, kInf;
  ASSERT_EQ(Solve(solver, qp), QpExit::kOptimal);
  EXPECT_NEAR(solver.x().sum(), 3.0, 1e-12);
  EXPECT_GE(solver.x()(0) - solver.x()(1), 1.0 - 1e-12);
  ExpectKkt(qp, solver, 1e-10, "equalities");

  qp.bl(1) = qp.bu(1) = 4.0;  // the same row equal to 3 and to 4
  EXPECT_EQ(Solve(solver, qp), QpExit::kInfeasible);
  // x0 <= -1 as a simple bound against x0 >= 1 as a row.
  Qp bounds;
  bounds.H = MatrixXd::Identity(2, 2);
  bounds.f = VectorXd::Ones(2);
  bounds.ms = 1;
  bounds.A.resize(1, 2);
  bounds.A << 1, 0;
  bounds.bl.resize(2);
  bounds.bu.resize(2);
  bounds.bl << -kInf, 1.0;
  bounds.bu << -1.0, kInf;
  EXPECT_EQ(Solve(solver, bounds), QpExit::kInfeasible);
}

TEST(QpSolver, WarmStartFindsTheSameOptimumInFewerIterations) {
  core::Rng rng(4);
  QpSolver cold(20, 40);
  QpSolver warm(20, 40);
  int cold_iterations = 0, warm_iterations = 0;
  for (int trial = 0; trial < 50; ++trial) {
    Qp qp = RandomQp(20, 40, 10, rng);
    ASSERT_EQ(Solve(warm, qp), QpExit::kOptimal);
    // A nearby problem, as from one control step to the next.
    for (int i = 0; i < qp.f.size(); ++i)
      qp.f(i) += 0.01 * rng.Normal();
    ASSERT_EQ(Solve(cold, qp), QpExit::kOptimal);
    ASSERT_EQ(warm.Solve(qp.f, qp.bl, qp.bu, true), QpExit::kOptimal);
    EXPECT_LT((warm.x() - cold.x()).lpNorm<Eigen::Infinity>(), 1e-9);
    cold_iterations += cold.iterations();
    warm_iterations += warm.iterations();
  }
  EXPECT_LT(warm_iterations * 3, cold_iterations);
  // Bounds that no longer fit the kept set: a member's bound removed, another made an equality.
  {
    Qp qp = RandomQp(20, 40, 10, rng);
    ASSERT_EQ(Solve(warm, qp), QpExit::kOptimal);
    ASSERT_FALSE(warm.working_set().empty());
    const control::QpActiveConstraint member = warm.working_set().front();
    (member.side == control::QpSide::kUpper ? qp.bu : qp.bl)(member.index) =
        member.side == control::QpSide::kUpper ? kInf : -kInf;
    const int other = member.index == 0 ? 1 : 0;
    qp.bl(other) = qp.bu(other) =
        0.5 * (std::max(qp.bl(other), -1.0) + std::min(qp.bu(other), 1.0));
    const auto reference = Solve(cold, qp);
    ASSERT_EQ(warm.Solve(qp.f, qp.bl, qp.bu, true), reference);
    if (reference == QpExit::kOptimal) {
      EXPECT_LT((warm.x() - cold.x()).lpNorm<Eigen::Infinity>(), 1e-9);
    }
  }
  // A given working set that does not fit (wrong sides, unknown indices) is harmless.
  const Qp qp = RandomQp(20, 40, 10, rng);
  ASSERT_EQ(Solve(cold, qp), QpExit::kOptimal);
  const std::vector<control::QpActiveConstraint> junk = {
      {3, control::QpSide::kLower}, {39, control::QpSide::kUpper}, {1000, control::QpSide::kUpper}};
  warm.Setup(qp.H, qp.A, qp.ms);
  warm.SetWorkingSet(junk);
  ASSERT_EQ(warm.Solve(qp.f, qp.bl, qp.bu, true), QpExit::kOptimal);
  EXPECT_LT((warm.x() - cold.x()).lpNorm<Eigen::Infinity>(), 1e-9);
}

// Degenerate problems feasible by construction: integer data, rows that are multiples or sums of
// earlier rows, redundant equalities, bounds touching a known feasible point, some H nearly
// singular; each solved cold, then after perturbations of f and the bounds cold, warm and from
// the cold solve's working set. Every solve must be optimal with small KKT residuals and the
// three must agree. (It does not find the round-off cases of docs/control.md: those came from a
// review's stress program and are pinned by tests/data/qp/degenerate_*.json.)
TEST(QpSolver, DegenerateIntegerProblemsAreSolvedAlikeColdWarmAndFromAGivenSet) {
  core::Rng rng(8);
  const auto integer = [&rng](int lo, int hi) {
    return lo + static_cast<int>(rng.Uniform() * (hi - lo + 1));
  };
  QpSolver cold(10, 40), warm(10, 40), given(10, 40);
  int solves = 0;
  for (int trial = 0; trial < 10000; ++trial) {
    Qp qp;
    const int n = integer(2, 10);
    qp.ms = integer(0, n);
    const int m = integer(qp.ms, 40);
    MatrixXd q(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        q(i, j) = integer(-2, 2);
    qp.H = q.transpose() * q + MatrixXd::Identity(n, n) * (trial % 3 == 0 ? 1e-2 : 1.0);
    qp.A.resize(m - qp.ms, n);
    for (int i = 0; i < m - qp.ms; ++i) {
      const double u = rng.Uniform();
      if (i > 0 && u < 0.4) {
        qp.A.row(i) = qp.A.row(integer(0, i - 1)) * (u < 0.2 ? -2.0 : 1.0);
      } else if (i > 1 && u < 0.6) {
        qp.A.row(i) = qp.A.row(integer(0, i - 1)) + qp.A.row(integer(0, i - 1));
      } else {
        for (int j = 0; j < n; ++j)
          qp.A(i, j) = integer(-1, 1);
      }
    }
    VectorXd x0(n);
    for (int i = 0; i < n; ++i)
      x0(i) = integer(-1, 1);
    const VectorXd c0 = qp.C() * x0;
    qp.bl.resize(m);
    qp.bu.resize(m);
    for (int i = 0; i < m; ++i) {
      const double u = rng.Uniform();
      qp.bl(i) = u < 0.3 ? -kInf : c0(i) - (u < 0.6 ? 0.0 : integer(0, 2));
      qp.bu(i) = u > 0.7 ? kInf : c0(i) + (u > 0.4 ? 0.0 : integer(0, 2));
      if (u > 0.45 && u < 0.55) qp.bl(i) = qp.bu(i) = c0(i);
    }
    qp.f.resize(n);
    for (int i = 0; i < n; ++i)
      qp.f(i) = integer(-20, 20);
    ASSERT_EQ(Solve(cold, qp), QpExit::kOptimal) << "trial " << trial;
    ASSERT_EQ(Solve(warm, qp), QpExit::kOptimal);
    ASSERT_EQ(given.Setup(qp.H, qp.A, qp.ms), QpExit::kOptimal);
    for (int rep = 0; rep < 3; ++rep) {
      for (int i = 0; i < n; ++i)
        qp.f(i) += integer(-3, 3);
      for (int i = 0; i < m; ++i) {  // loosen some bounds: x0 stays feasible
        if (qp.bl(i) == qp.bu(i) || rng.Uniform() > 0.2) continue;
        qp.bl(i) -= integer(0, 1);
        qp.bu(i) += integer(0, 1);
      }
      ASSERT_EQ(cold.Solve(qp.f, qp.bl, qp.bu), QpExit::kOptimal) << trial << "/" << rep;
      ASSERT_EQ(warm.Solve(qp.f, qp.bl, qp.bu, true), QpExit::kOptimal) << trial << "/" << rep;
      given.SetWorkingSet(cold.working_set());
      ASSERT_EQ(given.Solve(qp.f, qp.bl, qp.bu, true), QpExit::kOptimal) << trial << "/" << rep;
      const double scale = 1.0 + cold.x().lpNorm<Eigen::Infinity>();
      EXPECT_LT((warm.x() - cold.x()).lpNorm<Eigen::Infinity>(), 1e-8 * scale);
      EXPECT_LT((given.x() - cold.x()).lpNorm<Eigen::Infinity>(), 1e-8 * scale);
      const Kkt r = KktResiduals(qp, cold.x(), cold.y());
      EXPECT_LE(r.stationarity, 1e-7) << trial;
      EXPECT_LE(r.primal, 1e-8) << trial;
      EXPECT_LE(r.dual_sign, 0.0) << trial;
      solves += 3;
    }
  }
  EXPECT_EQ(solves, 90000);
}

// The counter behind the allocation tests sees Eigen's heap use, which goes to malloc without
// operator new (Setup uses Eigen's LLT and matrix product, which keep small blocks on the
// stack).
TEST(QpSolver, TheAllocationCounterSeesEigensHeap) {
  if (!kCountsEveryAllocation) GTEST_SKIP() << "under a sanitizer only operator new is counted";
  const std::uint64_t before = AllocationCount();
  Eigen::VectorXd v = Eigen::VectorXd::Zero(100);
  v(3) = 1.0;
  EXPECT_GT(AllocationCount(), before);
  EXPECT_EQ(v.sum(), 1.0);
}

TEST(QpSolver, SetupAndSolveDoNotAllocate) {
  core::Rng rng(5);
  QpSolver solver(20, 40);
  std::vector<Qp> problems;
  for (int i = 0; i < 20; ++i)
    problems.push_back(RandomQp(20, 40, 10, rng, i % 2 == 0));
  const std::uint64_t before = AllocationCount();
  int optimal = 0;
  for (const Qp& qp : problems) {
    optimal += Solve(solver, qp) == QpExit::kOptimal;
    optimal += solver.Solve(qp.f, qp.bl, qp.bu, true) == QpExit::kOptimal;
  }
  EXPECT_EQ(AllocationCount(), before);
  EXPECT_EQ(optimal, 40);
}

TEST(QpSolver, ExitFlagsForBadProblems) {
  QpSolver solver(3, 4);
  MatrixXd h(2, 2);
  h << 1, 2, 2, 1;  // indefinite
  const MatrixXd none(0, 2);
  EXPECT_EQ(solver.Setup(h, none, 0), QpExit::kNotConvex);
  EXPECT_EQ(solver.Solve(VectorXd::Zero(2), VectorXd(0), VectorXd(0)), QpExit::kNotSetUp);
  EXPECT_EQ(solver.Setup(MatrixXd::Identity(4, 4), MatrixXd(0, 4), 0), QpExit::kInvalidInput);
  ASSERT_EQ(solver.Setup(MatrixXd::Identity(2, 2), MatrixXd::Ones(1, 2), 1), QpExit::kOptimal);
  VectorXd bl(2), bu(2);
  bl << 0, 1;
  bu << 1, 0;  // bl > bu
  EXPECT_EQ(solver.Solve(VectorXd::Zero(2), bl, bu), QpExit::kInvalidInput);
  bu << 1, std::nan("");
  EXPECT_EQ(solver.Solve(VectorXd::Zero(2), bl, bu), QpExit::kInvalidInput);
  EXPECT_EQ(solver.Solve(VectorXd::Zero(3), bl, bl), QpExit::kInvalidInput);

  core::Rng rng(6);
  control::QpSettings one;
  one.max_iterations = 1;
  QpSolver limited(20, 40, one);
  Qp qp = RandomQp(20, 40, 0, rng);
  EXPECT_EQ(Solve(limited, qp), QpExit::kIterationLimit);
  EXPECT_STREQ(control::ToString(QpExit::kIterationLimit), "iteration_limit");
}

}  // namespace
}  // namespace ace::test
