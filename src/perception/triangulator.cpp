// Triangulation: a linear start, Gauss-Newton on the pixel residuals, consensus over views.
#include "ace/perception/triangulator.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace ace::perception {
namespace {

// Below this ratio of the smallest to the largest eigenvalue of the linear normal matrix the rays
// are taken as parallel: about (1e-5 rad)^2 between two rays.
constexpr double kMinConditionRatio = 1e-10;

using Normals = std::array<Eigen::Vector2d, kMaxTriangulationViews>;

bool Has(std::uint32_t set, int i) {
  return (set >> i) & 1u;
}

// The inhomogeneous DLT: each view's two rows (a r3 - r1) X = t1 - a t3, (b r3 - r2) X = t2 - b t3
// on its undistorted normalised coordinates (a, b), each row scaled to unit length, solved in
// least squares. False when the views' rays are nearly parallel.
bool LinearPoint(std::span<const TriangulationView> views, const Normals& normals,
                 std::uint32_t set, Eigen::Vector3d& p) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  Eigen::Vector3d y = Eigen::Vector3d::Zero();
  for (int i = 0; i < static_cast<int>(views.size()); ++i) {
    if (!Has(set, i)) continue;
    const CameraCalibration& c = views[i].camera->calibration();
    const Eigen::Matrix3d& r = c.rotation;
    const Eigen::Vector3d& t = c.translation;
    for (int axis = 0; axis < 2; ++axis) {
      const double n = normals[i][axis];
      Eigen::Vector3d row = n * r.row(2).transpose() - r.row(axis).transpose();
      double rhs = t[axis] - n * t.z();
      const double scale = 1.0 / row.norm();
      row *= scale;
      rhs *= scale;
      m.selfadjointView<Eigen::Lower>().rankUpdate(row);
      y += rhs * row;
    }
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
  eigen.computeDirect(m, Eigen::EigenvaluesOnly);
  if (!(eigen.eigenvalues()(0) > kMinConditionRatio * eigen.eigenvalues()(2))) return false;
  p = m.ldlt().solve(y);
  return p.allFinite();
}

// Gauss-Newton on sum ((pixel_i(p) - measured_i) / sigma_i)^2 over the set. Returns false if the
// point leaves the front of a camera or the normal matrix is singular; h is the last normal
// matrix (J'J of the sigma-scaled residuals).
bool Refine(std::span<const TriangulationView> views, std::uint32_t set,
            const TriangulatorSettings& settings, Eigen::Vector3d& p, Eigen::Matrix3d& h,
            int& iterations) {
  bool converged = false;
  for (iterations = 0;; ++iterations) {
    h.setZero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (int i = 0; i < static_cast<int>(views.size()); ++i) {
      if (!Has(set, i)) continue;
      Eigen::Vector2d pixel;
      Eigen::Matrix<double, 2, 3> j;
      if (!views[i].camera->ProjectWithJacobian(p, pixel, j)) return false;
      const double w = 1.0 / (views[i].sigma * views[i].sigma);
      h.noalias() += w * j.transpose() * j;
      g.noalias() += w * j.transpose() * (pixel - views[i].pixel);
    }
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(h);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0.0)) return false;
    if (converged || iterations >= settings.max_iterations) return true;  // h is at p
    const Eigen::Vector3d step = ldlt.solve(g);
    p -= step;
    if (!p.allFinite()) return false;
    converged = !(step.norm() > settings.step_tolerance);
  }
}

// The views that agree with p within the threshold, and their squared errors' sum.
std::uint32_t Agreeing(std::span<const TriangulationView> views, const Eigen::Vector3d& p,
                       double threshold, double& sum_squared,
                       std::array<double, kMaxTriangulationViews>* errors) {
  std::uint32_t set = 0;
  sum_squared = 0.0;
  for (int i = 0; i < static_cast<int>(views.size()); ++i) {
    const auto pixel = views[i].camera->Project(p);
    const double error = pixel ? (*pixel - views[i].pixel).norm() : INFINITY;
    if (errors) (*errors)[i] = error;
    if (error <= threshold) {
      set |= 1u << i;
      sum_squared += error * error;
    }
  }
  return set;
}

}  // namespace

