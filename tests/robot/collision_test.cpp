// Collision geometry: the primitive distances against brute-force sampling of both shapes,
// parallel and degenerate segments, and the robot model from config/robot/collision.yaml in
// known configurations (upright, racket in the table, arm folded onto itself, racket in the
// floor), its link poses against RobotKinematics, allocation-free queries and file errors.
#include "ace/robot/collision.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "ace/core/config.hpp"
#include "ace/robot/kinematics.hpp"
#include "allocation_counter.hpp"
#include "test_scale.hpp"

namespace ace::robot {
namespace {

using test::kSweepDivisor;

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::UnorderedElementsAre;

const std::filesystem::path kSourceDir(ACE_SOURCE_DIR);
const std::filesystem::path kUrdf = kSourceDir / "config/robot/ace.urdf";
const std::filesystem::path kGeometry = kSourceDir / "config/robot/collision.yaml";

Eigen::Vector3d RandomPoint(std::mt19937& rng, double extent) {
  std::uniform_real_distribution<double> u(-extent, extent);
  return {u(rng), u(rng), u(rng)};
}

Eigen::Matrix3d RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
}

Box RandomBox(std::mt19937& rng) {
  std::uniform_real_distribution<double> h(0.05, 0.5);
  return {RandomPoint(rng, 0.5), RandomRotation(rng), Eigen::Vector3d(h(rng), h(rng), h(rng))};
}

std::vector<Eigen::Vector3d> SegmentSamples(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                            int intervals) {
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i <= intervals; ++i)
    points.push_back(a + (b - a) * (static_cast<double>(i) / intervals));
  return points;
}

// A grid of `intervals` x `intervals` cells on each face of the box.
std::vector<Eigen::Vector3d> BoxSurfaceSamples(const Box& box, int intervals) {
  std::vector<Eigen::Vector3d> points;
  for (int axis = 0; axis < 3; ++axis) {
    for (const double side : {-1.0, 1.0}) {
      for (int i = 0; i <= intervals; ++i) {
        for (int j = 0; j <= intervals; ++j) {
          Eigen::Vector3d u;
          u[axis] = side;
          u[(axis + 1) % 3] = -1.0 + 2.0 * i / intervals;
          u[(axis + 2) % 3] = -1.0 + 2.0 * j / intervals;
          points.push_back(box.centre + box.rotation * u.cwiseProduct(box.half_extents));
        }
      }
    }
  }
  return points;
}

// Half the diagonal of a face grid cell: every surface point is that close to a sample.
double BoxSampleSpacing(const Box& box, int intervals) {
  return box.half_extents.norm() * 2.0 / intervals / 2.0 * std::sqrt(2.0);
}

// Strictly inside the box, or within `tolerance` of it for tolerance > 0.
bool Inside(const Box& box, const Eigen::Vector3d& p, double tolerance = 0.0) {
  const Eigen::Vector3d local = box.rotation.transpose() * (p - box.centre);
  const double excess = (local.cwiseAbs() - box.half_extents).maxCoeff();
  return tolerance > 0.0 ? excess <= tolerance : excess < 0.0;
}

// Point sets as flat coordinates and nearest distances in plain arithmetic, so that the Debug and
// sanitizer builds stay fast.
std::vector<double> Flatten(const std::vector<Eigen::Vector3d>& points) {
  std::vector<double> flat;
  for (const Eigen::Vector3d& v : points)
    flat.insert(flat.end(), {v.x(), v.y(), v.z()});
  return flat;
}

double NearestDistance(const Eigen::Vector3d& p, const std::vector<double>& flat) {
  const double x = p.x();
  const double y = p.y();
  const double z = p.z();
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < flat.size(); k += 3) {
    const double dx = flat[k] - x;
    const double dy = flat[k + 1] - y;
    const double dz = flat[k + 2] - z;
    best = std::min(best, dx * dx + dy * dy + dz * dz);
  }
  return std::sqrt(best);
}

double MinimumPairDistance(const std::vector<Eigen::Vector3d>& p,
                           const std::vector<Eigen::Vector3d>& q) {
  const std::vector<double> flat = Flatten(q);
  double best = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& v : p)
    best = std::min(best, NearestDistance(v, flat));
  return best;
}

