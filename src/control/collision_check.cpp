// Conservative advancement along a joint path with the robot's collision model.
#include "ace/control/collision_check.hpp"

#include <algorithm>
#include <cmath>
#include <span>
#include <stdexcept>

namespace ace::control {
namespace {

// A pair whose distance is bounded below by this much beyond the margin is not evaluated again
// at the next query (its bound is used instead) [m].
constexpr double kComfortable = 0.2;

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
  evaluate_.assign(pairs_, 1);
  local_arms_.assign(pairs_ * joints_, 0.0);
  local_known_.assign(pairs_, 0);
  tight_.reserve(pairs_);
  arm_matrix_ =
      Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          arms_.data(), static_cast<Eigen::Index>(pairs_), static_cast<Eigen::Index>(joints_));
  const auto np = static_cast<Eigen::Index>(pairs_);
  const auto nj = static_cast<Eigen::Index>(joints_);
  slack_ = Eigen::VectorXd::Zero(np);
  moved_ = Eigen::VectorXd::Zero(np);
  loose_inverse_ = Eigen::VectorXd::Zero(np);
  tight_inverse_ = Eigen::VectorXd::Zero(np);
  step_ = Eigen::VectorXd::Zero(nj);
  weights_ = Eigen::RowVectorXd::Zero(nj);
  loose_weights_ = Eigen::RowVectorXd::Zero(nj);
}

double PathCollisionChecker::Query(const double* q, bool all_pairs) const {
  const auto nj = static_cast<Eigen::Index>(joints_);
  const Eigen::Map<const Eigen::VectorXd> to(q, nj);
  Eigen::Map<Eigen::VectorXd> distances(distances_.data(), static_cast<Eigen::Index>(pairs_));
  // The pairs to evaluate: all, or those whose distance, bounded from below by the last value
  // minus how far the pair can have closed in since (sum_j r_pj |dq_j|), is not comfortably
  // clear. The others keep that lower bound, which certifies as well as the distance itself, only
  // more cautiously.
  if (all_pairs) {
    std::fill(evaluate_.begin(), evaluate_.end(), 1);
  } else {
    step_ = (to - q_).cwiseAbs();
    moved_.noalias() = arm_matrix_ * step_;
    distances -= moved_;
    for (std::size_t p = 0; p < pairs_; ++p)
      evaluate_[p] = distances_[p] < margin_ + kComfortable ? 1 : 0;
  }
  q_ = to;
  model_->PairDistances(q_, evaluate_, distances_);
  std::fill(local_known_.begin(), local_known_.end(), 0);
  const double nearest = distances.minCoeff();
  if (nearest > margin_) {
    // The sufficient tests of Certifies: sum_j w_j bound_j < 1 with w_j the largest
    // r_pj / (d_p - margin) over all pairs, and the same over the comfortably clear pairs only
    // (the others are then tested one by one).
    slack_ = distances.array() - margin_;
    tight_inverse_ = slack_.cwiseInverse();
    tight_.clear();
    for (std::size_t p = 0; p < pairs_; ++p) {
      const auto i = static_cast<Eigen::Index>(p);
      const bool tight = distances_[p] < margin_ + kComfortable;
      if (tight) tight_.push_back(p);  // within the capacity reserved for every pair
      loose_inverse_(i) = tight ? 0.0 : tight_inverse_(i);
      if (!tight) tight_inverse_(i) = 0.0;
    }
    loose_weights_ = (arm_matrix_.array().colwise() * loose_inverse_.array()).colwise().maxCoeff();
    weights_ = loose_weights_.cwiseMax(
        (arm_matrix_.array().colwise() * tight_inverse_.array()).colwise().maxCoeff().matrix());
  }
  return nearest;
}

bool PathCollisionChecker::PairCertifies(std::size_t p, double moved) const {
  const std::size_t n = joints_;
  const double slack = slack_(static_cast<Eigen::Index>(p));
  if (moved < slack) return true;
  // The lever arms at the query itself (robot::CollisionModel::PairLeverArmsAtLastQuery).
  double* local = local_arms_.data() + p * n;
  if (local_known_[p] == 0) {
    model_->PairLeverArmsAtLastQuery(p, std::span<double>(local, n));
    local_known_[p] = 1;
  }
  double refined = 0.0;
  for (std::size_t j = 0; j < n; ++j)
    refined += local[j] * step_(static_cast<Eigen::Index>(j));
  return refined < slack;
}

bool PathCollisionChecker::Certifies(const double* q, const double* excursion) const {
  const auto nj = static_cast<Eigen::Index>(joints_);
  // step_: the bound of how far each joint strays from the query over the stretch.
  step_ = (Eigen::Map<const Eigen::VectorXd>(q, nj) - q_).cwiseAbs() +
          Eigen::Map<const Eigen::VectorXd>(excursion, nj);
  if (weights_.dot(step_) < 1.0) return true;
  if (loose_weights_.dot(step_) < 1.0) {
    for (const std::size_t p : tight_) {
      if (!PairCertifies(p, arm_matrix_.row(static_cast<Eigen::Index>(p)).dot(step_))) {
        return false;
      }
    }
    return true;
  }
  moved_.noalias() = arm_matrix_ * step_;
  for (std::size_t p = 0; p < pairs_; ++p) {
    if (!PairCertifies(p, moved_(static_cast<Eigen::Index>(p)))) return false;
  }
  return true;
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
  // Stretch i: knot i and the motion from it to knot i + 1 (the last: whatever follows it).
  const auto certifies = [&](int i) {
    const std::size_t at = static_cast<std::size_t>(i) * n;
    return Certifies(positions.data() + at, excursions.data() + at);
  };
  int done = 0;           // stretches 0 .. done - 1 are certified
  bool all_pairs = true;  // at the first query, and again where bounds alone cannot certify
  for (;;) {
    // A query where the certified part ends; it certifies the stretches after it one by one.
    const int k = done;
    const double nearest = Query(positions.data() + static_cast<std::size_t>(k) * n, all_pairs);
    result.min_clearance = result.queries == 0 ? nearest : std::min(result.min_clearance, nearest);
    ++result.queries;
    if (nearest <= margin_) {
      result.verdict = CollisionVerdict::kCollision;
      result.knot = k;
      return result;
    }
    while (done < knots && certifies(done))
      ++done;
    if (done == knots) return result;  // the whole path, and what follows it, is certified
    if (done == k) {
      if (!all_pairs) {  // some distances were bounds: measure them all here before giving up
        all_pairs = true;
        continue;
      }
      result.verdict = CollisionVerdict::kTooClose;
      result.knot = k;
      return result;
    }
    all_pairs = false;
  }
}

}  // namespace ace::control
