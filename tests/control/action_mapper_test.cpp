// The feasible-action mapper on the default robot's joint limits: the safe set is invariant under
// the braking law and inside the maximal invariant set, every vertex of the feasible region is
// reached by the QP, the map is centre to centre and boundary to boundary with an exact inverse,
// and mapped actions keep the joint feasible step after step.
#include "ace/control/action_mapper.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "ace/core/config.hpp"
#include "ace/core/random.hpp"
#include "allocation_counter.hpp"
#include "control_test_support.hpp"

namespace ace::test {
namespace {

using control::FeasibleRegion;
using control::JerkTrajectoryPlanner;
using control::JointActionMapper;
using control::JointSample;
using control::MappedTarget;
using control::MapStatus;
using control::QpExit;

constexpr int kSegments = 32;
constexpr double kPeriod = 0.001;

const std::vector<JointActionMapper>& Mappers() {
  static const std::vector<JointActionMapper> mappers = [] {
    std::vector<JointActionMapper> m;
    for (const auto& joint : DefaultLimits().joints)
      m.emplace_back(joint, kSegments, kPeriod);
    return m;
  }();
  return mappers;
}

// True when every sample is inside the limits, up to round-off.
bool WithinLimits(const robot::JointLimit& l, const JointSample& s, double previous_qdd,
                  double period) {
  const double tol = 1e-9;
  return s.q >= l.position_min - tol && s.q <= l.position_max + tol &&
         std::abs(s.qd) <= l.velocity * (1 + tol) &&
         std::abs(s.qdd) <= l.acceleration * (1 + tol) &&
         std::abs(s.qdd - previous_qdd) <= l.jerk * period * (1 + 1e-7);
}

TEST(ActionMapper, SafeSetSizesForTheDefaultLimits) {
  for (const auto& mapper : Mappers()) {
    const robot::JointLimit& l = mapper.limits();
    SCOPED_TRACE(l.name);
    EXPECT_GT(mapper.braking_pole(), 0.0);
    EXPECT_LT(mapper.braking_pole(), 1.0);
    // The whole speed range at zero acceleration, with room to brake from it.
    EXPECT_TRUE(mapper.InSafeSet({0.5 * (l.position_min + l.position_max), l.velocity, 0.0}));
    EXPECT_LT(mapper.BrakingDistance(l.velocity), 0.5 * (l.position_max - l.position_min));
    EXPECT_GT(mapper.velocity_acceleration_constraints(), 3);
    EXPECT_GT(mapper.position_constraints(), 2);
    // The price of the linear braking law: the room it needs from full speed against the
    // time-optimal S-curve's (docs/control.md tabulates these lines).
    const double optimal = control::JointConstraintSet(l).StoppingDistance(l.velocity);
    EXPECT_GT(mapper.BrakingDistance(l.velocity), optimal);
    EXPECT_LT(mapper.BrakingDistance(l.velocity), 1.7 * optimal);
    std::printf(
        "%s rho %.2f k (%.4g, %.4g) |S_va| %d |S_q| %d braking distance at V %.4f, "
        "time-optimal %.4f\n",
        l.name.c_str(), mapper.braking_pole(), mapper.gain_velocity(), mapper.gain_acceleration(),
        mapper.velocity_acceleration_constraints(), mapper.position_constraints(),
        mapper.BrakingDistance(l.velocity), optimal);
  }
}

// One braking horizon from a state of S leads into S, and the braking is within the limits until
// rest: S is control-invariant. Its states are in the maximal set (zero acceleration there).
TEST(ActionMapper, SafeSetIsInvariantUnderTheBrakingLaw) {
  core::Rng rng(11);
  for (const auto& mapper : Mappers()) {
    const robot::JointLimit& l = mapper.limits();
    SCOPED_TRACE(l.name);
    const control::JointConstraintSet maximal(l);
    std::vector<JointSample> braking(2000);  // rest comes within 1.2 s for every joint
    for (int n = 0; n < 400; ++n) {
      const JointSample x = RandomSafeState(mapper, rng, n % 2 == 0);
      ASSERT_TRUE(mapper.Brake(x, braking));
      double previous = x.qdd;
      for (std::size_t i = 0; i < braking.size(); ++i) {
        ASSERT_TRUE(WithinLimits(l, braking[i], previous, kPeriod)) << n << " sample " << i;
        previous = braking[i].qdd;
        if ((i + 1) % kSegments == 0) {
          ASSERT_TRUE(mapper.InSafeSet(braking[i], 1e-9)) << n;
        }
      }
      EXPECT_EQ(braking.back().qd, 0.0);
    }
    // Zero-acceleration states of S are in the maximal set.
    for (int n = 0; n < 1000; ++n) {
      JointSample x = RandomSafeState(mapper, rng, true);
      x.qdd = 0.0;
      if (mapper.InSafeSet(x)) {
        EXPECT_TRUE(maximal.Contains(x.q, x.qd, 1e-12));
      }
    }
  }
}

// Every vertex of F(x0) is the image of a point on the box's boundary, and the QP to it, with
// its safe terminal accelerations, is feasible.
TEST(ActionMapper, EveryVertexOfTheRegionIsReachable) {
  core::Rng rng(12);
  JerkTrajectoryPlanner planner(kSegments, kPeriod);
  std::vector<JointSample> out(kSegments);
  for (const auto& mapper : Mappers()) {
    SCOPED_TRACE(mapper.limits().name);
    for (int n = 0; n < 30; ++n) {
      const JointSample x = RandomSafeState(mapper, rng, n % 2 == 0);
      FeasibleRegion region;
      mapper.Region(x, region);
      ASSERT_FALSE(region.empty()) << n;
      for (int v = 0; v < region.size; ++v) {
        const Eigen::Vector2d& p = region.vertices[static_cast<std::size_t>(v)];
        // The vertex as an action on the boundary of the box, mapped back.
        double a_q = 0.0;
        double a_qd = 0.0;
        ASSERT_EQ(mapper.Inverse(x, p.x(), p.y(), a_q, a_qd), MapStatus::kOk);
        EXPECT_TRUE(std::abs(a_q) > 1.0 - 1e-9 || std::abs(a_qd) > 1.0 - 1e-9) << a_q << a_qd;
        MappedTarget t;
        ASSERT_EQ(mapper.Map(x, region, a_q, a_qd, t), MapStatus::kOk);
        EXPECT_NEAR(t.q, p.x(), 1e-12);
        EXPECT_NEAR(t.qd, p.y(), 1e-12);
        EXPECT_EQ(planner.Plan(x, t.q, t.qd, t.qdd, mapper.limits(), out, false), QpExit::kOptimal)
            << n << " vertex " << v;
      }
    }
  }
}

// The braking law's own horizon is always in F from a state of S, on S's boundary too, where
// the cutting planes alone (short of S's curved boundary) could cut it off: F is never empty.
TEST(ActionMapper, TheBrakingHorizonIsAlwaysInTheRegion) {
  core::Rng rng(16);
  std::vector<JointSample> braking(kSegments);
  for (const auto& mapper : Mappers()) {
    SCOPED_TRACE(mapper.limits().name);
    for (int n = 0; n < 300; ++n) {
      const JointSample x = RandomSafeState(mapper, rng, true);
      mapper.Brake(x, braking);
      double a_q = 0.0;
      double a_qd = 0.0;
      ASSERT_EQ(mapper.Inverse(x, braking.back().q, braking.back().qd, a_q, a_qd), MapStatus::kOk)
          << n;
    }
  }
}

TEST(ActionMapper, CentreToCentreBoundaryToBoundaryAndExactInverse) {
  core::Rng rng(13);
  for (const auto& mapper : Mappers()) {
    SCOPED_TRACE(mapper.limits().name);
    for (int n = 0; n < 200; ++n) {
      const JointSample x = RandomSafeState(mapper, rng, n % 2 == 0);
      FeasibleRegion region;
      mapper.Region(x, region);
      ASSERT_FALSE(region.empty());
      MappedTarget centre;
      ASSERT_EQ(mapper.Map(x, 0.0, 0.0, centre), MapStatus::kOk);
      EXPECT_DOUBLE_EQ(centre.qd, 0.5 * (region.velocity.lo + region.velocity.hi));
      const control::Interval slice = region.Slice(centre.qd);
      EXPECT_NEAR(centre.q, 0.5 * (slice.lo + slice.hi), 1e-15 + 1e-15 * std::abs(centre.q));
      // a_qd = +-1: the extreme velocities; a_q = +-1: the ends of the slice.
      MappedTarget edge;
      ASSERT_EQ(mapper.Map(x, 0.3, 1.0, edge), MapStatus::kOk);
      EXPECT_EQ(edge.qd, region.velocity.hi);
      ASSERT_EQ(mapper.Map(x, -1.0, 0.2, edge), MapStatus::kOk);
      EXPECT_EQ(edge.q, region.Slice(edge.qd).lo);
      ASSERT_EQ(mapper.Map(x, 1.0, -0.7, edge), MapStatus::kOk);
      EXPECT_EQ(edge.q, region.Slice(edge.qd).hi);
      // The inverse.
      const double a_q = rng.Uniform(-1.0, 1.0);
      const double a_qd = rng.Uniform(-1.0, 1.0);
      MappedTarget target;
      ASSERT_EQ(mapper.Map(x, a_q, a_qd, target), MapStatus::kOk);
      double back_q = 0.0;
      double back_qd = 0.0;
      ASSERT_EQ(mapper.Inverse(x, target.q, target.qd, back_q, back_qd), MapStatus::kOk);
      EXPECT_NEAR(back_q, a_q, 1e-9);
      EXPECT_NEAR(back_qd, a_qd, 1e-9);
    }
  }
}

TEST(ActionMapper, SupportPolygonIsTheMaximumOverItsVertices) {
  core::Rng rng(14);
  for (int n = 0; n < 200; ++n) {
    // The hull of random points, in the counter-clockwise order the mapper builds.
    std::vector<Eigen::Vector2d> points;
    const int count = 3 + static_cast<int>(rng.Uniform() * 40);
    for (int i = 0; i < count; ++i) {
      const double angle = rng.Uniform(0.0, 6.283185307179586);
      points.emplace_back(std::cos(angle), 0.01 * std::sin(angle));  // long and thin
    }
    std::sort(points.begin(), points.end(), [](const auto& a, const auto& b) {
      return std::atan2(a.y(), a.x()) < std::atan2(b.y(), b.x());
    });
    const control::detail::SupportPolygon polygon(points);
    for (int k = 0; k < 50; ++k) {
      const Eigen::Vector2d w(rng.Normal(), rng.Normal());
      double expected = -1e300;
      for (const auto& p : points)
        expected = std::max(expected, p.dot(w));
      EXPECT_DOUBLE_EQ(polygon.Max(w), expected);
    }
  }
}

// The terminal accelerations SafeAccelerations gives are exactly S's slice at (q, qd).
TEST(ActionMapper, SafeAccelerationsAreTheSafeSetsSlice) {
  core::Rng rng(15);
  for (const auto& mapper : Mappers()) {
    const double A = mapper.limits().acceleration;
    SCOPED_TRACE(mapper.limits().name);
    for (int n = 0; n < 300; ++n) {
      const JointSample x = RandomSafeState(mapper, rng, n % 2 == 0);
      MappedTarget t;
      ASSERT_EQ(mapper.Map(x, rng.Uniform(-1.0, 1.0), rng.Uniform(-1.0, 1.0), t), MapStatus::kOk);
      const control::Interval qdd = mapper.SafeAccelerations(t.q, t.qd);
      ASSERT_FALSE(qdd.empty());
      // S as the mapper tightens it for targets (by 1e-7 of each limit).
      for (const double a : {qdd.lo, 0.5 * (qdd.lo + qdd.hi), qdd.hi}) {
        EXPECT_TRUE(mapper.InSafeSet({t.q, t.qd, a}, -1e-7 + 1e-11)) << n;
      }
      if (qdd.lo > -A + 1e-6 * A) {
        EXPECT_FALSE(mapper.InSafeSet({t.q, t.qd, qdd.lo - 1e-6 * A}, -1e-7)) << n;
      }
      if (qdd.hi < A - 1e-6 * A) {
        EXPECT_FALSE(mapper.InSafeSet({t.q, t.qd, qdd.hi + 1e-6 * A}, -1e-7)) << n;
      }
    }
  }
}

TEST(ActionMapper, RefusesActionsOutsideTheBoxAndStatesOutsideTheSafeSet) {
  const JointActionMapper& mapper = Mappers()[0];
  const robot::JointLimit& l = mapper.limits();
  MappedTarget target;
  const JointSample rest{0.0, 0.0, 0.0};
  EXPECT_EQ(mapper.Map(rest, 1.5, 0.0, target), MapStatus::kOutOfRange);
  EXPECT_EQ(mapper.Map(rest, 0.0, std::nan(""), target), MapStatus::kOutOfRange);
  // Full speed towards the end of the rail, 1 cm before it: no braking can help.
  const JointSample doomed{l.position_max - 0.01, l.velocity, 0.0};
  EXPECT_FALSE(mapper.InSafeSet(doomed));
  EXPECT_EQ(mapper.Map(doomed, 0.0, 0.0, target), MapStatus::kEmptyRegion);
  double a_q = 0.0;
  double a_qd = 0.0;
  EXPECT_EQ(mapper.Inverse(rest, 0.0, 10.0 * l.velocity, a_q, a_qd), MapStatus::kOutOfRange);
}

TEST(ActionMapper, RegionAndMapDoNotAllocate) {
  const JointActionMapper& mapper = Mappers()[2];
  const JointSample x{0.3, 1.0, 5.0};
  MappedTarget target;
  FeasibleRegion region;
  const std::uint64_t before = AllocationCount();
  mapper.Region(x, region);
  const MapStatus status = mapper.Map(x, region, 0.2, -0.4, target);
  EXPECT_EQ(AllocationCount(), before);
  EXPECT_EQ(status, MapStatus::kOk);
}

}  // namespace
}  // namespace ace::test
