// The feasible-action mapper (issue 6, deliverable 2; the paper's eq. 12): each joint's pair of
// action components (a_q, a_qd) in (-1, 1)^2 becomes a target position and velocity one horizon
// (T periods, 32 ms) ahead that the jerk-minimising QP can reach within every limit and from
// which the joint can still be stopped: the target lies in the safe set S, so the plan after it
// stays feasible too (recursive feasibility). docs/control.md, "Feasible-action mapper", derives
// it; in short:
//
//  - S, the safe set: the (q, qd, qdd) from which a fixed linear braking law (a constant jerk
//    per horizon, -k . (qd, qdd), closed-loop double pole rho per horizon) brings the joint to
//    rest with every 1 kHz sample inside the position, velocity, acceleration and jerk limits.
//    It is a polytope, control-invariant by construction (one braking horizon leads from S into
//    S), and inside the maximal set of JointConstraintSet.
//  - The feasible region F(x0): the terminal (q, qd) of the two-piece witnesses (jerk j1 over
//    the first half of the horizon, j2 over the second, |j| <= J) whose every sample is inside
//    the limits and whose terminal state is in S. It is a convex polygon (the constraints are
//    linear in (j1, j2); cut short of S's curved boundary by 1e-5 of the range), never empty
//    when x0 is in S (the braking law's own horizon is such a witness and is put back into it),
//    and every point of it is reachable: its witness is a feasible point of the QP.
//  - The map, velocity first: a_qd spans F's velocity range, a_q the slice of F at that
//    velocity, both affinely. Centre to centre (the middle of the range and of the slice),
//    boundary to boundary, a bijection from the open box onto F's interior; Inverse() undoes it.
//
// The two-piece family and the linear braking law make F and S inner approximations of the exact
// reachable and maximal invariant sets; docs/control.md gives their size for the default limits.
#pragma once

#include <array>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "ace/control/jerk_trajectory.hpp"
#include "ace/control/joint_constraints.hpp"
#include "ace/robot/joint_limits.hpp"

namespace ace::control {

enum class MapStatus : int {
  kOk = 0,
  kOutOfRange = 1,   // an action component outside [-1, 1] (or the inverse's target outside F)
  kEmptyRegion = 2,  // F(x0) is empty or degenerate: the start is outside the safe set S
};
const char* ToString(MapStatus status);

// The convex polygon F(x0) in (q, qd) at the end of the horizon, counter-clockwise.
struct FeasibleRegion {
  static constexpr int kCapacity = 256;
  int size = 0;
  std::array<Eigen::Vector2d, kCapacity> vertices;  // (q, qd)
  Interval velocity;                                // qd range of the vertices

  bool empty() const { return size < 3; }
  // The positions of the region at velocity qd (empty outside the velocity range).
  Interval Slice(double qd) const;
};

// A mapped target: the terminal position and velocity, and the terminal accelerations that keep
// the terminal state in S (the QP's interval for it); `witness_qdd` is the two-piece witness's.
struct MappedTarget {
  double q = 0.0;
  double qd = 0.0;
  Interval qdd;
  double witness_qdd = 0.0;
};

namespace detail {
// A convex polygon (counter-clockwise) answering max_c c . w over its vertices in O(log n): the
// vertex whose two edges' outward normals enclose w, found by bisection on the normals' angles.
class SupportPolygon {
 public:
  SupportPolygon() = default;
  explicit SupportPolygon(std::vector<Eigen::Vector2d> hull);
  // max over the vertices of c . w, and which vertex attains it.
  double Max(const Eigen::Vector2d& w, int* vertex = nullptr) const;
  // An upper bound of Max(w) from the bounding box, in two products.
  double Bound(const Eigen::Vector2d& w) const;
  const std::vector<Eigen::Vector2d>& vertices() const { return vertices_; }

 private:
  std::vector<Eigen::Vector2d> vertices_;
  std::vector<double> normal_angles_;                // of edge i (vertex i to i + 1), increasing
  Eigen::Vector2d lower_ = Eigen::Vector2d::Zero();  // the bounding box
  Eigen::Vector2d upper_ = Eigen::Vector2d::Zero();
};
}  // namespace detail

class JointActionMapper {
 public:
  // `segments` (T, even) periods of `period` seconds: the horizon. Chooses the braking pole rho
  // that maximises the volume of S (docs/control.md). Throws std::invalid_argument for invalid
  // limits or an odd T.
  JointActionMapper(const robot::JointLimit& limits, int segments, double period);

