// Rig coverage: the ball-radius bound against the exact outline of a sphere, what a camera sees,
// and the counting over a volume.
#include "ace/perception/rig_coverage.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "ace/core/random.hpp"

namespace ace::perception {
namespace {

// A 1440 x 1080 camera without distortion at `centre` looking at `target`.
CameraModel Camera(const Eigen::Vector3d& centre, const Eigen::Vector3d& target,
                   double focal = 1800.0) {
  CameraCalibration c;
  c.width = 1440;
  c.height = 1080;
  c.camera_matrix << focal, 0.0, 719.5, 0.0, focal, 539.5, 0.0, 0.0, 1.0;
  c.rotation = LookAtRotation(centre, target);
  c.translation = -c.rotation * centre;
  return CameraModel(c);
}

TEST(RigCoverage, TheVolumeOverTheTable) {
  const CoverageVolume v = CoverageVolume::OverTheTable(0.1);
  EXPECT_DOUBLE_EQ(v.lower.x(), -2.87);
  EXPECT_DOUBLE_EQ(v.upper.x(), 2.87);
  EXPECT_DOUBLE_EQ(v.lower.y(), -0.7625);
  EXPECT_DOUBLE_EQ(v.lower.z(), 0.0);  // the table's surface
  EXPECT_DOUBLE_EQ(v.upper.z(), 1.0);
  EXPECT_EQ(v.Counts(), Eigen::Vector3i(58, 16, 11));  // 5.74, 1.525, 1 m at 0.1 m, ends in
}

// The sphere's exact outline: the projections of the circle where the tangent cone from the
// optical centre touches it. Its nearest point to the centre's pixel is no nearer than the bound.
TEST(RigCoverage, TheRadiusBoundIsInsideTheSpheresOutline) {
  const CameraModel camera = Camera({-5.0, 3.0, 2.5}, {0.0, 0.0, 1.0});
  core::Rng rng(3);
  const double r = 0.02;
  int off_axis = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Vector3d p(rng.Uniform(-3.0, 3.0), rng.Uniform(-1.0, 1.0), rng.Uniform(0.7, 1.8));
    const auto centre_pixel = camera.Project(p);
    if (!centre_pixel || !camera.InImage(*centre_pixel)) continue;
    const double d = (p - camera.centre()).norm();
    const Eigen::Vector3d w = (p - camera.centre()) / d;
    const Eigen::Vector3d u = w.unitOrthogonal();
    const Eigen::Vector3d v = w.cross(u);
    const Eigen::Vector3d q = camera.centre() + w * (d - r * r / d);
    const double rho = r * std::sqrt(1.0 - r * r / (d * d));
    double nearest = 1e300;
    double farthest = 0.0;
    for (int k = 0; k < 720; ++k) {
      const double phi = 2.0 * M_PI * k / 720.0;
      const auto outline = camera.Project(q + rho * (std::cos(phi) * u + std::sin(phi) * v));
      const double distance = (*outline - *centre_pixel).norm();
      nearest = std::min(nearest, distance);
      farthest = std::max(farthest, distance);
    }
    const double bound = BallRadiusLowerBound(camera, p, r);
    EXPECT_LE(bound, nearest) << trial;
    // And not far below it: off the axis the outline grows by up to about 1 / cos of the angle
    // off it (27 degrees at this lens's corners).
    EXPECT_GT(bound, 0.85 * nearest) << trial;
    off_axis += farthest > 1.01 * nearest;
  }
  EXPECT_GT(off_axis, 50);  // the test saw elliptical outlines, not only circles
}

TEST(RigCoverage, ACameraSeesABallInFrontWithinItsImageAndLargeEnough) {
  const CameraModel camera = Camera({-6.0, 0.0, 1.5}, {0.0, 0.0, 1.2});
  const CoverageRequirement need;  // 5 px at 20 mm: within f r / 5 = 7.2 m
  EXPECT_TRUE(Sees(camera, {0.0, 0.0, 1.2}, need));
  EXPECT_FALSE(Sees(camera, {-7.0, 0.0, 1.5}, need));  // behind
  EXPECT_FALSE(Sees(camera, {2.0, 0.0, 1.2}, need));   // 8 m away: under 5 px
  EXPECT_TRUE(Sees(camera, {1.0, 0.0, 1.2}, need));    // 7 m
  EXPECT_FALSE(Sees(camera, {0.0, 3.0, 1.2}, need));   // off the image's side
  // The ball must fit: a centre just inside the image's edge is not enough.
  const CameraCalibration& c = camera.calibration();
  const Eigen::Vector3d ray_to_edge = camera.Ray(
      {c.width - 0.5 - 0.5 * BallRadiusLowerBound(camera, {0.0, 0.0, 1.2}, 0.02), 539.5});
  EXPECT_FALSE(Sees(camera, camera.centre() + 6.0 * ray_to_edge, need));
}

TEST(RigCoverage, CountsThePointsSeenByEnoughCameras) {
  // Three cameras around a small volume see all of it; a fourth view is never there.
  const std::vector<CameraModel> cameras = {Camera({-4.0, 0.0, 2.0}, {0.0, 0.0, 1.0}),
                                            Camera({0.0, -4.0, 2.0}, {0.0, 0.0, 1.0}),
                                            Camera({4.0, 0.5, 2.0}, {0.0, 0.0, 1.0})};
  CoverageVolume volume;
  volume.lower = {-0.3, -0.3, 0.8};
  volume.upper = {0.3, 0.3, 1.2};
  volume.spacing = 0.1;
  CoverageRequirement need;
  const CoverageReport three = Coverage(cameras, volume, need);
  EXPECT_EQ(three.points, 7 * 7 * 5);
  EXPECT_EQ(three.covered, three.points);
  EXPECT_EQ(three.fewest, 3);
  EXPECT_EQ(three.by_views, (std::vector<int>{0, 0, 0, three.points}));
  need.views = 4;
  const CoverageReport four = Coverage(cameras, volume, need);
  EXPECT_EQ(four.covered, 0);
  EXPECT_EQ(four.fewest, 3);
  // Two cameras: nothing is covered by three, and the fewest is 2.
  need.views = 3;
  const CoverageReport two = Coverage(std::span(cameras).first(2), volume, need);
  EXPECT_EQ(two.covered, 0);
  EXPECT_EQ(two.fewest, 2);
  EXPECT_DOUBLE_EQ(two.Fraction(), 0.0);
  EXPECT_DOUBLE_EQ(three.Fraction(), 1.0);
}

}  // namespace
}  // namespace ace::perception