double BruteSegmentSegment(const Capsule& a, const Capsule& b, int intervals) {
  return MinimumPairDistance(SegmentSamples(a.a, a.b, intervals),
                             SegmentSamples(b.a, b.b, intervals)) -
         a.radius - b.radius;
}

// Signed distance of each sampled segment point to the box (negative inside), minimised.
double BruteSegmentBox(const Capsule& a, const Box& b, int segment_intervals, int face_intervals) {
  const std::vector<double> surface = Flatten(BoxSurfaceSamples(b, face_intervals));
  double best = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& p : SegmentSamples(a.a, a.b, segment_intervals)) {
    const double nearest = NearestDistance(p, surface);
    best = std::min(best, Inside(b, p) ? -nearest : nearest);
  }
  return best - a.radius;
}

TEST(CollisionPrimitives, CapsuleCapsuleMatchesBruteForceSampling) {
  std::mt19937 rng(20260101);
  std::uniform_real_distribution<double> radius(0.0, 0.1);
  constexpr int kIntervals = 1000;
  for (int trial = 0; trial < 20; ++trial) {
    const Capsule a{RandomPoint(rng, 1.0), RandomPoint(rng, 1.0), radius(rng)};
    const Capsule b{RandomPoint(rng, 1.0), RandomPoint(rng, 1.0), radius(rng)};
    const ShapeDistance d = Distance(a, b);
    const double brute = BruteSegmentSegment(a, b, kIntervals);
    // Sampling only overestimates, by at most half a sample spacing on each segment.
    const double resolution = ((a.b - a.a).norm() + (b.b - b.a).norm()) / (2.0 * kIntervals);
    EXPECT_LE(d.distance, brute + 1e-12) << "trial " << trial;
    EXPECT_GE(d.distance, brute - resolution - 1e-12) << "trial " << trial;
    EXPECT_NEAR((d.point_a - d.point_b).norm(), std::abs(d.distance), 1e-12);
  }
}

TEST(CollisionPrimitives, CapsuleBoxMatchesBruteForceSamplingOutsideAndInside) {
  std::mt19937 rng(20260102);
  std::uniform_real_distribution<double> radius(0.0, 0.1);
  constexpr int kSegmentIntervals = 200;
  constexpr int kFaceIntervals = 40;
  int inside = 0;
  for (int trial = 0; trial < 24; ++trial) {
    const Box box = RandomBox(rng);
    const Capsule capsule{RandomPoint(rng, 1.0), RandomPoint(rng, 1.0), radius(rng)};
    const ShapeDistance d = Distance(capsule, box);
    const double brute = BruteSegmentBox(capsule, box, kSegmentIntervals, kFaceIntervals);
    const double resolution = (capsule.b - capsule.a).norm() / (2.0 * kSegmentIntervals) +
                              BoxSampleSpacing(box, kFaceIntervals);
    EXPECT_NEAR(d.distance, brute, resolution) << "trial " << trial;
    EXPECT_NEAR((d.point_a - d.point_b).norm(), std::abs(d.distance), 1e-12) << "trial " << trial;
    if (d.distance + capsule.radius < 0.0) ++inside;
  }
  EXPECT_GE(inside, 3);  // the seed produces segments entering the box, so both branches run
}

TEST(CollisionPrimitives, BoxBoxMatchesBruteForceSamplingWhenSeparated) {
  std::mt19937 rng(20260103);
  constexpr int kFaceIntervals = 20;
  int separated = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const Box a = RandomBox(rng);
    Box b = RandomBox(rng);
    b.centre += Eigen::Vector3d(0.6, 0.2, -0.1);
    const ShapeDistance d = Distance(a, b);
    const std::vector<Eigen::Vector3d> sa = BoxSurfaceSamples(a, kFaceIntervals);
    const std::vector<Eigen::Vector3d> sb = BoxSurfaceSamples(b, kFaceIntervals);
    bool overlap = false;
    for (const Eigen::Vector3d& p : sa)
      overlap = overlap || Inside(b, p);
    for (const Eigen::Vector3d& q : sb)
      overlap = overlap || Inside(a, q);
    const double brute = MinimumPairDistance(sa, sb);
    if (overlap) {
      EXPECT_LE(d.distance, 0.0) << "trial " << trial;
      continue;
    }
    ++separated;
    const double resolution =
        BoxSampleSpacing(a, kFaceIntervals) + BoxSampleSpacing(b, kFaceIntervals);
    EXPECT_LE(d.distance, brute + 1e-12) << "trial " << trial;
    EXPECT_GE(d.distance, brute - resolution) << "trial " << trial;
    EXPECT_NEAR((d.point_a - d.point_b).norm(), d.distance, 1e-12);
  }
  EXPECT_GE(separated, 4);
}

