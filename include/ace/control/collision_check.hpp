// The collision check of planned joint paths (issue 6, deliverable 6): is the robot, moving along
// a path of joint positions, always at least `margin` away from itself, the table, the net and the
// floor, in continuous time? By conservative advancement: the pair distances measured at one knot
// certify every later stretch of the path along which no pair can have come within the margin,
// a joint displacement dq changing pair p's distance by at most sum_j r_pj |dq_j|
// (robot::CollisionModel::PairLeverArms); the next query is at the last certified knot.
// docs/control.md, "Collision check".
#pragma once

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
  // r_pj, pair-major (pairs x joints).
  std::span<const double> lever_arms() const { return arms_; }

 private:
  const robot::CollisionModel* model_;
  std::size_t joints_;
  std::size_t pairs_;
  std::vector<double> arms_;
  double margin_;
  mutable Eigen::VectorXd q_;
  mutable std::vector<double> distances_;       // of every pair at the last query
  mutable std::vector<double> strayed_;         // per joint: the largest |q - q_at_query| so far
  mutable std::vector<double> weights_;         // per joint: max over pairs of r_pj / slack_p
  mutable std::vector<std::uint8_t> evaluate_;  // the pairs the next query evaluates
};

}  // namespace ace::control
