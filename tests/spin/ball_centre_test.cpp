#include "ace/spin/ball_centre.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "ace/core/random.hpp"

namespace ace::spin {
namespace {

constexpr double kRadius = 0.02;

// A camera at the origin, the ball 3 m ahead along +y; rays to `count` points of the ball's
// visible face spread over its image (as a print sweeping the ball leaves them), and
// `outliers` rays well off the ball (noise).
CmaxWindow Window(const Eigen::Vector3d& truth, int count, int outliers, std::uint64_t seed) {
  core::Rng rng(seed);
  CmaxWindow window;
  window.camera_centre = Eigen::Vector3d::Zero();
  for (int i = 0; i < count; ++i) {
    // A point of the disc the ball's image makes, up to its limb.
    const double r = kRadius * std::sqrt(rng.Uniform());
    const double a = rng.Uniform(0.0, 2.0 * M_PI);
    const Eigen::Vector3d p = truth + Eigen::Vector3d(r * std::cos(a), 0.0, r * std::sin(a));
    window.rays.push_back(p.normalized());
    window.times.push_back(0.0);
  }
  for (int i = 0; i < outliers; ++i) {
    const Eigen::Vector3d p = truth + Eigen::Vector3d(rng.Uniform(-0.1, 0.1), 0.0, 0.03);
    window.rays.push_back(p.normalized());
    window.times.push_back(0.0);
  }
  return window;
}

const Eigen::Matrix3d kTrackerCovariance = Eigen::Matrix3d::Identity() * 1e-6;  // 1 mm
constexpr double kFocalPx = 9000.0;

TEST(BallCentre, ATrackerCentreOffAcrossTheSightMovesOntoTheEvents) {
  const Eigen::Vector3d truth(0.0, 3.0, 0.0);
  CmaxWindow window = Window(truth, 3000, 0, 1);
  window.ball_centre = truth + Eigen::Vector3d(0.0015, 0.001, -0.001);  // 1.5 and 1 mm across
  const BallCentreResult r = RefineBallCentre(window, kRadius, kTrackerCovariance, kFocalPx);
  EXPECT_GT(r.outside, 100u);
  EXPECT_EQ(r.used, 3000u);
  // Across the sight (x, z) within a fifth of a millimetre of the truth; the distance along it
  // as the tracker had it.
  EXPECT_LT(std::hypot(r.centre.x() - truth.x(), r.centre.z() - truth.z()), 2e-4);
  EXPECT_NEAR((r.centre - window.camera_centre).dot(window.ball_centre.normalized()),
              window.ball_centre.norm(), 1e-6);
}

TEST(BallCentre, ACentreTheEventsAgreeWithStaysAndNoiseFarOffDoesNotPull) {
  const Eigen::Vector3d truth(0.0, 3.0, 0.0);
  CmaxWindow window = Window(truth, 3000, 300, 2);
  window.ball_centre = truth;
  const BallCentreResult r = RefineBallCentre(window, kRadius, kTrackerCovariance, kFocalPx);
  EXPECT_EQ(r.outside, 0u);  // the noise lies over 3 mm beyond the limb
  EXPECT_LT((r.centre - truth).norm(), 1e-9);
}

TEST(BallCentre, AMovingCameraAndAMovingBallAreFollowed) {
  // Over +-5 ms the ball moves at 2 m/s and the camera (a GCS's virtual centre as its mirrors
  // turn) by +-2.5 mm: each ray starts where the camera was at its time.
  const Eigen::Vector3d truth(0.0, 3.0, 0.0);
  const Eigen::Vector3d v(2.0, 0.0, 0.0);
  core::Rng rng(3);
  CmaxWindow window;
  window.ball_velocity = v;
  for (int k = 0; k < 2000; ++k) {
    const double dt = rng.Uniform(-0.005, 0.005);
    const double r = kRadius * std::sqrt(rng.Uniform());
    const double a = rng.Uniform(0.0, 2.0 * M_PI);
    const Eigen::Vector3d origin(0.0, 0.0, 0.5 * dt);
    const Eigen::Vector3d p =
        truth + v * dt + Eigen::Vector3d(r * std::cos(a), 0.0, r * std::sin(a));
    window.origins.push_back(origin);
    window.rays.push_back((p - origin).normalized());
    window.times.push_back(dt);
  }
  window.ball_centre = truth + Eigen::Vector3d(-0.0012, 0.0, 0.0008);
  const BallCentreResult r = RefineBallCentre(window, kRadius, kTrackerCovariance, kFocalPx);
  EXPECT_GT(r.outside, 50u);
  EXPECT_LT(std::hypot(r.centre.x() - truth.x(), r.centre.z() - truth.z()), 3e-4);
}

TEST(BallCentre, UnusableInputLeavesTheTrackersCentre) {
  const Eigen::Vector3d truth(0.0, 3.0, 0.0);
  CmaxWindow window = Window(truth, 100, 0, 4);
  window.ball_centre = truth + Eigen::Vector3d(0.002, 0.0, 0.0);
  // A covariance that says nothing across the sight.
  Eigen::Matrix3d flat = Eigen::Matrix3d::Zero();
  EXPECT_EQ(RefineBallCentre(window, kRadius, flat, kFocalPx).centre, window.ball_centre);
  CmaxWindow empty;
  empty.ball_centre = truth;
  EXPECT_EQ(RefineBallCentre(empty, kRadius, kTrackerCovariance, kFocalPx).centre, truth);
  window.rays[0] = Eigen::Vector3d::Constant(std::nan(""));  // skipped, not a crash
  EXPECT_TRUE(RefineBallCentre(window, kRadius, kTrackerCovariance, kFocalPx).centre.allFinite());
}

}  // namespace
}  // namespace ace::spin
