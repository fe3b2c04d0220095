// Conservative advancement along a joint path with the robot's collision model.
#include "ace/control/collision_check.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <span>
#include <stdexcept>

namespace ace::control {
namespace {

// A pair whose distance is bounded below by this much beyond the margin is not evaluated again
// at the next query (its bound is used instead) [m].
constexpr double kComfortable = 0.2;

// Pair tables: the cells are sized so that their lower bounds lose at most kTableSlack to the
// lever arms (doubled until the table has at most kTableCells cells); first with 16 and 4 times
// that, which suffice for a pair that never comes near the margin.
constexpr double kTableSlack = 0.008;  // [m]
constexpr std::size_t kTableCells = 100000;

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
    : model_(&model), joints_(model.joint_count()), pairs_(model.pair_count()), margin_(margin) {
  if (!(margin >= 0.0)) throw std::invalid_argument("PathCollisionChecker: margin < 0");
  q_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(joints_));
  distances_.assign(pairs_, 0.0);
  evaluate_.assign(pairs_, 1);
  local_arms_.assign(pairs_ * joints_, 0.0);
  local_known_.assign(pairs_, 0);
  tight_.reserve(pairs_);
  const std::vector<double> arms = model.PairLeverArms(lower, upper);
  arms_ = Eigen::Map<const decltype(arms_)>(arms.data(), static_cast<Eigen::Index>(pairs_),
                                            static_cast<Eigen::Index>(joints_));
  const auto np = static_cast<Eigen::Index>(pairs_);
  const auto nj = static_cast<Eigen::Index>(joints_);
  slack_ = Eigen::VectorXd::Zero(np);
  moved_ = Eigen::VectorXd::Zero(np);
  inverse_slack_ = Eigen::VectorXd::Zero(np);
  step_ = Eigen::VectorXd::Zero(nj);
  weights_ = Eigen::RowVectorXd::Zero(nj);
  loose_weights_ = Eigen::RowVectorXd::Zero(nj);
  tabled_.assign(pairs_, 0);
  for (std::size_t p = 0; p < pairs_; ++p)
    BuildTable(p, lower, upper);
}

void PathCollisionChecker::BuildTable(std::size_t p, std::span<const double> lower,
                                      std::span<const double> upper) {
  PairTable table;
  table.pair = p;
  for (std::size_t j = 0; j < joints_; ++j) {
    if (arms_(static_cast<Eigen::Index>(p), static_cast<Eigen::Index>(j)) == 0.0) continue;
    if (table.axes == 2) return;  // three or more joints: left to the queries
    table.joint[table.axes++] = j;
  }
  if (table.axes == 0) return;  // (a pair no joint moves)
  for (const double slack : {16.0 * kTableSlack, 4.0 * kTableSlack, kTableSlack}) {
    if (FillTable(table, slack, lower, upper)) break;
  }
  tabled_[p] = 1;
  tables_.push_back(std::move(table));
}

bool PathCollisionChecker::FillTable(PairTable& table, double slack, std::span<const double> lower,
                                     std::span<const double> upper) {
  const std::size_t p = table.pair;
  const auto arm = [&](std::size_t j) {
    return arms_(static_cast<Eigen::Index>(p), static_cast<Eigen::Index>(j));
  };
  // Cells of width w_d = slack / r_d along each axis (a lower bound's loss r_d w_d / 2 each);
  // an unused second axis keeps one cell.
  for (;;) {
    std::size_t total = 1;
    for (std::size_t d = 0; d < table.axes; ++d) {
      const std::size_t j = table.joint[d];
      const double range = upper[j] - lower[j];
      table.origin[d] = lower[j];
      table.cells[d] =
          std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(range * arm(j) / slack)));
      table.width[d] = range / static_cast<double>(table.cells[d]);
      total *= table.cells[d];
    }
    if (total <= kTableCells) break;
    slack *= 2.0;
  }
  table.lower.resize(table.cells[0] * table.cells[1]);
  // The pair's distance depends on these joints only: the others stay at mid-range.
  Eigen::VectorXd q(static_cast<Eigen::Index>(joints_));
  for (std::size_t j = 0; j < joints_; ++j)
    q(static_cast<Eigen::Index>(j)) = 0.5 * (lower[j] + upper[j]);
  std::vector<std::uint8_t> only(pairs_, 0);
  only[p] = 1;
  std::vector<double> local(joints_);
  double lowest = std::numeric_limits<double>::infinity();
  for (std::size_t a = 0; a < table.cells[0]; ++a) {
    for (std::size_t b = 0; b < table.cells[1]; ++b) {
      const std::array<std::size_t, 2> cell{a, b};
      for (std::size_t d = 0; d < table.axes; ++d) {
        q(static_cast<Eigen::Index>(table.joint[d])) =
            table.origin[d] + (static_cast<double>(cell[d]) + 0.5) * table.width[d];
      }
      model_->PairDistances(q, only, distances_);
      model_->PairLeverArmsAtLastQuery(p, local);
      // Every configuration of the cell is within half a width of its centre along each axis.
      double loss = 0.0;
      for (std::size_t d = 0; d < table.axes; ++d)
        loss += 0.5 * table.width[d] * local[table.joint[d]];
      const double bound = distances_[p] - loss;
      table.lower[a * table.cells[1] + b] = bound;
      lowest = std::min(lowest, bound);
    }
  }
  table.slack = slack;
  table.clear = lowest > margin_;
  return table.clear;
}