// GJK (Distance) against the exact edge method on separated pairs: random poses, the same
// rotation (parallel faces and edges, GJK's degenerate simplices), axis-aligned boxes stacked
// face to face, and boxes a micrometre apart; overlapping pairs go to the edge method itself.
TEST(CollisionPrimitives, BoxBoxByGjkMatchesTheEdgeMethod) {
  std::mt19937 rng(20261213);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int separated = 0;
  int overlapping = 0;
  const int trials = 20000 / kSweepDivisor;
  for (int trial = 0; trial < trials; ++trial) {
    Box a = RandomBox(rng);
    Box b = RandomBox(rng);
    switch (trial % 4) {
      case 1:  // parallel
        b.rotation = a.rotation;
        break;
      case 2:  // axis-aligned, b shifted along one axis until its face is `gap` from a's
      {
        a.rotation = b.rotation = Eigen::Matrix3d::Identity();
        const int axis = trial % 3;
        const double gap = 1e-6 + 0.1 * u(rng);
        b.centre = a.centre;
        b.centre[axis] += a.half_extents[axis] + b.half_extents[axis] + gap;
        b.centre[(axis + 1) % 3] += 0.2 * (u(rng) - 0.5);
        break;
      }
      case 3:  // a random direction, b moved until it is about a micrometre away
      {
        const Eigen::Vector3d direction = RandomPoint(rng, 1.0).normalized();
        b.centre = a.centre + 2.0 * direction;
        const double d = BoxDistanceByEdges(a, b).distance;
        b.centre -= (d - 1e-6) * direction;  // distance(t) is 1-Lipschitz in the shift
        break;
      }
      default:
        b.centre += Eigen::Vector3d(0.6, 0.2, -0.1);
    }
    const ShapeDistance exact = BoxDistanceByEdges(a, b);
    const ShapeDistance d = Distance(a, b);
    if (exact.distance <= 0.0) {
      ++overlapping;
      EXPECT_EQ(d.distance, exact.distance) << trial;
      continue;
    }
    ++separated;
    ASSERT_LE(d.distance, exact.distance + 1e-15) << trial;
    ASSERT_GE(d.distance, exact.distance * (1.0 - 1e-10) - 1e-15) << trial;
    // The nearest points lie in their boxes, as far apart as the distance.
    EXPECT_TRUE(Inside(a, d.point_a, 1e-12)) << trial;
    EXPECT_TRUE(Inside(b, d.point_b, 1e-12)) << trial;
    EXPECT_NEAR((d.point_a - d.point_b).norm(), exact.distance, 1e-10 * exact.distance + 1e-15);
  }
  EXPECT_GT(separated, trials * 3 / 4);
  EXPECT_GT(overlapping, trials / 200);
}

TEST(CollisionPrimitives, BoxInsideBoxIsNegative) {
  const Box outer{Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), Eigen::Vector3d(1, 1, 1)};
  const Box inner{Eigen::Vector3d(0.1, 0, 0), Eigen::Matrix3d::Identity(),
                  Eigen::Vector3d(0.2, 0.2, 0.2)};
  // The inner box spans x in [-0.1, 0.3], y and z in [-0.2, 0.2]. Its deepest edge points are
  // 0.8 below the outer surface (e.g. (-0.1, 0, 0.2): 0.8 to the z = 1 face).
  EXPECT_NEAR(Distance(inner, outer).distance, -0.8, 1e-12);
  EXPECT_NEAR(Distance(outer, inner).distance, -0.8, 1e-12);
}

