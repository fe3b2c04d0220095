// The camera placement search on a small rig, its configuration, and the default rig's
// calibration files (calibration/) against the issue's coverage requirement.
#include "ace/perception/camera_placement.hpp"

#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "ace/core/config.hpp"

namespace ace::perception {
namespace {

using ::testing::HasSubstr;

// Four cameras on four corner towers, two lenses, two views required.
PlacementConfig SmallRig() {
  PlacementConfig c;
  c.towers = {
      {"a", {-6.0, 3.5}, 1}, {"b", {-6.0, -3.5}, 1}, {"c", {6.0, 3.5}, 1}, {"d", {6.0, -3.5}, 1}};
  c.focal_lengths_mm = {6.0, 8.0};
  c.search_spacing = 0.3;  // (the report on the search's own grid: the test is of the search)
  c.report_spacing = 0.3;
  c.need.views = 2;
  c.max_evaluations = 1500;
  c.seed = 4;
  return c;
}

TEST(CameraPlacement, FindsAPlacementThatCoversTheVolume) {
  const PlacementConfig config = SmallRig();
  const PlacementResult result = PlaceCameras(config);
  ASSERT_EQ(result.cameras.size(), 4u);
  // Two views of every point from the corners need each camera aimed well.
  EXPECT_EQ(result.report.covered, result.report.points);
  EXPECT_GE(result.report.fewest, 2);
  EXPECT_LT(result.search.f, 0.1);  // a tenth of the spare-view term at most remains
  for (std::size_t k = 0; k < result.cameras.size(); ++k) {
    const CameraCalibration& c = result.cameras[k];
    EXPECT_EQ(c.id, static_cast<int>(k));
    EXPECT_EQ(CheckCalibration(c), "");
    const Eigen::Vector3d centre = CameraModel(c).centre();
    EXPECT_NEAR(centre.head<2>().x(), config.towers[k].position.x(), 1e-12);
    // Heights are above the floor, 0.76 m below the world's origin on the table's surface.
    EXPECT_GE(centre.z() + 0.76, config.min_height - 1e-12);
    EXPECT_LE(centre.z() + 0.76, config.max_height + 1e-12);
  }
  // Deterministic for a seed (two shorter runs: the comparison needs no full search).
  PlacementConfig brief = config;
  brief.max_evaluations = 200;
  EXPECT_EQ(PlaceCameras(brief).search.x, PlaceCameras(brief).search.x);
  brief.seed = 5;
  EXPECT_NE(PlaceCameras(brief).search.x, result.search.x);
}

TEST(CameraPlacement, ReadsItsConfigurationAndRefusesAnInvertedHeightRange) {
  const core::ConfigDocument doc = core::ConfigDocument::FromText(R"(placement:
  towers:
    north: {x: 0.0, y: 3.5, cameras: 2}
    south: {x: 0.0, y: -3.5, cameras: 1}
  lenses_mm: {wide: 6.0, tele: 12.0}
  pixel_size_um: 3.45
  image_width: 1440
  image_height: 1080
  min_height: 1.5
  max_height: 4.0
  views: 3
  ball_radius_px: 5.0
  search_spacing: 0.2
  report_spacing: 0.1
  max_evaluations: 6000
  seed: 1
)",
                                                                  "test.yaml");
  const PlacementConfig c = ParsePlacementConfig(doc.Root().Child("placement"));
  ASSERT_EQ(c.towers.size(), 2u);
  EXPECT_EQ(c.towers[0].name, "north");
  EXPECT_EQ(c.towers[0].cameras, 2);
  EXPECT_EQ(c.focal_lengths_mm, (std::vector<double>{6.0, 12.0}));
  core::ConfigDocument inverted = doc;
  inverted.Set("placement.min_height=5.0");
  try {
    ParsePlacementConfig(inverted.Root().Child("placement"));
    ADD_FAILURE() << "an inverted height range was accepted";
  } catch (const core::ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("min_height"));
  }
}

TEST(RigFiles, TheDefaultRigCoversTheVolume) {
  // calibration/cam0.yaml .. cam8.yaml as committed: nine cameras, every point of the volume over
  // the table (0.1 m grid) seen by at least 3 of them with a ball radius of at least 5 px.
  const std::filesystem::path dir = std::filesystem::path(ACE_SOURCE_DIR) / "calibration";
  std::vector<CameraModel> cameras;
  std::set<int> ids;
  for (int k = 0; k < 9; ++k) {
    const CameraCalibration c = ReadCalibration(dir / ("cam" + std::to_string(k) + ".yaml"));
    EXPECT_EQ(c.width, 1440);
    EXPECT_EQ(c.height, 1080);
    ids.insert(c.id);
    cameras.emplace_back(c);
  }
  EXPECT_EQ(ids.size(), 9u);
  EXPECT_FALSE(std::filesystem::exists(dir / "cam9.yaml"));
  const CoverageReport report =
      Coverage(cameras, CoverageVolume::OverTheTable(0.1), CoverageRequirement{});
  EXPECT_EQ(report.points, 10208);
  EXPECT_EQ(report.covered, report.points)
      << "fewest views " << report.fewest << " at " << report.worst.transpose();
}

}  // namespace
}  // namespace ace::perception
