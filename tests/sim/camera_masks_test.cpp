// The rendered detection masks: the ball's exact image, its blur, its edge noise, occlusion and
// false blobs; and the perception chain on them (blobs, shape check, triangulation) on the
// default rig, which is where the masks' fidelity shows.
#include "ace/sim/camera_masks.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "ace/perception/ball_candidates.hpp"
#include "ace/perception/mask_blobs.hpp"
#include "ace/perception/triangulator.hpp"
#include "default_rig.hpp"
#include "test_scale.hpp"

namespace ace::sim {
namespace {

using perception::MaskRun;

constexpr double kBallRadius = 0.02;

std::size_t PixelCount(const std::vector<MaskRun>& runs) {
  std::size_t n = 0;
  for (const MaskRun& r : runs)
    n += r.length;
  return n;
}

CameraMaskParams Ideal() {
  CameraMaskParams p;
  p.exposure = 0.0;
  p.edge_noise = 0.0;
  p.false_blobs = 0.0;
  return p;
}

TEST(NormaliseRuns, SortsAndMergesRunsThatOverlapOrTouch) {
  std::vector<MaskRun> runs = {{2, 10, 3}, {1, 5, 2}, {2, 0, 4}, {2, 4, 2}, {2, 12, 5}, {2, 30, 1}};
  NormaliseRuns(runs);
  const std::vector<MaskRun> expected = {{1, 5, 2}, {2, 0, 6}, {2, 10, 7}, {2, 30, 1}};
  EXPECT_EQ(runs, expected);
}

TEST(CameraMasks, AStillBallWithoutNoiseIsItsExactOutline) {
  const std::vector<perception::CameraModel> rig = test::DefaultRig();
  CameraMaskRenderer renderer(rig, Ideal(), 1);
  perception::MaskBlobExtractor extractor(4096);
  core::Rng rng(5);
  std::vector<MaskRun> runs;
  int rendered = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const Eigen::Vector3d p(rng.Uniform(-2.8, 2.8), rng.Uniform(-0.7, 0.7),
                            rng.Uniform(0.04, 0.94));
    for (std::size_t k = 0; k < rig.size(); ++k) {
      const auto outline = perception::ProjectBallOutline(rig[k], p, kBallRadius);
      if (!outline || !rig[k].InImage(outline->pixel) || outline->pixel.x() < 50 ||
          outline->pixel.y() < 50 || outline->pixel.x() > 1390 || outline->pixel.y() > 1030) {
        continue;
      }
      renderer.Render(k, p, Eigen::Vector3d::Zero(), kBallRadius, {}, runs);
      const auto blobs = extractor.Extract(runs);
      ASSERT_EQ(blobs.size(), 1u);
      const perception::MaskBlob& blob = blobs[0];
      // The digitised area is the outline's to within the pixels its edge crosses (about the
      // perimeter's length times a quarter pixel of mean imbalance; 2 pi r / 2 here), and the
      // centroid is the centre's pixel to the digitisation's error (a pixel more on one side
      // moves it by about r / area) plus the sphere's own offset, far below that.
      const double area = M_PI * outline->major * outline->minor;
      EXPECT_NEAR(blob.area, area, M_PI * outline->Radius() + 2.0) << trial << " camera " << k;
      const double centroid_error =
          std::hypot(blob.u - outline->pixel.x(), blob.v - outline->pixel.y());
      EXPECT_LT(centroid_error, 0.1 + 2.0 / outline->Radius()) << trial << " camera " << k;
      ++rendered;
    }
  }
  EXPECT_GT(rendered, 200);
}

TEST(CameraMasks, TheBlurIsTheBallsPathDuringTheExposure) {
  const std::vector<perception::CameraModel> rig = test::DefaultRig();
  CameraMaskParams params = Ideal();
  params.exposure = 0.002;
  CameraMaskRenderer renderer(rig, params, 1);
  const perception::CameraModel& camera = rig[0];
  const Eigen::Vector3d p(0.0, 0.0, 0.45);
  const auto outline = perception::ProjectBallOutline(camera, p, kBallRadius);
  ASSERT_TRUE(outline && camera.InImage(outline->pixel));
  // 10 m/s across the camera's view: 20 mm during 2 ms, along the image's x axis.
  const Eigen::Vector3d across = camera.calibration().rotation.row(0).transpose();
  std::vector<MaskRun> runs;
  renderer.Render(0, p, 10.0 * across, kBallRadius, {}, runs);
  perception::MaskBlobExtractor extractor(4096);
  const auto blobs = extractor.Extract(runs);
  ASSERT_EQ(blobs.size(), 1u);
  const double width = blobs[0].max_column - blobs[0].min_column + 1.0;
  const double height = blobs[0].max_row - blobs[0].min_row + 1.0;
  const double sweep_px =
      (camera.Project(p + 0.01 * across)->x() - camera.Project(p - 0.01 * across)->x());
  EXPECT_NEAR(width, 2.0 * outline->major + sweep_px, 2.0);
  EXPECT_NEAR(height, 2.0 * outline->minor, 2.0);
  EXPECT_NEAR(blobs[0].u, outline->pixel.x(), 0.3);  // the exposure's mid-point
}

TEST(CameraMasks, OccludersInFrontHideTheBallAndThoseBehindDoNot) {
  const std::vector<perception::CameraModel> rig = test::DefaultRig();
  CameraMaskRenderer renderer(rig, Ideal(), 1);
  const perception::CameraModel& camera = rig[0];
  const Eigen::Vector3d p(0.5, 0.2, 0.35);
  const Eigen::Vector3d towards = (camera.centre() - p).normalized();
  std::vector<MaskRun> runs;
  renderer.Render(0, p, Eigen::Vector3d::Zero(), kBallRadius, {}, runs);
  const std::size_t full = PixelCount(runs);
  ASSERT_GT(full, 50u);

  // A box 0.5 m in front of the ball, wider than it: nothing left.
  robot::Box box;
  box.centre = p + 0.5 * towards;
  box.half_extents = Eigen::Vector3d::Constant(0.05);
  CameraOccluders occluders;
  occluders.boxes = std::span(&box, 1);
  renderer.Render(0, p, Eigen::Vector3d::Zero(), kBallRadius, occluders, runs);
  EXPECT_EQ(PixelCount(runs), 0u);
  // The same box behind the ball: all of it.
  box.centre = p - 0.5 * towards;
  renderer.Render(0, p, Eigen::Vector3d::Zero(), kBallRadius, occluders, runs);
  EXPECT_EQ(PixelCount(runs), full);

  // A racket disc in front whose edge passes through the ball's line of sight: part of it.
  RacketDisc disc;
  disc.normal = towards;
  disc.radius = 0.08;
  const Eigen::Vector3d sideways = towards.cross(Eigen::Vector3d::UnitZ()).normalized();
  disc.centre = p + 0.3 * towards + disc.radius * sideways;
  occluders = {};
  occluders.discs = std::span(&disc, 1);
  renderer.Render(0, p, Eigen::Vector3d::Zero(), kBallRadius, occluders, runs);
  EXPECT_GT(PixelCount(runs), full / 4);
  EXPECT_LT(PixelCount(runs), 3 * full / 4);

  // A capsule (a robot link) across the line of sight.
  robot::Capsule link;
  link.a = p + 0.4 * towards - 0.3 * Eigen::Vector3d::UnitZ();
  link.b = p + 0.4 * towards + 0.3 * Eigen::Vector3d::UnitZ();
  link.radius = 0.05;
  occluders = {};
  occluders.capsules = std::span(&link, 1);
  renderer.Render(0, p, Eigen::Vector3d::Zero(), kBallRadius, occluders, runs);
  EXPECT_EQ(PixelCount(runs), 0u);
}

TEST(CameraMasks, FalseBlobsComeAtTheirRateAndNoiseIsSeeded) {
  const std::vector<perception::CameraModel> rig = test::DefaultRig();
  CameraMaskParams params;
  params.false_blobs = 2.0;
  CameraMaskRenderer renderer(rig, params, 7);
  CameraMaskRenderer same(rig, params, 7);
  CameraMaskRenderer other(rig, params, 8);
  perception::MaskBlobExtractor extractor(4096);
  // A ball behind every camera's image plane is nowhere: only false blobs remain.
  const Eigen::Vector3d nowhere =
      rig[0].centre() - rig[0].calibration().rotation.row(2).transpose();
  std::vector<MaskRun> runs, same_runs, other_runs;
  std::size_t blobs = 0;
  bool differs = false;
  constexpr int kFrames = 2000;
  for (int frame = 0; frame < kFrames; ++frame) {
    renderer.Render(0, nowhere, Eigen::Vector3d::Zero(), kBallRadius, {}, runs);
    same.Render(0, nowhere, Eigen::Vector3d::Zero(), kBallRadius, {}, same_runs);
    other.Render(0, nowhere, Eigen::Vector3d::Zero(), kBallRadius, {}, other_runs);
    ASSERT_EQ(runs, same_runs);
    differs = differs || runs != other_runs;
    blobs += extractor.Extract(runs).size();
    // Another camera's frames draw from their own stream: camera 0 goes on unchanged.
    same.Render(1, nowhere, Eigen::Vector3d::Zero(), kBallRadius, {}, same_runs);
  }
  EXPECT_TRUE(differs);
  // Poisson with mean 2 over 2000 frames: the mean within 2 +- 0.1 (its standard error is
  // 0.032; blobs overlapping or cut by the image edge count once or not at all, rarely).
  EXPECT_NEAR(static_cast<double>(blobs) / kFrames, 2.0, 0.1);
}

TEST(CameraMasks, BadParametersAreRefused) {
  const std::vector<perception::CameraModel> rig = test::DefaultRig();
  CameraMaskParams p;
  p.edge_noise = -1.0;
  EXPECT_THROW(CameraMaskRenderer(rig, p, 1), std::invalid_argument);
  p = {};
  p.false_blob_min_radius = 7.0;
  EXPECT_THROW(CameraMaskRenderer(rig, p, 1), std::invalid_argument);
  p = {};
  p.exposure = NAN;
  EXPECT_THROW(CameraMaskRenderer(rig, p, 1), std::invalid_argument);
}

// The perception chain on rendered masks at the default noise, the ball flying at up to 15 m/s:
// the position is within millimetres. The expectation for the shape check is the true
// outline's (the tracker's prediction stands in for it here).
TEST(CameraMasks, ThePerceptionChainFindsTheBallToMillimetres) {
  const std::vector<perception::CameraModel> rig = test::DefaultRig();
  CameraMaskRenderer renderer(rig, CameraMaskParams{}, 3);
  perception::MaskBlobExtractor extractor(4096);
  core::Rng rng(12);
  std::vector<MaskRun> runs;
  double squared_error = 0.0;
  int points = 0;
  int views = 0;
  int seen = 0;
  constexpr int kTrials = 200 / test::kSweepDivisor;  // (a tenth under the sanitizers)
  for (int trial = 0; trial < kTrials; ++trial) {
    const Eigen::Vector3d p(rng.Uniform(-2.8, 2.8), rng.Uniform(-0.7, 0.7),
                            rng.Uniform(0.04, 0.94));
    const Eigen::Vector3d v(rng.Uniform(-15.0, 15.0), rng.Uniform(-3.0, 3.0),
                            rng.Uniform(-4.0, 4.0));
    std::vector<perception::TriangulationView> found;
    for (std::size_t k = 0; k < rig.size(); ++k) {
      const auto outline = perception::ProjectBallOutline(rig[k], p, kBallRadius);
      if (!outline || !rig[k].InImage(outline->pixel)) continue;
      ++seen;
      renderer.Render(k, p, v, kBallRadius, {}, runs);
      const auto blobs = extractor.Extract(runs);
      const auto chosen = perception::SelectBallCandidate(
          blobs, perception::ExpectationFromOutline(*outline, 30.0), perception::BallShapeLimits{});
      if (!chosen) continue;
      found.push_back({&rig[k], {blobs[*chosen].u, blobs[*chosen].v}, 0.3});
    }
    views += static_cast<int>(found.size());
    perception::TriangulatedPoint point;
    if (perception::Triangulate(found, perception::TriangulatorSettings{}, point) !=
        perception::TriangulationStatus::kOk) {
      continue;
    }
    squared_error += (point.p - p).squaredNorm();
    ++points;
  }
  const double rms = std::sqrt(squared_error / points);
  EXPECT_EQ(points, kTrials);
  EXPECT_GT(views, 0.97 * seen);  // views lost only where a false blob merges with the ball
  EXPECT_LT(rms, 1e-3) << "rms " << rms;
  RecordProperty("rms_mm", std::to_string(1e3 * rms));
}

}  // namespace
}  // namespace ace::sim