TEST(CollisionPrimitives, ParallelSegments) {
  const Capsule a{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0), 0.05};
  // Side by side, overlapping in x.
  const Capsule b{Eigen::Vector3d(0.5, 0.3, 0), Eigen::Vector3d(1.5, 0.3, 0), 0.05};
  EXPECT_NEAR(Distance(a, b).distance, 0.2, 1e-15);
  // Antiparallel, side by side.
  const Capsule c{Eigen::Vector3d(0.8, 0, 0.4), Eigen::Vector3d(-0.2, 0, 0.4), 0.0};
  EXPECT_NEAR(Distance(a, c).distance, 0.35, 1e-15);
  // Parallel, beyond the end: end to end.
  const Capsule d{Eigen::Vector3d(2, 0.1, 0), Eigen::Vector3d(3, 0.1, 0), 0.0};
  const ShapeDistance ad = Distance(a, d);
  EXPECT_NEAR(ad.distance, std::sqrt(1.0 + 0.01) - 0.05, 1e-15);
  EXPECT_NEAR((ad.point_b - Eigen::Vector3d(2, 0.1, 0)).norm(), 0.0, 1e-15);
  // Collinear and overlapping: the segments intersect, the distance is minus both radii.
  const Capsule e{Eigen::Vector3d(0.5, 0, 0), Eigen::Vector3d(2, 0, 0), 0.1};
  EXPECT_NEAR(Distance(a, e).distance, -0.15, 1e-15);
  // Nearly parallel (1e-9 rad): no cancellation blow-up.
  const Capsule f{Eigen::Vector3d(0, 0.2, 0), Eigen::Vector3d(1, 0.2 + 1e-9, 0), 0.0};
  EXPECT_NEAR(Distance(a, f).distance, 0.15, 1e-9);
}

TEST(CollisionPrimitives, DegenerateSegmentsArePointsAndSpheres) {
  const Capsule sphere{Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, 1), 0.1};
  const Capsule other{Eigen::Vector3d(3, 4, 1), Eigen::Vector3d(3, 4, 1), 0.2};
  EXPECT_NEAR(Distance(sphere, other).distance, 5.0 - 0.3, 1e-15);
  const Capsule segment{Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(1, 0, 0), 0.0};
  EXPECT_NEAR(Distance(sphere, segment).distance, 0.9, 1e-15);
  EXPECT_NEAR(Distance(segment, sphere).distance, 0.9, 1e-15);
  // Coincident points: zero centre distance still gives finite witnesses.
  const ShapeDistance same = Distance(sphere, sphere);
  EXPECT_NEAR(same.distance, -0.2, 1e-15);
  EXPECT_TRUE(same.point_a.allFinite() && same.point_b.allFinite());
  // A point against a box, outside along a face normal and inside.
  const Box box{Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), Eigen::Vector3d(1, 2, 3)};
  EXPECT_NEAR(
      Distance(Capsule{Eigen::Vector3d(0, 0, 4), Eigen::Vector3d(0, 0, 4), 0.5}, box).distance, 0.5,
      1e-15);
  EXPECT_NEAR(
      Distance(Capsule{Eigen::Vector3d(0.5, 0, 0), Eigen::Vector3d(0.5, 0, 0), 0.1}, box).distance,
      -0.6, 1e-15);
}

TEST(CollisionPrimitives, HalfSpaceDistancesAreExact) {
  const HalfSpace floor{Eigen::Vector3d::UnitZ(), -0.76};
  const Capsule capsule{Eigen::Vector3d(0, 0, -0.5), Eigen::Vector3d(1, 0, -0.7), 0.1};
  const ShapeDistance d = Distance(capsule, floor);
  EXPECT_NEAR(d.distance, -0.7 + 0.76 - 0.1, 1e-15);
  EXPECT_NEAR(d.point_a.z(), -0.8, 1e-15);
  EXPECT_NEAR(d.point_b.z(), -0.76, 1e-15);
  const Box box{
      Eigen::Vector3d(0, 0, -0.7),
      Eigen::AngleAxisd(std::numbers::pi / 4, Eigen::Vector3d::UnitX()).toRotationMatrix(),
      Eigen::Vector3d(0.1, 0.1, 0.1)};
  EXPECT_NEAR(Distance(box, floor).distance, -0.7 + 0.76 - 0.1 * std::sqrt(2.0), 1e-15);
}

class CollisionModelTest : public ::testing::Test {
 protected:
  CollisionModelTest() : model_(kUrdf, kGeometry), q_(JointVector::Zero(8)) {}
  CollisionModel model_;
  JointVector q_;
};

