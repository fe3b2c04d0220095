// The ball's expected outline against the exact one, the shape check of digitised shapes, and the
// choice of the ball among blobs.
#include "ace/perception/ball_candidates.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "ace/core/random.hpp"
#include "default_rig.hpp"

namespace ace::perception {
namespace {

// The area of the sphere's exact image: the polygon of the projected tangent circle.
double ExactOutlineArea(const CameraModel& camera, const Eigen::Vector3d& p, double r) {
  const Eigen::Vector3d centre = camera.centre();
  const double d = (p - centre).norm();
  const Eigen::Vector3d w = (p - centre) / d;
  const Eigen::Vector3d u = w.unitOrthogonal();
  const Eigen::Vector3d v = w.cross(u);
  const Eigen::Vector3d q = centre + w * (d - r * r / d);
  const double rho = r * std::sqrt(1.0 - r * r / (d * d));
  constexpr int kPoints = 2000;
  std::vector<Eigen::Vector2d> polygon;
  for (int k = 0; k < kPoints; ++k) {
    const double phi = 2.0 * M_PI * k / kPoints;
    polygon.push_back(*camera.Project(q + rho * (std::cos(phi) * u + std::sin(phi) * v)));
  }
  double twice_area = 0.0;
  for (int k = 0; k < kPoints; ++k) {
    const Eigen::Vector2d& a = polygon[k];
    const Eigen::Vector2d& b = polygon[(k + 1) % kPoints];
    twice_area += a.x() * b.y() - a.y() * b.x();
  }
  return 0.5 * std::abs(twice_area);
}

TEST(BallOutline, MatchesTheExactOutlinesAreaWithAndWithoutDistortion) {
  const std::vector<CameraModel> rig = test::DefaultRig();
  core::Rng rng(2);
  double worst_plain = 0.0;
  double worst_distorted = 0.0;
  double most_elongated = 1.0;
  for (int trial = 0; trial < 400; ++trial) {
    const CameraModel& plain = rig[trial % rig.size()];
    const CameraModel distorted = test::WithDistortion(plain);
    const Eigen::Vector3d p(rng.Uniform(-2.9, 2.9), rng.Uniform(-0.8, 0.8),
                            rng.Uniform(0.02, 1.04));
    const auto pixel = plain.Project(p);
    if (!pixel || !plain.InImage(*pixel)) continue;
    for (const CameraModel* camera : {&plain, &distorted}) {
      const auto outline = ProjectBallOutline(*camera, p, 0.02);
      ASSERT_TRUE(outline.has_value());
      const double exact = ExactOutlineArea(*camera, p, 0.02);
      const double error = std::abs(M_PI * outline->major * outline->minor / exact - 1.0);
      (camera == &plain ? worst_plain : worst_distorted) =
          std::max(camera == &plain ? worst_plain : worst_distorted, error);
      EXPECT_EQ(outline->pixel, *camera->Project(p));
      most_elongated = std::max(most_elongated, outline->major / outline->minor);
    }
  }
  // Without distortion the formula is exact (the polygon's own error is about 5e-6); with it,
  // the local linearisation is good to a fraction of a percent over a 20 mm ball.
  EXPECT_LT(worst_plain, 1e-5);
  EXPECT_LT(worst_distorted, 5e-3);
  EXPECT_GT(most_elongated, 1.02);  // the trials include outlines well off the axis
  const CameraModel& camera = rig[0];
  EXPECT_FALSE(ProjectBallOutline(camera, camera.centre(), 0.02).has_value());
  // Far off the axis, where the test lens's polynomial folds back into the image: no outline,
  // as Project gives no pixel.
  const CameraModel folded = test::WithDistortion(camera);
  const CameraCalibration& c = folded.calibration();
  const Eigen::Vector3d far =
      c.rotation.transpose() * (Eigen::Vector3d(2.4, 0.0, 1.0) - c.translation);
  EXPECT_TRUE(folded.InImage(folded.Distort({2.4, 0.0})));
  EXPECT_FALSE(ProjectBallOutline(folded, far, 0.02).has_value());
  EXPECT_FALSE(ProjectBallOutline(
                   camera, camera.centre() - camera.calibration().rotation.row(2).transpose(), 0.02)
                   .has_value());
}

// A blob of the pixels whose centres are inside `inside`.
template <typename Inside>
MaskBlob Digitise(Inside inside) {
  std::vector<MaskRun> runs;
  for (int r = 0; r < 200; ++r) {
    for (int c = 0; c < 200;) {
      if (!inside(c - 100.0, r - 100.0)) {
        ++c;
        continue;
      }
      const int start = c;
      while (c < 200 && inside(c - 100.0, r - 100.0))
        ++c;
      runs.push_back({static_cast<std::uint16_t>(r), static_cast<std::uint16_t>(start),
                      static_cast<std::uint16_t>(c - start)});
    }
  }
  MaskBlobExtractor extractor(runs.size());
  const auto blobs = extractor.Extract(runs);
  EXPECT_EQ(blobs.size(), 1u);
  return blobs[0];
}

TEST(BallShape, ADiscPassesAndEachWrongShapeIsRefusedWithItsReason) {
  const BallShapeLimits limits;
  const auto disc = [](double r) {
    return [r](double x, double y) { return x * x + y * y <= r * r; };
  };
  EXPECT_EQ(CheckBallShape(Digitise(disc(8.0)), 8.0, 1.0, limits), BallShape::kBall);
  EXPECT_EQ(CheckBallShape(Digitise(disc(5.0)), 5.0, 1.0, limits), BallShape::kBall);
  EXPECT_EQ(CheckBallShape(Digitise(disc(5.0)), 8.0, 1.0, limits), BallShape::kTooSmall);
  EXPECT_EQ(CheckBallShape(Digitise(disc(12.0)), 8.0, 1.0, limits), BallShape::kTooLarge);
  // An ellipse of 2:1 with the area of the expected disc is too elongated for a ball on the
  // axis, and a ball if the outline is expected that elongated.
  const auto ellipse = [](double x, double y) { return x * x / 128.0 + y * y / 32.0 <= 1.0; };
  EXPECT_EQ(CheckBallShape(Digitise(ellipse), 8.0, 1.0, limits), BallShape::kElongated);
  EXPECT_EQ(CheckBallShape(Digitise(ellipse), 8.0, 2.0, limits), BallShape::kBall);
  // A plus sign and a ring: the right size and no more elongated than a ball, but not elliptic.
  // (A half disc is refused as elongated: 1.9 : 1.)
  const auto plus = [](double x, double y) {
    return (std::abs(x) <= 12.0 && std::abs(y) <= 3.0) ||
           (std::abs(y) <= 12.0 && std::abs(x) <= 3.0);
  };
  const double plus_area = 2.0 * 25.0 * 7.0 - 49.0;  // two 25 x 7 arms sharing 7 x 7
  EXPECT_EQ(CheckBallShape(Digitise(plus), std::sqrt(plus_area / M_PI), 1.0, limits),
            BallShape::kNotElliptic);
  const auto ring = [](double x, double y) {
    const double r2 = x * x + y * y;
    return r2 <= 144.0 && r2 >= 64.0;
  };
  EXPECT_EQ(CheckBallShape(Digitise(ring), std::sqrt(80.0), 1.0, limits), BallShape::kNotElliptic);
  EXPECT_STREQ(ToString(BallShape::kNotElliptic), "not elliptic");
}

MaskBlob DiscAt(double u, double v, double r) {
  std::vector<MaskRun> runs;
  for (int row = static_cast<int>(v - r) - 1; row <= static_cast<int>(v + r) + 1; ++row) {
    const double dy = row - v;
    if (dy * dy > r * r) continue;
    const double half = std::sqrt(r * r - dy * dy);
    const int first = static_cast<int>(std::ceil(u - half));
    const int last = static_cast<int>(std::floor(u + half));
    if (last >= first) {
      runs.push_back({static_cast<std::uint16_t>(row), static_cast<std::uint16_t>(first),
                      static_cast<std::uint16_t>(last - first + 1)});
    }
  }
  MaskBlobExtractor extractor(runs.size());
  return extractor.Extract(runs)[0];
}

TEST(BallCandidates, TheNearestBallInTheGateOrWithoutPredictionTheLargest) {
  const BallShapeLimits limits;
  const std::vector<MaskBlob> blobs = {
      DiscAt(100.0, 100.0, 8.0),  // a ball far from the prediction
      DiscAt(420.0, 300.0, 8.0),  // a ball near it
      DiscAt(400.0, 310.0, 3.0),  // too small, nearer still
      DiscAt(900.0, 500.0, 9.5),  // the largest ball, outside the gate
  };
  BallExpectation expectation;
  expectation.pixel = Eigen::Vector2d(405.0, 305.0);
  expectation.gate = 60.0;
  expectation.min_radius = expectation.max_radius = 8.0;
  BallCandidateCounts counts;
  EXPECT_EQ(SelectBallCandidate(blobs, expectation, limits, &counts), 1u);
  EXPECT_EQ(counts.outside_gate, 2u);
  EXPECT_EQ(counts.by_shape[static_cast<int>(BallShape::kBall)], 1u);
  EXPECT_EQ(counts.by_shape[static_cast<int>(BallShape::kTooSmall)], 1u);

  // Acquisition: anywhere, radius 5 to 12 px: the largest ball.
  BallExpectation anywhere;
  anywhere.min_radius = 5.0;
  anywhere.max_radius = 12.0;
  EXPECT_EQ(SelectBallCandidate(blobs, anywhere, limits), 3u);

  // A ball cut by the image's edge is refused when the image's size is given.
  const std::vector<MaskBlob> at_edge = {DiscAt(8.0, 300.0, 8.0), DiscAt(600.0, 300.0, 8.0)};
  BallExpectation sized = anywhere;
  sized.width = 1440;
  sized.height = 1080;
  BallCandidateCounts edge_counts;
  EXPECT_EQ(SelectBallCandidate(at_edge, sized, limits, &edge_counts), 1u);
  EXPECT_EQ(edge_counts.at_image_edge, 1u);

  // Nothing passes: none.
  expectation.min_radius = expectation.max_radius = 20.0;
  EXPECT_FALSE(SelectBallCandidate(blobs, expectation, limits).has_value());
  EXPECT_FALSE(SelectBallCandidate({}, anywhere, limits).has_value());
}

TEST(BallCandidates, TheExpectationOfAnOutline) {
  BallOutline outline;
  outline.pixel = {10.0, 20.0};
  outline.major = 9.0;
  outline.minor = 4.0;
  const BallExpectation e = ExpectationFromOutline(outline, 30.0);
  EXPECT_EQ(*e.pixel, outline.pixel);
  EXPECT_DOUBLE_EQ(e.min_radius, 6.0);
  EXPECT_DOUBLE_EQ(e.max_radius, 6.0);
  EXPECT_DOUBLE_EQ(e.elongation, 2.25);
  EXPECT_DOUBLE_EQ(e.gate, 30.0);
}

}  // namespace
}  // namespace ace::perception