  // F(x0). Does not allocate.
  void Region(const JointSample& start, FeasibleRegion& region) const;

  // a_q, a_qd in [-1, 1] (+-1: F's boundary) to the target; kOutOfRange outside the box or for
  // NaN, kEmptyRegion when F(x0) is empty or one point (start outside S).
  MapStatus Map(const JointSample& start, double a_q, double a_qd, MappedTarget& out) const;
  // The same with F(x0) already computed by Region(start, region).
  MapStatus Map(const JointSample& start, const FeasibleRegion& region, double a_q, double a_qd,
                MappedTarget& out) const;
  // The action that Map() sends to (q, qd); kOutOfRange unless (q, qd) is in F (to a few ulps).
  MapStatus Inverse(const JointSample& start, double q, double qd, double& a_q, double& a_qd) const;

  // x in S, with every constraint of S relaxed by `tolerance`: a fraction of the velocity,
  // acceleration and jerk limits, and of the position range for the positions.
  bool InSafeSet(const JointSample& x, double tolerance = 0.0) const;
  // The terminal accelerations that keep (q, qd, qdd) in S (tightened by the mapper's margin), for
  // (q, qd) in F; the constraints of S that do not involve qdd are F's.
  Interval SafeAccelerations(double q, double qd) const;

  // The braking law's trajectory from x (in S), sampled every period; true when it has come to
  // rest (|qd| and |qdd| below 1e-9 of their limits, then held at zero) within `out.size()`
  // samples. Writes every sample of `out`. Does not allocate.
  bool Brake(const JointSample& x, std::span<JointSample> out) const;
  // The braking law's jerk at the start of a horizon of braking from x.
  double BrakingJerk(const JointSample& x) const { return -(k_(0) * x.qd + k_(1) * x.qdd); }

  const robot::JointLimit& limits() const { return limits_; }
  int segments() const { return segments_; }
  double period() const { return period_; }
  double braking_pole() const { return rho_; }
  // The braking law's jerk gains: j = -(gain_velocity qd + gain_acceleration qdd).
  double gain_velocity() const { return k_(0); }
  double gain_acceleration() const { return k_(1); }
  // Stopping distance of the braking law from (qd, 0): the room S leaves to the position limits.
  double BrakingDistance(double qd) const;
  // Number of half-planes of S: on (qd, qdd), and on q + c . (qd, qdd).
  int velocity_acceleration_constraints() const { return static_cast<int>(va_.size()); }
  int position_constraints() const { return static_cast<int>(position_.vertices().size()); }

 private:
  struct SafeSet {
    std::vector<Eigen::Vector2d> va;        // p . (qd, qdd) <= 1
    std::vector<Eigen::Vector2d> position;  // qmin <= q + c . (qd, qdd) <= qmax
    Eigen::Vector2d k = Eigen::Vector2d::Zero();
    double volume = 0.0;
  };
  // S for the pole rho, from every `stride`-th braking sample of each horizon (1: all of them,
  // as S must be; more only to rank candidate poles quickly).
  SafeSet BuildSafeSet(double rho, int stride) const;
  // |qd| and |qdd| below 1e-9 of their limits.
  bool AtRest(const JointSample& x) const;

  robot::JointLimit limits_;
  int segments_;
  double period_;
  double horizon_;  // T h
  double half_;     // T h / 2, the length of each witness piece
  double rho_ = 0.0;
  Eigen::Vector2d k_ = Eigen::Vector2d::Zero();
  Eigen::Matrix2d witness_from_terminal_;  // G^-1: terminal (q, qd) offset to u = (j1, j2) / J
  std::vector<Eigen::Vector2d> va_;
  // The position coefficients c: q + c . (qd, qdd) over every braking sample is within the range
  // when q + max_c c . x <= position_max and q - max_c (-c) . x >= position_min.
  detail::SupportPolygon position_;
  // Unit-jerk responses of the two witness pieces at each sample k = 1..T: (q, qd, qdd).
  std::vector<Eigen::Vector3d> gain1_, gain2_;
};

}  // namespace ace::control