TEST_F(CollisionModelTest, LinkPosesEndInTheRacketPoseOfRobotKinematics) {
  const RobotKinematics kinematics(kUrdf);
  ASSERT_EQ(model_.joint_count(), kinematics.joint_count());
  EXPECT_EQ(model_.link_names().back(), "racket");
  std::mt19937 rng(7);
  std::vector<Eigen::Isometry3d> poses;
  for (int trial = 0; trial < 20; ++trial) {
    JointVector q(8);
    for (std::size_t i = 0; i < 8; ++i) {
      const ModelJointLimit& limit = kinematics.model_limits()[i];
      q[static_cast<Eigen::Index>(i)] =
          std::uniform_real_distribution<double>(limit.lower, limit.upper)(rng);
    }
    model_.LinkPoses(q, poses);
    EXPECT_TRUE(poses.back().isApprox(kinematics.RacketPose(q), 1e-12)) << "trial " << trial;
  }
}

TEST_F(CollisionModelTest, PosedShapesFollowTheLinksAndLeaveTheEnvironment) {
  // The racket's blade box is centred on the racket frame's origin: posed, its centre is the
  // racket's position; the table and the net stay where the file puts them.
  std::vector<CollisionModel::PosedShape> shapes;
  std::vector<Eigen::Isometry3d> poses;
  for (const double shoulder : {0.0, 0.7}) {
    JointVector q = q_;
    q[2] = shoulder;
    model_.PosedShapes(q, shapes);
    model_.LinkPoses(q, poses);
    int blades = 0, tables = 0, floors = 0;
    for (const CollisionModel::PosedShape& s : shapes) {
      if (s.body == "racket" && s.shape->name == "blade") {
        ++blades;
        EXPECT_LT((s.shape->box.centre - poses.back().translation()).norm(), 1e-12);
        EXPECT_TRUE(s.shape->box.rotation.isApprox(poses.back().linear(), 1e-12));
      }
      if (s.body == "table") {
        ++tables;
        EXPECT_NEAR(s.shape->box.centre.z(), -0.0125, 1e-15);
      }
      floors += s.body == "floor";
    }
    EXPECT_EQ(blades, 1);
    EXPECT_EQ(tables, 1);
    EXPECT_EQ(floors, 1);
  }
}

TEST_F(CollisionModelTest, UprightArmIsCollisionFree) {
  const CollisionDistance d = model_.MinimumDistance(q_);
  // At q = 0 the closest pair is the racket handle's end over the wrist_1 capsule: 0.08 m of
  // wrist_2 and flange between them, minus radii 0.045 + 0.015.
  EXPECT_NEAR(d.distance, 0.02, 1e-12) << d.body_a << "/" << d.body_b;
  EXPECT_FALSE(model_.InCollision(q_));
  EXPECT_TRUE(model_.InCollision(q_, 0.05));
}

TEST_F(CollisionModelTest, RacketDrivenIntoTheTableTopIsPenetration) {
  // rail_x forward, the arm reaching over the table with the racket pointing down: the blade's
  // lower edge at z = -0.05, x = -0.97 (arm geometry in docs/collision.md).
  q_ << 0.0, 0.78, 0.0, 0.5, 1.3, std::numbers::pi - 1.8, 0.0, 0.0;
  const CollisionDistance d = model_.MinimumDistance(q_);
  EXPECT_LT(d.distance, 0.0);
  EXPECT_EQ(d.body_a, "racket");
  EXPECT_EQ(d.shape_a, "blade");
  EXPECT_EQ(d.body_b, "table");
  EXPECT_TRUE(model_.InCollision(q_));
}

TEST_F(CollisionModelTest, ArmFoldedOntoItselfIsSelfCollision) {
  // Elbow folded back (2.5 rad) and the wrist turned towards the upper arm: the racket passes
  // through the upper arm's capsule.
  q_ << 0.0, 0.0, 0.0, 0.0, 2.5, 3.0 * std::numbers::pi / 2.0 - 2.5, 0.0, 0.0;
  const CollisionDistance d = model_.MinimumDistance(q_);
  EXPECT_LT(d.distance, 0.0);
  EXPECT_THAT((std::vector<std::string>{std::string(d.body_a), std::string(d.body_b)}),
              UnorderedElementsAre("upper_arm_link", "racket"));
  EXPECT_TRUE(model_.InCollision(q_));
}