const char* ToString(TriangulationStatus status) {
  switch (status) {
    case TriangulationStatus::kOk:
      return "ok";
    case TriangulationStatus::kTooFewViews:
      return "too few views";
    case TriangulationStatus::kNoConsensus:
      return "no consensus";
    case TriangulationStatus::kDegenerate:
      return "degenerate";
  }
  return "unknown";
}

TriangulationStatus Triangulate(std::span<const TriangulationView> views,
                                const TriangulatorSettings& settings, TriangulatedPoint& out) {
  views = views.first(std::min<std::size_t>(views.size(), kMaxTriangulationViews));
  const int n = static_cast<int>(views.size());
  if (n < 2) return TriangulationStatus::kTooFewViews;
  Normals normals;
  for (int i = 0; i < n; ++i)
    normals[i] = views[i].camera->Undistort(views[i].pixel);
  const std::uint32_t all = n == 32 ? ~0u : (1u << n) - 1u;

  // Every view first: with no wrong detection this is the answer.
  Eigen::Vector3d p;
  Eigen::Matrix3d h;
  int iterations = 0;
  double sum_squared = 0.0;
  std::uint32_t set = all;
  bool solved = false;
  if (LinearPoint(views, normals, all, p)) {
    solved = Refine(views, all, settings, p, h, iterations) &&
             Agreeing(views, p, settings.inlier_threshold, sum_squared, nullptr) == all;
  }

  if (!solved) {
    // Consensus: the point of each pair of views, the pair agreed with by the most views (ties
    // to the smaller squared error).
    std::uint32_t best = 0;
    int best_count = 0;
    bool any_pair = false;
    double best_sum = INFINITY;
    for (int i = 0; i < n; ++i) {
      for (int j = i + 1; j < n; ++j) {
        const std::uint32_t pair = (1u << i) | (1u << j);
        Eigen::Vector3d q;
        if (!LinearPoint(views, normals, pair, q)) continue;
        any_pair = true;
        double sum = 0.0;
        const std::uint32_t agreeing = Agreeing(views, q, settings.inlier_threshold, sum, nullptr);
        if ((agreeing & pair) != pair) continue;
        const int count = std::popcount(agreeing);
        if (count > best_count || (count == best_count && sum < best_sum)) {
          best = agreeing;
          best_count = count;
          best_sum = sum;
        }
      }
    }
    if (best_count < 2) {
      // Degenerate only when no pair of views had a point at all.
      return any_pair ? TriangulationStatus::kNoConsensus : TriangulationStatus::kDegenerate;
    }
    // Refine on the agreeing views, then take again those that agree with the refined point,
    // until the set stands still.
    set = best;
    for (int round = 0; round < 4; ++round) {
      if (!LinearPoint(views, normals, set, p)) return TriangulationStatus::kDegenerate;
      if (!Refine(views, set, settings, p, h, iterations)) return TriangulationStatus::kNoConsensus;
      const std::uint32_t agreeing =
          Agreeing(views, p, settings.inlier_threshold, sum_squared, nullptr);
      if (agreeing == set || std::popcount(agreeing) < 2) break;
      set = agreeing;
    }
  }

  TriangulatedPoint result;
  result.p = p;
  result.covariance = h.inverse();
  result.iterations = iterations;
  result.inliers = Agreeing(views, p, settings.inlier_threshold, sum_squared, &result.errors);
  result.inlier_count = std::popcount(result.inliers);
  if (result.inlier_count < 2) return TriangulationStatus::kNoConsensus;
  result.rms = std::sqrt(sum_squared / result.inlier_count);
  out = result;
  return TriangulationStatus::kOk;
}

}  // namespace ace::perception
