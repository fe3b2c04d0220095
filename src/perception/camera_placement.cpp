// The camera placement search; the method is in the header and docs/perception.md.
#include "ace/perception/camera_placement.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ace::perception {
namespace {

// Mounting heights are above the floor; the world frame is at the table's surface, 0.76 m above
// it (../shared/design.md).
constexpr double kSurfaceAboveFloor = 0.76;

using core::NumberRange;

// Per camera: mounting height, aim point x, y, z, lens; each scaled to [0, 1].
constexpr int kVariablesPerCamera = 5;
// The aim points range over the volume grown by this on every side [m].
constexpr double kAimMargin = 0.5;

int CameraCount(const PlacementConfig& c) {
  int count = 0;
  for (const PlacementTower& t : c.towers)
    count += t.cameras;
  return count;
}

double Scale(double unit, double lo, double hi) {
  return lo + std::clamp(unit, 0.0, 1.0) * (hi - lo);
}

std::vector<CameraCalibration> Decode(const PlacementConfig& c, const Eigen::VectorXd& x) {
  const CoverageVolume volume = CoverageVolume::OverTheTable();
  const Eigen::Vector3d aim_lo = volume.lower - Eigen::Vector3d::Constant(kAimMargin);
  const Eigen::Vector3d aim_hi = volume.upper + Eigen::Vector3d::Constant(kAimMargin);
  const auto lenses = static_cast<int>(c.focal_lengths_mm.size());
  std::vector<CameraCalibration> cameras;
  int k = 0;
  for (const PlacementTower& tower : c.towers) {
    for (int j = 0; j < tower.cameras; ++j, ++k) {
      const auto v = x.segment<kVariablesPerCamera>(kVariablesPerCamera * k);
      const Eigen::Vector3d centre(tower.position.x(), tower.position.y(),
                                   Scale(v(0), c.min_height, c.max_height) - kSurfaceAboveFloor);
      Eigen::Vector3d aim;
      for (int a = 0; a < 3; ++a)
        aim(a) = Scale(v(1 + a), aim_lo(a), aim_hi(a));
      const int lens = std::min(lenses - 1, static_cast<int>(std::clamp(v(4), 0.0, 1.0) * lenses));
      const double focal_px =
          c.focal_lengths_mm[static_cast<std::size_t>(lens)] * 1000.0 / c.pixel_size_um;
      CameraCalibration cal;
      cal.id = k;
      cal.name = "cam" + std::to_string(k);
      cal.width = c.width;
      cal.height = c.height;
      cal.camera_matrix << focal_px, 0.0, 0.5 * (c.width - 1), 0.0, focal_px, 0.5 * (c.height - 1),
          0.0, 0.0, 1.0;
      cal.rotation = LookAtRotation(centre, aim);
      cal.translation = -cal.rotation * centre;
      cameras.push_back(cal);
    }
  }
  return cameras;
}

std::vector<CameraModel> Models(const std::vector<CameraCalibration>& cameras) {
  return {cameras.begin(), cameras.end()};
}

}  // namespace

PlacementConfig ParsePlacementConfig(const core::ConfigNode& node) {
  PlacementConfig c;
  const core::ConfigNode towers = node.Child("towers");
  for (const std::string& name : towers.Keys()) {
    const core::ConfigNode t = towers.Child(name);
    PlacementTower tower;
    tower.name = name;
    tower.position = {t.Number("x", NumberRange::Closed(-20.0, 20.0), "m"),
                      t.Number("y", NumberRange::Closed(-20.0, 20.0), "m")};
    tower.cameras = static_cast<int>(t.Integer("cameras", 0, 16));
    t.ExpectNoOtherKeys();
    c.towers.push_back(tower);
  }
  towers.ExpectNoOtherKeys();
  const core::ConfigNode lenses = node.Child("lenses_mm");
  for (const std::string& name : lenses.Keys())
    c.focal_lengths_mm.push_back(lenses.Number(name, NumberRange::Positive(200.0), "mm"));
  lenses.ExpectNoOtherKeys();
  c.pixel_size_um = node.Number("pixel_size_um", NumberRange::Positive(50.0), "um");
  c.width = static_cast<int>(node.Integer("image_width", 16, 16384));
  c.height = static_cast<int>(node.Integer("image_height", 16, 16384));
  c.min_height = node.Number("min_height", NumberRange::Closed(0.0, 20.0), "m");
  c.max_height = node.Number("max_height", NumberRange::Closed(0.0, 20.0), "m");
  c.need.views = static_cast<int>(node.Integer("views", 1, 16));
  c.need.ball_radius_px = node.Number("ball_radius_px", NumberRange::Positive(100.0), "px");
  c.search_spacing = node.Number("search_spacing", NumberRange::Closed(0.02, 1.0), "m");
  c.report_spacing = node.Number("report_spacing", NumberRange::Closed(0.02, 1.0), "m");
  c.max_evaluations = static_cast<int>(node.Integer("max_evaluations", 100, 10000000));
  c.seed = static_cast<std::uint64_t>(node.Integer("seed", 0, INT64_MAX));
  node.ExpectNoOtherKeys();
  if (c.focal_lengths_mm.empty()) {
    throw core::ConfigError(node.path() + ".lenses_mm: expected at least one lens");
  }
  if (c.min_height > c.max_height) {
    throw core::ConfigError(node.path() + ".min_height: expected at most max_height (" +
                            std::to_string(c.max_height) + ")");
  }
  if (CameraCount(c) == 0) {
    throw core::ConfigError(node.path() + ".towers: expected at least one camera");
  }
  return c;
}

PlacementResult PlaceCameras(const PlacementConfig& c) {
  const int n = kVariablesPerCamera * CameraCount(c);
  if (n == 0 || c.focal_lengths_mm.empty()) {
    throw std::invalid_argument("PlaceCameras: no cameras or no lenses");
  }
  const CoverageVolume search = CoverageVolume::OverTheTable(c.search_spacing);
  // The objective: the shortfall, 1 - the mean over the grid of min(views, required) /
  // required (a point short of one view still pulls; a plain covered fraction is flat almost
  // everywhere), plus a tenth of the same with two views more than required, so that once
  // everything is covered the search goes on to spare views (for occlusions by the robot and
  // cameras that drop out) without ever trading a required view for them.
  const int preferred = c.need.views + 2;
  const auto objective = [&](const Eigen::VectorXd& x) {
    const CoverageReport report = Coverage(Models(Decode(c, x)), search, c.need);
    double required = 0.0;
    double spare = 0.0;
    for (std::size_t v = 0; v < report.by_views.size(); ++v) {
      const auto views = static_cast<int>(v);
      required += report.by_views[v] * std::min(views, c.need.views);
      spare += report.by_views[v] * std::min(views, preferred);
    }
    const auto points = static_cast<double>(report.points);
    return 1.0 - required / (points * c.need.views) + 0.1 * (1.0 - spare / (points * preferred));
  };
  CmaesSettings settings;
  settings.initial_sigma = 0.3;
  settings.max_evaluations = c.max_evaluations;
  settings.tolerance_f = 1e-9;
  settings.tolerance_x = 1e-6;
  settings.seed = c.seed;
  PlacementResult result;
  result.search = MinimiseCmaes(objective, Eigen::VectorXd::Constant(n, 0.5),
                                Eigen::VectorXd::Zero(n), Eigen::VectorXd::Ones(n), settings);
  result.cameras = Decode(c, result.search.x);
  const std::vector<CameraModel> models = Models(result.cameras);
  result.report = Coverage(models, CoverageVolume::OverTheTable(c.report_spacing), c.need);
  return result;
}

}  // namespace ace::perception
