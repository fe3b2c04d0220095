#include "ace/spin/cmax.hpp"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "ace/core/random.hpp"

namespace ace::spin {
namespace {

// A camera at the origin looking along +y at a ball 3 m away.
CmaxWindow BallAhead() {
  CmaxWindow window;
  window.camera_centre = Eigen::Vector3d::Zero();
  window.ball_centre = Eigen::Vector3d(0.0, 3.0, 0.0);
  return window;
}

TEST(Cmax, RaysMeetTheBallsFrontAndMissesAreCounted) {
  CmaxWindow window = BallAhead();
  window.rays = {Eigen::Vector3d::UnitY(),                       // through the centre
                 Eigen::Vector3d(0.0, 3.0, 0.019).normalized(),  // near the top limb
                 Eigen::Vector3d(0.0, 3.0, 0.05).normalized(),   // above the ball
                 -Eigen::Vector3d::UnitY()};                     // behind the camera
  window.times = {0.0, 0.0, 0.0, 0.0};
  const CmaxPoints points = CmaxEstimator().Prepare(window);
  ASSERT_EQ(points.surface.size(), 2u);
  EXPECT_EQ(points.off_ball, 2u);
  EXPECT_TRUE(points.surface[0].isApprox(-Eigen::Vector3d::UnitY(), 1e-12));  // faces the camera
  EXPECT_GT(points.surface[1].z(), 0.8);
  EXPECT_NEAR(points.surface[1].norm(), 1.0, 1e-12);
}

TEST(Cmax, TheBallsCentreMovesWithItsVelocity) {
  CmaxWindow window = BallAhead();
  window.t_ref = 1.0;
  window.ball_velocity = Eigen::Vector3d(2.0, 0.0, 0.0);
  // At t = 1.01 the ball is 2 cm to the right: the ray through its old centre meets its left limb.
  window.rays = {Eigen::Vector3d::UnitY()};
  window.times = {1.01};
  const CmaxPoints points = CmaxEstimator().Prepare(window);
  ASSERT_EQ(points.surface.size(), 1u);
  EXPECT_NEAR(points.surface[0].x(), -1.0, 1e-3);
  EXPECT_NEAR(points.dt[0], 0.01, 1e-12);
}

TEST(Cmax, EachRayMayStartFromItsOwnOrigin) {
  CmaxWindow window = BallAhead();
  // The camera moved 2 cm to the right between the two events: the same direction meets the
  // ball's centre line from the first origin, its left limb's neighbourhood from the second.
  window.rays = {Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitY()};
  window.times = {0.0, 0.0};
  window.origins = {Eigen::Vector3d::Zero(), Eigen::Vector3d(0.019, 0.0, 0.0)};
  window.camera_centre = Eigen::Vector3d(5.0, 0.0, 0.0);  // not used with origins
  const CmaxPoints points = CmaxEstimator().Prepare(window);
  ASSERT_EQ(points.surface.size(), 2u);
  EXPECT_TRUE(points.surface[0].isApprox(-Eigen::Vector3d::UnitY(), 1e-12));
  EXPECT_GT(points.surface[1].x(), 0.9);
  // Fewer origins than rays: the rays without one are not used.
  window.origins.pop_back();
  EXPECT_EQ(CmaxEstimator().Prepare(window).surface.size(), 1u);
}

TEST(Cmax, TheEventStrideLeavesEveryStageTwiceItsEvents) {
  const CmaxEstimator cmax;  // stages {0.8 rad, 1000}, {2 rad, 1500}, {3 rad, 2000}
  // 60 000 events over 10 ms at 100 rps (628 rad/s): the first stage spans 2 x 0.8 / 628 s, a
  // quarter of the window, 15 300 events; twice its 1000 is every 7th.
  const Eigen::Vector3d w = Eigen::Vector3d(0.0, 0.0, 200.0 * M_PI);
  EXPECT_EQ(cmax.EventStride(60000, 0.01, w), 7u);
  // Without a spin every stage spans the window: the last (2000 events) sets it, 60 000 / 4000.
  EXPECT_EQ(cmax.EventStride(60000, 0.01, Eigen::Vector3d::Zero()), 15u);
  EXPECT_EQ(cmax.EventStride(1500, 0.01, w), 1u);  // a small window: every event
  EXPECT_EQ(cmax.EventStride(60000, 0.0, w), 1u);
  EXPECT_EQ(cmax.EventStride(60000, 0.01, Eigen::Vector3d::Constant(std::nan(""))), 1u);
}

TEST(Cmax, TooFewEventsGiveNoEstimate) {
  CmaxWindow window = BallAhead();
  for (int i = 0; i < 50; ++i) {
    window.rays.push_back(Eigen::Vector3d(0.0003 * i, 3.0, 0.0).normalized());
    window.times.push_back(1e-4 * i);
  }
  const CmaxResult r = CmaxEstimator().Estimate(window, Eigen::Vector3d(0.0, 0.0, 300.0));
  EXPECT_EQ(r.status, CmaxStatus::kTooFewEvents);
  EXPECT_EQ(r.events_used, 50u);
  EXPECT_EQ(r.w, Eigen::Vector3d(0.0, 0.0, 300.0));  // the start, untouched
  EXPECT_STREQ(ToString(r.status), "too_few_events");
}

// A time-ordered window's stages are found by bisection, any other by a scan: both pick the
// same events (every n-th of those in the stage's part of the window).
TEST(Cmax, OrderedAndUnorderedWindowsSampleTheSameEvents) {
  CmaxConfig config;
  config.max_events = 70;
  config.min_events = 10;
  const CmaxEstimator cmax(config);
  CmaxWindow ordered = BallAhead();
  ordered.t_ref = 0.005;
  for (int i = 0; i < 1000; ++i) {
    ordered.rays.push_back(
        Eigen::Vector3d(0.00001 * (i % 37), 3.0, 0.00001 * (i % 23)).normalized());
    ordered.times.push_back(1e-5 * i);
  }
  CmaxWindow unordered = ordered;  // a NaN time at the end: scanned
  unordered.rays.push_back(Eigen::Vector3d::UnitY());
  unordered.times.push_back(std::numeric_limits<double>::quiet_NaN());
  for (const double half_length : {std::numeric_limits<double>::infinity(), 0.002, 1e-9}) {
    const CmaxPoints a = cmax.Prepare(ordered, half_length);
    const CmaxPoints b = cmax.Prepare(unordered, half_length);
    ASSERT_EQ(a.dt, b.dt) << half_length;
    EXPECT_EQ(a.off_ball + 1, b.off_ball);
    EXPECT_LE(a.dt.size(), 70u);
    for (const double dt : a.dt)
      EXPECT_LE(std::abs(dt), half_length);
  }
  EXPECT_EQ(cmax.Prepare(ordered, 0.002).dt.size(), 67u);  // 401 events within 2 ms: every 6th
}

TEST(Cmax, NonFiniteInputGivesNoEstimateAndNoCrash) {
  CmaxWindow window = BallAhead();
  for (int i = 0; i < 300; ++i) {
    window.rays.push_back(Eigen::Vector3d(0.00003 * i, 3.0, 0.0).normalized());
    window.times.push_back(std::numeric_limits<double>::quiet_NaN());
  }
  const CmaxEstimator cmax;
  CmaxResult r = cmax.Estimate(window, Eigen::Vector3d(0.0, 0.0, 300.0));
  EXPECT_EQ(r.status, CmaxStatus::kTooFewEvents);
  EXPECT_EQ(r.events_off_ball, 300u);
  for (double& t : window.times)
    t = 0.001;
  r = cmax.Estimate(window, Eigen::Vector3d(std::numeric_limits<double>::infinity(), 0.0, 0.0));
  EXPECT_EQ(r.status, CmaxStatus::kBadStart);
  r = cmax.Estimate(window, Eigen::Vector3d(1e200, 1e200, 0.0));  // its norm overflows
  EXPECT_EQ(r.status, CmaxStatus::kBadStart);
  // The objective of a non-finite spin, or of points not as Prepare makes them, is NaN (no vote
  // is cast at an undefined cell).
  const CmaxPoints points = cmax.Prepare(window);
  ASSERT_FALSE(points.surface.empty());
  EXPECT_TRUE(std::isnan(
      cmax.Objective(points, Eigen::Vector3d(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0))));
  EXPECT_TRUE(cmax.ObjectiveGradient(
                      points, Eigen::Vector3d(0.0, std::numeric_limits<double>::infinity(), 0.0))
                  .hasNaN());
  CmaxPoints zero = points;
  zero.surface[0].setZero();
  EXPECT_TRUE(std::isnan(cmax.Objective(zero, Eigen::Vector3d(0.0, 0.0, 300.0))));
  // Rays and times of different lengths: only the common part counts.
  window.times.resize(3);
  EXPECT_EQ(cmax.Estimate(window, Eigen::Vector3d(0.0, 0.0, 300.0)).status,
            CmaxStatus::kTooFewEvents);
  window.rays.clear();
  EXPECT_EQ(cmax.Estimate(window, Eigen::Vector3d(0.0, 0.0, 300.0)).status,
            CmaxStatus::kTooFewEvents);
}

TEST(Cmax, EventsAtTheReferenceTimeDoNotDependOnTheSpin) {
  CmaxWindow window = BallAhead();
  for (int i = 0; i < 400; ++i) {
    window.rays.push_back(Eigen::Vector3d(0.0001 * (i % 20), 3.0, 0.0001 * (i / 20)).normalized());
    window.times.push_back(0.0);
  }
  const CmaxEstimator cmax;
  const CmaxPoints points = cmax.Prepare(window);
  EXPECT_DOUBLE_EQ(cmax.Objective(points, Eigen::Vector3d::Zero()),
                   cmax.Objective(points, Eigen::Vector3d(100.0, -50.0, 900.0)));
}

// The analytic gradient (Rodrigues' derivative through the cube map's projection and the spline
// votes) against central differences of the objective, for events on all six faces, on both
// map sizes the stages use, at a fast, a vanishing and a slow spin.
TEST(Cmax, TheGradientMatchesCentralDifferences) {
  core::Rng rng(5);
  CmaxPoints points;
  for (int i = 0; i < 3000; ++i) {
    // A print of three great circles, so that the image has edges for the gradient to see.
    const double angle = rng.Uniform(0.0, 6.283185307179586);
    const int circle = i % 3;
    Eigen::Vector3d p(std::cos(angle), std::sin(angle), 0.05 * rng.Normal());
    if (circle == 1) p = Eigen::Vector3d(p.z(), p.x(), p.y());
    if (circle == 2) p = Eigen::Vector3d(p.y(), p.z(), p.x());
    points.surface.push_back(p.normalized());
    points.dt.push_back(rng.Uniform(-0.005, 0.005));
  }
  for (const int cells : {24, 48}) {
    CmaxConfig config;
    config.stages = {{CmaxConfig::kAllEvents, cells}};
    const CmaxEstimator cmax(config);
    for (const Eigen::Vector3d& w : {Eigen::Vector3d(300.0, -200.0, 500.0),
                                     Eigen::Vector3d(1e-7, 0.0, 0.0), Eigen::Vector3d(-40, 5, 2)}) {
      const Eigen::Vector3d g = cmax.ObjectiveGradient(points, w);
      Eigen::Vector3d numeric;
      const double h = 1e-4;
      for (int j = 0; j < 3; ++j) {
        Eigen::Vector3d plus = w, minus = w;
        plus[j] += h;
        minus[j] -= h;
        numeric[j] = (cmax.Objective(points, plus) - cmax.Objective(points, minus)) / (2.0 * h);
      }
      EXPECT_LT((g - numeric).norm(), 1e-3 * numeric.norm() + 1e-12)
          << cells << " cells, w " << w.transpose() << ": " << g.transpose() << " vs "
          << numeric.transpose();
    }
  }
}

TEST(Cmax, RefusesAnUnusableConfiguration) {
  CmaxConfig bad;
  bad.stages = {{CmaxConfig::kAllEvents, 1}};
  EXPECT_THROW(CmaxEstimator{bad}, std::invalid_argument);
  CmaxConfig no_stage;
  no_stage.stages.clear();
  EXPECT_THROW(CmaxEstimator{no_stage}, std::invalid_argument);
  CmaxConfig never_enough;  // every estimate would be too_few_events
  never_enough.min_events = never_enough.max_events + 1;
  EXPECT_THROW(CmaxEstimator{never_enough}, std::invalid_argument);
  CmaxConfig no_radius;
  no_radius.ball_radius = 0.0;
  EXPECT_THROW(CmaxEstimator{no_radius}, std::invalid_argument);
}

}  // namespace
}  // namespace ace::spin
