// Collision geometry of the robot and its surroundings (issue 3, deliverable 1): capsules and
// boxes on the links and the racket, the table top, the net and the floor, with closest-distance
// functions between the primitives and a model that answers "how close is the robot, in
// configuration q, to itself and to the environment". The simulator ends an episode when a
// commanded trajectory collides (issue 3, deliverable 4); the controller can keep a margin.
//
// Distances are signed: positive is the gap between the shapes, negative a penetration. Accuracy
// per function is stated below and in docs/collision.md.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "ace/robot/kinematics.hpp"

namespace ace::robot {

// The points within `radius` of the segment a-b (a == b is a sphere).
struct Capsule {
  Eigen::Vector3d a = Eigen::Vector3d::Zero();  // [m]
  Eigen::Vector3d b = Eigen::Vector3d::Zero();  // [m]
  double radius = 0.0;                          // [m], >= 0
};

// An oriented box: the columns of `rotation` are its axes, `half_extents` along them.
struct Box {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();        // [m]
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // orthonormal
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();  // [m], >= 0
};

// The solid side {x : normal . x >= offset}; the floor is normal (0, 0, 1), offset -0.76.
struct HalfSpace {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit
  double offset = 0.0;                                // [m]
};

// Signed distance of two shapes and a witness point on each. Separated: the closest points of
// the two surfaces, |point_a - point_b| = distance. Penetrating: point_a is the deepest point of
// shape a inside shape b and point_b the point of b's surface it would have to move to, so
// |point_a - point_b| = -distance.
struct ShapeDistance {
  double distance = 0.0;  // [m]
  Eigen::Vector3d point_a = Eigen::Vector3d::Zero();
  Eigen::Vector3d point_b = Eigen::Vector3d::Zero();
};

// Closest points of the segments p0-p1 and q0-q1 as parameters s, t in [0, 1]; parallel and
// zero-length segments included (Ericson, Real-Time Collision Detection, 5.1.9).
struct SegmentParameters {
  double s = 0.0;
  double t = 0.0;
};
SegmentParameters ClosestSegmentParameters(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                           const Eigen::Vector3d& q0, const Eigen::Vector3d& q1);

// Segment distance minus the radii. Exact when separated; when penetrating, the negative value is
// exact (r_a + r_b - segment distance) unless the segments themselves intersect, where it is
// -(r_a + r_b), a lower bound of the penetration depth.
ShapeDistance Distance(const Capsule& a, const Capsule& b);
// Exact when separated: the squared point-box distance along the segment is a convex piecewise
// quadratic, minimised exactly on each piece between the slab crossings. When the segment enters
// the box the value is -(depth of the segment's deepest point below the box surface) - radius,
// also exact for that measure; it is a lower bound of the capsule's penetration depth.
ShapeDistance Distance(const Capsule& a, const Box& b);
// Separated boxes by GJK on their Minkowski difference: the value is a lower bound of the
// distance, within a relative 1e-10 of it (the nearest points' distance is the matching upper
// bound). Touching or overlapping boxes, and any case GJK does not settle, by
// BoxDistanceByEdges.
ShapeDistance Distance(const Box& a, const Box& b);
// Exact when separated (the closest pair of two boxes always lies on an edge of one of them, so
// the minimum over the 24 edge-box distances is the box distance). When overlapping the value is
// <= 0: the negated depth of the deepest edge point, a lower bound of the penetration depth.
// Distance's fallback and, in the tests, its reference (about 14 times slower).
ShapeDistance BoxDistanceByEdges(const Box& a, const Box& b);
// Exact, penetration included.
ShapeDistance Distance(const Capsule& a, const HalfSpace& b);
ShapeDistance Distance(const Box& a, const HalfSpace& b);

// One primitive of a body, in the body's frame (a link's frame for the robot, the world for the
// environment).
struct CollisionShape {
  enum class Kind { kCapsule, kBox, kHalfSpace };
  std::string name;
  Kind kind = Kind::kCapsule;
  Capsule capsule;
  Box box;
  HalfSpace half_space;
};

// The closest pair found by a query. Names point into the model and stay valid as long as it.
struct CollisionDistance {
  double distance = 0.0;     // [m], signed as ShapeDistance
  std::string_view body_a;   // a robot link (URDF name, "racket" for the racket)
  std::string_view shape_a;  // its shape, as named in the geometry file
  std::string_view body_b;   // a robot link, or "table", "net", "floor"
  std::string_view shape_b;
  Eigen::Vector3d point_a = Eigen::Vector3d::Zero();  // world [m]
  Eigen::Vector3d point_b = Eigen::Vector3d::Zero();  // world [m]
};

// The robot's links with their shapes from a geometry file (config/robot/collision.yaml, format
// in docs/collision.md), posed by forward kinematics of the URDF, and the environment from the
// same file. Pairs checked: every robot shape against every environment shape, and robot shapes
// of links more than `self_collision_skip` joints apart in the chain (neighbours touch by
// design at their joints).
//
// Construction reads both files and allocates everything; queries do not allocate. Not
// thread-safe (the posed shapes are a shared work buffer): use one instance per thread. A joint
// vector of the wrong size is a wiring error: std::invalid_argument.
class CollisionModel {
 public:
  // Throws core::ConfigError naming the file: an unreadable or invalid URDF, a chain that is
  // not a single path from the root to `racket` through fixed, revolute and prismatic joints,
  // and in the geometry file a missing or malformed value, an unknown key or a link the URDF
  // does not have.
  CollisionModel(const std::filesystem::path& urdf_path,
                 const std::filesystem::path& geometry_path);

