// The collision check of planned joint paths (issue 6, deliverable 6): is the robot, moving along
// a path of joint positions, always at least `margin` away from itself, the table, the net and the
// floor, in continuous time? By conservative advancement: the pair distances measured at one knot
// certify the stretches of the path after it along which no pair can have come within the
// margin, a joint displacement dq changing pair p's distance by at most sum_j r_pj |dq_j|
// (robot::CollisionModel::PairLeverArms, refined by PairLeverArmsAtLastQuery); the next query is
// where the certified part ends. docs/control.md, "Collision check".
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "ace/robot/collision.hpp"

namespace ace::control {

enum class CollisionVerdict : int {
  kClear = 0,      // the whole path keeps the margin
  kCollision = 1,  // a knot is closer than the margin
  kTooClose = 2,   // the clearance at a knot is too small to certify the motion to the next one
};
const char* ToString(CollisionVerdict verdict);

struct CollisionCheckResult {
  CollisionVerdict verdict = CollisionVerdict::kClear;
  int knot = -1;               // where the verdict was reached (kCollision, kTooClose)
  int queries = 0;             // minimum-distance queries made
  double min_clearance = 0.0;  // the smallest distance (or lower bound of one) used [m]
};

class PathCollisionChecker {
 public:
  // The model's lever arms for the joint ranges [lower, upper] (joint order); `margin` [m] >= 0.
  // The model is borrowed (it must outlive the checker) and used for queries: one checker per
  // thread.
  PathCollisionChecker(const robot::CollisionModel& model, std::span<const double> lower,
                       std::span<const double> upper, double margin);

  // The path: `knots` joint vectors, knot-major (positions[k * N + j]), and for each knot the
  // bound of how far each joint strays from its knot value until the next knot
  // (excursions[k * N + j] >= 0; for the last knot, over whatever follows it). Does not
  // allocate.
  CollisionCheckResult Check(std::span<const double> positions, std::span<const double> excursions,
                             int knots) const;

  double margin() const { return margin_; }
  // Pairs moved relative to each other by at most two joints (on the default robot the racket's
  // shapes against the wrist_1 link, the pedestal against the table, net and floor) are
  // certified from a table of lower bounds of their distance over those joints' ranges, built
  // here (docs/control.md).
  std::size_t tabled_pairs() const { return tables_.size(); }
  // For tests: pair p's table bound at joint vector q (tabled false without a table, lower
  // -inf outside the table's ranges) and the largest loss its cells allow.
  struct TableBound {
    bool tabled = false;
    double lower = 0.0;
    double cell_slack = 0.0;
  };
  TableBound TableLowerBound(std::size_t p, std::span<const double> q) const;
  // r_pj, pair-major (pairs x joints).
  std::span<const double> lever_arms() const {
    return {arms_.data(), static_cast<std::size_t>(arms_.size())};
  }

 private:
  // Measures the pair distances at joint vector q: every pair if `all_pairs`, else those whose
  // lower bound is not comfortably clear; returns the nearest (a distance or lower bound).
  double Query(const double* q, bool all_pairs) const;
  // Whether the stretch from knot q (joint values) straying by at most `excursion` per joint is
  // certified by the last query; leaves the stretch's bound in step_.
  bool Certifies(const double* q, const double* excursion) const;
  // The same for pair p alone, given sum_j r_pj step_j (`moved`).
  bool PairCertifies(std::size_t p, double moved) const;

  // A pair's distance over a grid of the (one or two) joints that move it: per cell a lower bound,
  // the distance at the centre less the lever arms there times half the cell's widths.
  struct PairTable {
    std::size_t pair = 0;
    std::size_t axes = 0;                // the joints that move the pair: 1 or 2
    std::array<std::size_t, 2> joint{};  // their indices
    std::array<double, 2> origin{};      // each range's lower end
    std::array<double, 2> width{};       // the cells' widths
    std::array<std::size_t, 2> cells{1, 1};
    std::vector<double> lower;  // cells[0] x cells[1], row-major
    double slack = 0.0;         // the loss a cell's bound allows at most
    bool clear = false;         // every cell beyond the margin
  };
  void BuildTable(std::size_t p, std::span<const double> lower, std::span<const double> upper);
  // Fills the table with cells that lose at most `slack` each; true if every cell is clear.
  bool FillTable(PairTable& table, double slack, std::span<const double> lower,
                 std::span<const double> upper);
  // The cells the box q +- excursion (q alone for a null excursion) touches; false if it leaves
  // the table's ranges.
  bool CellRange(const PairTable& table, const double* q, const double* excursion,
                 std::array<std::size_t, 2>& first, std::array<std::size_t, 2>& last) const;
  // Whether the table certifies the stretch around knot q (its box q +- excursion).
  bool TableCertifies(const PairTable& table, const double* q, const double* excursion) const;

  const robot::CollisionModel* model_;
  std::size_t joints_;
  std::size_t pairs_;
  // r_pj over the joint ranges, pairs x joints (row-major: a pair's arms are contiguous).
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> arms_;
  double margin_;
  mutable Eigen::VectorXd q_;                   // the last query's joint vector
  mutable std::vector<double> distances_;       // of every pair there (or lower bounds)
  mutable std::vector<std::uint8_t> evaluate_;  // the pairs the next query evaluates
  mutable Eigen::VectorXd slack_;               // per pair: distance - margin
  mutable std::vector<std::size_t> tight_;      // the pairs not comfortably clear (capacity: all)
  mutable Eigen::VectorXd inverse_slack_;       // per pair: 1 / slack
  mutable Eigen::RowVectorXd weights_;          // per joint: max over pairs of r_pj / slack_p
  mutable Eigen::RowVectorXd loose_weights_;    // the same over the comfortable pairs
  mutable Eigen::VectorXd step_;                // per joint: a displacement bound (scratch)
  mutable Eigen::VectorXd moved_;               // per pair: sum_j r_pj step_j (scratch)
  mutable std::vector<double> local_arms_;      // the lever arms at q_, pair-major ...
  mutable std::vector<std::uint8_t> local_known_;  // ... for the pairs that have needed them
  std::vector<PairTable> tables_;
  std::vector<std::uint8_t> tabled_;  // per pair: has a table
};

}  // namespace ace::control
