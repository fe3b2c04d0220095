// Conservative advancement along a joint path with the robot's collision model.
#include "ace/control/collision_check.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ace::control {
namespace {

// A pair whose distance is bounded below by this much beyond the margin is not evaluated again
// at the next query (its bound is used instead) [m].
constexpr double kComfortable = 0.05;

}  // namespace

const char* ToString(CollisionVerdict verdict) {
  switch (verdict) {
    case CollisionVerdict::kClear:
      return "clear";
    case CollisionVerdict::kCollision:
      return "collision";
    case CollisionVerdict::kTooClose:
      return "too_close";
  }
  return "unknown";
}

PathCollisionChecker::PathCollisionChecker(const robot::CollisionModel& model,
                                           std::span<const double> lower,
                                           std::span<const double> upper, double margin)
    : model_(&model),
      joints_(model.joint_count()),
      pairs_(model.pair_count()),
      arms_(model.PairLeverArms(lower, upper)),
      margin_(margin) {
  if (!(margin >= 0.0)) throw std::invalid_argument("PathCollisionChecker: margin < 0");
  q_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(joints_));
  distances_.assign(pairs_, 0.0);
  strayed_.assign(joints_, 0.0);
  weights_.assign(joints_, 0.0);
  evaluate_.assign(pairs_, 1);
}

CollisionCheckResult PathCollisionChecker::Check(std::span<const double> positions,
                                                 std::span<const double> excursions,
                                                 int knots) const {
  const std::size_t n = joints_;
  CollisionCheckResult result;
  if (knots <= 0) return result;
  if (positions.size() < static_cast<std::size_t>(knots) * n ||
      excursions.size() < static_cast<std::size_t>(knots) * n) {
    throw std::invalid_argument("PathCollisionChecker::Check: fewer values than knots x joints");
  }
  const auto at = [&](std::span<const double> values, int k, std::size_t j) {
    return values[static_cast<std::size_t>(k) * n + j];
  };
  int k = 0;
  bool first = true;      // evaluate every pair: at the first knot ...
  bool all_pairs = true;  // ... and again where the bounds alone cannot certify the next stretch
  for (;;) {
    // The pairs to evaluate: at the first knot all; later those whose distance, bounded from
    // below by the last value minus how far the pair can have closed in since (sum_j r_pj
    // |dq_j|), is not comfortably clear. The others keep that lower bound, which certifies as
    // well as the distance itself, only more cautiously.
    for (std::size_t p = 0; p < pairs_; ++p) {
      if (first) {
        evaluate_[p] = 1;
        continue;
      }
      const double* arm = arms_.data() + p * n;
      double closed = 0.0;
      for (std::size_t j = 0; j < n; ++j) {
        closed += arm[j] * std::abs(at(positions, k, j) - q_(static_cast<Eigen::Index>(j)));
      }
      distances_[p] -= closed;
      evaluate_[p] = all_pairs || distances_[p] < margin_ + kComfortable ? 1 : 0;
    }
    first = false;
    const bool exact = all_pairs;
    all_pairs = false;
    for (std::size_t j = 0; j < n; ++j)
      q_(static_cast<Eigen::Index>(j)) = at(positions, k, j);
    model_->PairDistances(q_, evaluate_, distances_);
    const double nearest = *std::min_element(distances_.begin(), distances_.end());
    result.min_clearance = result.queries == 0 ? nearest : std::min(result.min_clearance, nearest);
    ++result.queries;
    if (nearest <= margin_) {
      result.verdict = CollisionVerdict::kCollision;
      result.knot = k;
      return result;
    }
    // A quick sufficient test per stretch: sum_j w_j strayed_j < 1 with w_j the largest
    // r_pj / (d_p - margin) over the pairs; the exact per-pair test only where it fails.
    std::fill(weights_.begin(), weights_.end(), 0.0);
    for (std::size_t p = 0; p < pairs_; ++p) {
      const double slack = distances_[p] - margin_;
      const double* arm = arms_.data() + p * n;
      for (std::size_t j = 0; j < n; ++j)
        weights_[j] = std::max(weights_[j], arm[j] / slack);
    }
    std::fill(strayed_.begin(), strayed_.end(), 0.0);
    int last = k;  // knots k .. last and the motion between them are certified
    for (int i = k;; ++i) {
      // The stretch from knot i to the next one (or to the end, after the last knot).
      for (std::size_t j = 0; j < n; ++j) {
        const double reach =
            std::abs(at(positions, i, j) - q_(static_cast<Eigen::Index>(j))) + at(excursions, i, j);
        strayed_[j] = std::max(strayed_[j], reach);
      }
      double quick = 0.0;
      for (std::size_t j = 0; j < n; ++j)
        quick += weights_[j] * strayed_[j];
      bool certified = true;
      for (std::size_t p = 0; p < pairs_ && certified && !(quick < 1.0); ++p) {
        const double* arm = arms_.data() + p * n;
        double moved = 0.0;
        for (std::size_t j = 0; j < n; ++j)
          moved += arm[j] * strayed_[j];
        certified = moved < distances_[p] - margin_;
      }
      if (!certified) break;
      if (i == knots - 1) return result;  // the whole path, and what follows it, is certified
      last = i + 1;
    }
    if (last == k) {
      if (!exact) {  // some distances were bounds: measure them all here before giving up
        all_pairs = true;
        continue;
      }
      result.verdict = CollisionVerdict::kTooClose;
      result.knot = k;
      return result;
    }
    k = last;
  }
}

}  // namespace ace::control