TEST_F(CollisionModelTest, RacketBelowTheFloorIsPenetrationByItsDepth) {
  // Upper arm horizontal, forearm and wrist straight down: the racket face centre at z = -0.84
  // and the blade's lowest corner 0.08 m further down the handle axis, 0.16 m below the floor.
  q_ << 0.0, 0.0, 0.0, std::numbers::pi / 2.0, std::numbers::pi / 2.0, 0.0, 0.0, 0.0;
  const CollisionDistance d = model_.MinimumDistance(q_);
  EXPECT_NEAR(d.distance, -0.16, 1e-12);
  EXPECT_EQ(d.body_a, "racket");
  EXPECT_EQ(d.shape_a, "blade");
  EXPECT_EQ(d.body_b, "floor");
  EXPECT_NEAR(d.point_b.z(), -0.76, 1e-12);
}

TEST_F(CollisionModelTest, QueriesDoNotAllocate) {
  model_.MinimumDistance(q_);
  const std::uint64_t before = test::AllocationCount();
  double sum = 0.0;
  for (int i = 0; i < 10; ++i) {
    q_[3] = 0.1 * i;
    sum += model_.MinimumDistance(q_).distance;
    sum += model_.InCollision(q_, 0.01) ? 1.0 : 0.0;
  }
  EXPECT_EQ(test::AllocationCount(), before);
  EXPECT_TRUE(std::isfinite(sum));
}

// The URDF's joint ranges, in joint order.
void UrdfJointRanges(std::vector<double>& lower, std::vector<double>& upper) {
  const RobotKinematics kinematics(kUrdf);
  for (const ModelJointLimit& limit : kinematics.model_limits()) {
    lower.push_back(limit.lower);
    upper.push_back(limit.upper);
  }
}

// What the controller's collision check relies on: a joint moved by dq changes each separated
// pair's distance by at most r_pj |dq|; the rails do not change self distances.
TEST_F(CollisionModelTest, PairLeverArmsBoundHowFastEachDistanceChanges) {
  std::vector<double> lower, upper;
  UrdfJointRanges(lower, upper);
  const std::size_t pairs = model_.pair_count();
  const std::vector<double> arms = model_.PairLeverArms(lower, upper);
  ASSERT_EQ(arms.size(), pairs * 8);
  std::vector<double> before(pairs), after(pairs);
  std::mt19937 rng(8);
  int checked = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    JointVector q(8);
    for (std::size_t i = 0; i < 8; ++i) {
      q[static_cast<Eigen::Index>(i)] =
          std::uniform_real_distribution<double>(lower[i], upper[i])(rng);
    }
    const auto j = static_cast<std::size_t>(trial % 8);
    const double dq = std::uniform_real_distribution<double>(-0.05, 0.05)(rng);
    JointVector moved = q;
    const auto ji = static_cast<Eigen::Index>(j);
    moved[ji] = std::clamp(q[ji] + dq, lower[j], upper[j]);
    model_.PairDistances(q, before);
    model_.PairDistances(moved, after);
    for (std::size_t p = 0; p < pairs; ++p) {
      if (before[p] <= 0.0 || after[p] <= 0.0) continue;
      ASSERT_LE(std::abs(after[p] - before[p]),
                arms[p * 8 + j] * std::abs(moved[ji] - q[ji]) + 1e-12)
          << "trial " << trial << " pair " << p << " joint " << j;
      ++checked;
    }
  }
  EXPECT_GT(checked, 50000);
  // Some pairs are moved by every joint (the racket against the floor), some self pairs by the
  // wrist joints only.
  int wrist_only = 0;
  for (std::size_t p = 0; p < pairs; ++p) {
    if (arms[p * 8 + 0] == 0.0 && arms[p * 8 + 2] == 0.0 && arms[p * 8 + 7] > 0.0) ++wrist_only;
  }
  EXPECT_GT(wrist_only, 0);
}