  std::size_t joint_count() const { return joint_count_; }
  // Number of (shape, shape) pairs a query evaluates.
  std::size_t pair_count() const { return pairs_.size(); }

  // World pose of every link of the chain for `q`, in chain order from the URDF's root; the
  // last is the racket. Written into `out`, which is resized only if its size is wrong.
  void LinkPoses(const JointVector& q, std::vector<Eigen::Isometry3d>& out) const;
  const std::vector<std::string>& link_names() const { return link_names_; }

  // For each checked pair p and movable joint j (row-major, pair_count() x joint_count()), a
  // bound r_pj on how fast the pair's distance changes per unit of that joint's motion, over
  // every configuration with the joints in [lower, upper] (joint order), so that
  // |d_p(q + dq) - d_p(q)| <= sum_j r_pj |dq_j| for separated pairs. Only the joints between a
  // self pair's two links move one relative to the other (the rails move both alike); for a
  // robot-environment pair, every joint before the robot shape's link. r_pj is 1 for a
  // prismatic joint, and for a revolute one the largest distance from its axis' origin to a
  // point of the moved shape, by the triangle inequality along the chain (prismatic joints
  // between at their largest extension).
  std::vector<double> PairLeverArms(std::span<const double> lower,
                                    std::span<const double> upper) const;
  // The same rates for pair `pair` at the configuration q of the last query alone, into `out`
  // (joint_count() values): for a revolute joint that moves the pair, a_j, the largest distance
  // from its axis to a point of the moved shape there (exact, at most its PairLeverArms value);
  // 1 for a prismatic one; 0 for the others. They bound every configuration near q, not only
  // q: |d_p(q + dq) - d_p(q)| <= sum_j a_j |dq_j|, since q + dq is reached by moving the joints
  // one at a time from the base on, and each move carries the later axes rigidly with the shape,
  // so that when joint j moves every point is still at its distance from axis j at q (the arc
  // it travels is at most a_j |dq_j|). Does not allocate.
  void PairLeverArmsAtLastQuery(std::size_t pair, std::span<double> out) const;
  // Every checked pair's distance (signed, as MinimumDistance), in pair order, into `out`
  // (pair_count() values).
  void PairDistances(const JointVector& q, std::span<double> out) const;
  // The same for the pairs p with evaluate[p] != 0 only; the others' entries are left as they
  // are (forward kinematics is done once either way).
  void PairDistances(const JointVector& q, std::span<const std::uint8_t> evaluate,
                     std::span<double> out) const;

  // Every shape in the world frame, the robot's posed at q and the environment's as they are,
  // with its body's name ("racket" for the racket, "table", "net", "floor"), into `out`
  // (cleared; its capacity is reused). The shapes point into the model and stay valid until the
  // next query. Counts as a query (PairLeverArmsAtLastQuery then refers to q).
  struct PosedShape {
    std::string_view body;
    const CollisionShape* shape = nullptr;
  };
  void PosedShapes(const JointVector& q, std::vector<PosedShape>& out) const;

  // The closest pair over all checked pairs.
  CollisionDistance MinimumDistance(const JointVector& q) const;
  // True if some checked pair is closer than `margin` [m] (0: touching or penetrating). Stops
  // at the first such pair.
  bool InCollision(const JointVector& q, double margin = 0.0) const;

 private:
  struct Joint {
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  // child frame in parent's at q = 0
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();           // unit, child frame
    enum class Type { kFixed, kRevolute, kPrismatic } type = Type::kFixed;
    std::size_t q_index = 0;  // for movable joints
  };
  struct PlacedShape {
    std::size_t body = 0;  // index into body_names_
    std::size_t link = 0;  // chain index of its link; environment shapes: none
    bool on_robot = false;
    CollisionShape local;  // in the link frame (robot) or world (environment)
    CollisionShape world;  // posed by the last query
  };
  struct Pair {
    std::size_t a = 0;  // index into shapes_, always a robot shape
    std::size_t b = 0;
    std::size_t moved = 0;        // the shape (a or b) that moves relative to the other ...
    std::size_t first_joint = 0;  // ... by the chain joints from this one to its link
  };

  void PoseShapes(const JointVector& q) const;
  ShapeDistance PairDistance(const Pair& pair) const;
  // The largest distance from the child frame of chain joint i to a point of `shape` (on a link
  // after it), over the configurations within the ranges.
  double Reach(std::size_t i, const PlacedShape& shape, std::span<const double> lower,
               std::span<const double> upper) const;

  std::size_t joint_count_ = 0;
  std::vector<std::string> link_names_;
  std::vector<Joint> joints_;  // joints_[i] moves link i + 1 relative to link i
  std::vector<std::string> body_names_;
  mutable std::vector<Eigen::Isometry3d> link_poses_;
  mutable std::vector<PlacedShape> shapes_;
  std::vector<Pair> pairs_;
};

}  // namespace ace::robot
