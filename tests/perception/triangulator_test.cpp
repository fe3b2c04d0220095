// Triangulation on the default rig: exact pixels give the point, noisy pixels give errors that
// the reported covariance describes, wrong detections are voted out, and what cannot be
// triangulated is refused with its reason.
#include "ace/perception/triangulator.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Cholesky>

#include "ace/core/random.hpp"
#include "default_rig.hpp"

namespace ace::perception {
namespace {

Eigen::Vector3d RandomPointInTheVolume(core::Rng& rng) {
  return {rng.Uniform(-2.8, 2.8), rng.Uniform(-0.75, 0.75), rng.Uniform(0.04, 0.94)};
}

// The views of the cameras that see p on their image, with pixel noise of `sigma`.
std::vector<TriangulationView> ViewsOf(const std::vector<CameraModel>& rig,
                                       const Eigen::Vector3d& p, double sigma, core::Rng& rng) {
  std::vector<TriangulationView> views;
  for (const CameraModel& camera : rig) {
    const auto pixel = camera.Project(p);
    if (!pixel || !camera.InImage(*pixel)) continue;
    TriangulationView view;
    view.camera = &camera;
    view.pixel = *pixel + Eigen::Vector2d(rng.Normal(0.0, sigma), rng.Normal(0.0, sigma));
    view.sigma = sigma > 0.0 ? sigma : 0.5;
    views.push_back(view);
  }
  return views;
}

TEST(Triangulator, ExactPixelsGiveThePointThroughDistortion) {
  std::vector<CameraModel> rig;
  for (const CameraModel& camera : test::DefaultRig())
    rig.push_back(test::WithDistortion(camera));
  core::Rng rng(1);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d p = RandomPointInTheVolume(rng);
    const std::vector<TriangulationView> views = ViewsOf(rig, p, 0.0, rng);
    TriangulatedPoint point;
    ASSERT_EQ(Triangulate(views, TriangulatorSettings{}, point), TriangulationStatus::kOk);
    EXPECT_LT((point.p - p).norm(), 1e-9) << trial;
    EXPECT_EQ(point.inlier_count, static_cast<int>(views.size()));
    EXPECT_LT(point.rms, 1e-6);
  }
}

TEST(Triangulator, TheCovarianceDescribesTheErrorsOfNoisyPixels) {
  // Pixel noise of 0.5 px: the squared Mahalanobis distance of the error under the reported
  // covariance averages 3 (chi-square with 3 degrees of freedom) if the covariance is right;
  // over 2000 trials its mean is within 3 +- 0.2 (the mean's standard error is 0.055).
  const std::vector<CameraModel> rig = test::DefaultRig();
  core::Rng rng(4);
  double mahalanobis = 0.0;
  double squared_error = 0.0;
  constexpr int kTrials = 2000;
  for (int trial = 0; trial < kTrials; ++trial) {
    const Eigen::Vector3d p = RandomPointInTheVolume(rng);
    const std::vector<TriangulationView> views = ViewsOf(rig, p, 0.5, rng);
    TriangulatedPoint point;
    ASSERT_EQ(Triangulate(views, TriangulatorSettings{}, point), TriangulationStatus::kOk);
    const Eigen::Vector3d e = point.p - p;
    mahalanobis += e.dot(point.covariance.ldlt().solve(e));
    squared_error += e.squaredNorm();
  }
  EXPECT_NEAR(mahalanobis / kTrials, 3.0, 0.2);
  const double rms = std::sqrt(squared_error / kTrials);
  EXPECT_LT(rms, 2e-3);  // (measured 1.04 mm with these cameras at 0.5 px)
  EXPECT_GT(rms, 1e-5);
}

TEST(Triangulator, WrongDetectionsAreVotedOut) {
  const std::vector<CameraModel> rig = test::DefaultRig();
  core::Rng rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d p = RandomPointInTheVolume(rng);
    std::vector<TriangulationView> views = ViewsOf(rig, p, 0.3, rng);
    ASSERT_GE(views.size(), 5u);
    // Two views see something else: 20 to 200 px away from the ball's pixel.
    for (int k = 0; k < 2; ++k) {
      const double angle = rng.Uniform(0.0, 2.0 * M_PI);
      views[2 * k + 1].pixel +=
          rng.Uniform(20.0, 200.0) * Eigen::Vector2d(std::cos(angle), std::sin(angle));
    }
    TriangulatedPoint point;
    ASSERT_EQ(Triangulate(views, TriangulatorSettings{}, point), TriangulationStatus::kOk);
    EXPECT_EQ(point.inlier_count, static_cast<int>(views.size()) - 2) << trial;
    EXPECT_FALSE(point.inliers & 0b1010u);
    EXPECT_GT(point.errors[1], 10.0);
    EXPECT_LT((point.p - p).norm(), 5e-3) << trial;
  }
}

TEST(Triangulator, WhatCannotBeTriangulatedIsRefusedWithItsReason) {
  const std::vector<CameraModel> rig = test::DefaultRig();
  core::Rng rng(9);
  const Eigen::Vector3d p(0.3, 0.1, 0.45);
  std::vector<TriangulationView> views = ViewsOf(rig, p, 0.0, rng);
  ASSERT_GE(views.size(), 4u);
  TriangulatedPoint point;
  point.p = Eigen::Vector3d(7.0, 7.0, 7.0);
  EXPECT_EQ(Triangulate({}, TriangulatorSettings{}, point), TriangulationStatus::kTooFewViews);
  EXPECT_EQ(Triangulate(std::span(views).first(1), TriangulatorSettings{}, point),
            TriangulationStatus::kTooFewViews);
  // One camera twice: parallel rays.
  const std::vector<TriangulationView> same = {views[0], views[0]};
  EXPECT_EQ(Triangulate(same, TriangulatorSettings{}, point), TriangulationStatus::kDegenerate);
  // A degenerate pair among views that disagree: no consensus, not degenerate.
  const std::vector<TriangulationView> mixed = {
      views[0], views[0], {views[1].camera, views[1].pixel + Eigen::Vector2d(80.0, 0.0), 0.5}};
  EXPECT_EQ(Triangulate(mixed, TriangulatorSettings{}, point), TriangulationStatus::kNoConsensus);
  // Every view somewhere else: no two agree.
  std::vector<TriangulationView> scattered = views;
  for (std::size_t i = 0; i < scattered.size(); ++i)
    scattered[i].pixel += Eigen::Vector2d(40.0, -25.0) * static_cast<double>(i + 1);
  EXPECT_EQ(Triangulate(scattered, TriangulatorSettings{}, point),
            TriangulationStatus::kNoConsensus);
  EXPECT_EQ(point.p, Eigen::Vector3d(7.0, 7.0, 7.0));  // untouched
  // Two views are enough.
  EXPECT_EQ(Triangulate(std::span(views).first(2), TriangulatorSettings{}, point),
            TriangulationStatus::kOk);
  EXPECT_LT((point.p - p).norm(), 1e-9);
  EXPECT_STREQ(ToString(TriangulationStatus::kNoConsensus), "no consensus");
}

}  // namespace
}  // namespace ace::perception