// The lever arms at a configuration bound the change of every distance over moves of all joints
// at once, small and large (up to 1 rad or m per joint); they never exceed the range-wide arms,
// and are well below them on average (what the path check gains).
TEST_F(CollisionModelTest, PairLeverArmsAtLastQueryBoundMovesOfEveryJoint) {
  std::vector<double> lower, upper;
  UrdfJointRanges(lower, upper);
  const std::size_t pairs = model_.pair_count();
  const std::vector<double> arms = model_.PairLeverArms(lower, upper);
  std::vector<double> before(pairs), after(pairs), local(8);
  std::mt19937 rng(9);
  int checked = 0;
  double local_sum = 0.0;
  double global_sum = 0.0;
  const int trials = 2000 / kSweepDivisor;
  for (int trial = 0; trial < trials; ++trial) {
    JointVector q(8);
    JointVector moved(8);
    const double reach = trial % 3 == 0 ? 0.02 : trial % 3 == 1 ? 0.2 : 1.0;
    for (std::size_t i = 0; i < 8; ++i) {
      const auto ii = static_cast<Eigen::Index>(i);
      q[ii] = std::uniform_real_distribution<double>(lower[i], upper[i])(rng);
      moved[ii] = std::clamp(q[ii] + std::uniform_real_distribution<double>(-reach, reach)(rng),
                             lower[i], upper[i]);
    }
    model_.PairDistances(q, before);
    std::vector<std::vector<double>> at(pairs);
    for (std::size_t p = 0; p < pairs; ++p) {
      model_.PairLeverArmsAtLastQuery(p, local);
      at[p] = local;
    }
    model_.PairDistances(moved, after);
    for (std::size_t p = 0; p < pairs; ++p) {
      double bound = 0.0;
      for (std::size_t j = 0; j < 8; ++j) {
        const double r = arms[p * 8 + j];
        const double a = at[p][j];
        ASSERT_LE(a, r + 1e-12) << "pair " << p << " joint " << j;
        if (r == 0.0) {
          ASSERT_EQ(a, 0.0);
        }
        local_sum += a;
        global_sum += r;
        bound +=
            a * std::abs(moved[static_cast<Eigen::Index>(j)] - q[static_cast<Eigen::Index>(j)]);
      }
      if (before[p] <= 0.0 || after[p] <= 0.0) continue;
      ASSERT_LE(std::abs(after[p] - before[p]), bound + 1e-12)
          << "trial " << trial << " pair " << p;
      ++checked;
    }
  }
  EXPECT_GT(checked, trials * 25);
  EXPECT_LT(local_sum, 0.8 * global_sum);
}

TEST_F(CollisionModelTest, WrongJointCountIsInvalidArgument) {
  EXPECT_THROW(model_.MinimumDistance(JointVector::Zero(7)), std::invalid_argument);
}

TEST(CollisionModelFiles, UnknownLinkIsConfigErrorNamingFileAndKey) {
  const std::filesystem::path path =
      std::filesystem::path(::testing::TempDir()) / "collision_unknown_link.yaml";
  std::ofstream(path) << "collision:\n  self_collision_skip: 2\n  robot:\n    elbow_link:\n"
                         "      x: {type: capsule, a: [0, 0, 0], b: [0, 0, 1], radius: 0.1}\n"
                         "  environment:\n"
                         "    table: {type: box, centre: [0, 0, 0], rpy: [0, 0, 0], "
                         "half_extents: [1, 1, 1]}\n"
                         "    net: {type: box, centre: [0, 0, 0], rpy: [0, 0, 0], "
                         "half_extents: [1, 1, 1]}\n    floor_z: -0.76\n";
  try {
    CollisionModel model(kUrdf, path);
    ADD_FAILURE() << "expected a core::ConfigError";
  } catch (const core::ConfigError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr(path.string()), HasSubstr("collision.robot.elbow_link"),
                                HasSubstr("no link")));
  }
}

TEST(CollisionModelFiles, BadShapeTypeIsConfigError) {
  const std::filesystem::path path =
      std::filesystem::path(::testing::TempDir()) / "collision_bad_type.yaml";
  std::ofstream(path) << "collision:\n  self_collision_skip: 2\n  robot:\n    racket:\n"
                         "      x: {type: sphere, a: [0, 0, 0], b: [0, 0, 1], radius: 0.1}\n"
                         "  environment: {floor_z: -0.76}\n";
  try {
    CollisionModel model(kUrdf, path);
    ADD_FAILURE() << "expected a core::ConfigError";
  } catch (const core::ConfigError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("collision.robot.racket.x.type"), HasSubstr("capsule")));
  }
}

TEST(CollisionModelFiles, MissingGeometryFileIsConfigErrorNamingIt) {
  EXPECT_THROW(CollisionModel(kUrdf, "/nonexistent/collision.yaml"), core::ConfigError);
}

}  // namespace
}  // namespace ace::robot