bool PathCollisionChecker::CellRange(const PairTable& table, const double* q,
                                     const double* excursion, std::array<std::size_t, 2>& first,
                                     std::array<std::size_t, 2>& last) const {
  first = {0, 0};
  last = {0, 0};
  for (std::size_t d = 0; d < table.axes; ++d) {
    const std::size_t j = table.joint[d];
    const double spread = excursion != nullptr ? excursion[j] : 0.0;
    const double from = (q[j] - spread - table.origin[d]) / table.width[d];
    const double to = (q[j] + spread - table.origin[d]) / table.width[d];
    // Beyond the table (outside the joint's range): not covered.
    if (!(from >= 0.0) || !(to < static_cast<double>(table.cells[d]))) return false;
    first[d] = static_cast<std::size_t>(from);
    last[d] = static_cast<std::size_t>(to);
  }
  return true;
}

PathCollisionChecker::TableBound PathCollisionChecker::TableLowerBound(
    std::size_t p, std::span<const double> q) const {
  TableBound result;
  for (const PairTable& table : tables_) {
    if (table.pair != p) continue;
    result.tabled = true;
    result.cell_slack = table.slack;
    std::array<std::size_t, 2> cell{}, same{};
    result.lower = CellRange(table, q.data(), nullptr, cell, same)
                       ? table.lower[cell[0] * table.cells[1] + cell[1]]
                       : -std::numeric_limits<double>::infinity();
  }
  return result;
}

bool PathCollisionChecker::TableCertifies(const PairTable& table, const double* q,
                                          const double* excursion) const {
  if (table.clear) return true;
  std::array<std::size_t, 2> first{}, last{};
  if (!CellRange(table, q, excursion, first, last)) return false;
  for (std::size_t a = first[0]; a <= last[0]; ++a) {
    for (std::size_t b = first[1]; b <= last[1]; ++b) {
      if (!(table.lower[a * table.cells[1] + b] > margin_)) return false;
    }
  }
  return true;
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
    moved_.noalias() = arms_ * step_;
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
    inverse_slack_ = slack_.cwiseInverse();
    tight_.clear();
    weights_.setZero();
    loose_weights_.setZero();
    for (std::size_t p = 0; p < pairs_; ++p) {
      if (tabled_[p] != 0) continue;  // certified by its table first (Certifies)
      const bool tight = distances_[p] < margin_ + kComfortable;
      if (tight) tight_.push_back(p);  // within the capacity reserved for every pair
      double* weights = tight ? weights_.data() : loose_weights_.data();
      const double inverse = inverse_slack_(static_cast<Eigen::Index>(p));
      const double* arm = arms_.data() + p * joints_;  // (row-major: the pair's row)
      for (std::size_t j = 0; j < joints_; ++j)
        weights[j] = std::max(weights[j], arm[j] * inverse);
    }
    weights_ = weights_.cwiseMax(loose_weights_);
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
  // The pairs with a table: by the table over the stretch's own box, else as the others.
  for (const PairTable& table : tables_) {
    if (!TableCertifies(table, q, excursion) &&
        !PairCertifies(table.pair, arms_.row(static_cast<Eigen::Index>(table.pair)).dot(step_))) {
      return false;
    }
  }
  if (weights_.dot(step_) < 1.0) return true;
  if (loose_weights_.dot(step_) < 1.0) {
    for (const std::size_t p : tight_) {
      if (!PairCertifies(p, arms_.row(static_cast<Eigen::Index>(p)).dot(step_))) {
        return false;
      }
    }
    return true;
  }
  moved_.noalias() = arms_ * step_;
  for (std::size_t p = 0; p < pairs_; ++p) {
    if (tabled_[p] == 0 && !PairCertifies(p, moved_(static_cast<Eigen::Index>(p)))) return false;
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
