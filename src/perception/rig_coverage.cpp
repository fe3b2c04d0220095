// Rig coverage; the criteria are in the header.
#include "ace/perception/rig_coverage.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ace::perception {

CoverageVolume CoverageVolume::OverTheTable(double spacing) {
  constexpr double kHalfLength = 2.74 / 2.0;
  constexpr double kHalfWidth = 1.525 / 2.0;
  constexpr double kSurface = 0.0;  // (the world frame is at the surface, ../shared/design.md)
  constexpr double kBeyondEnds = 1.5;
  constexpr double kHeight = 1.0;
  CoverageVolume v;
  v.lower = {-kHalfLength - kBeyondEnds, -kHalfWidth, kSurface};
  v.upper = {kHalfLength + kBeyondEnds, kHalfWidth, kSurface + kHeight};
  v.spacing = spacing;
  return v;
}

Eigen::Vector3i CoverageVolume::Counts() const {
  Eigen::Vector3i n;
  for (int a = 0; a < 3; ++a) {
    // (a hair of slack so that an extent that is a multiple of the spacing keeps its far end)
    n(a) = 1 + static_cast<int>(std::floor((upper(a) - lower(a)) / spacing + 1e-9));
  }
  return n;
}

double BallRadiusLowerBound(const CameraModel& camera, const Eigen::Vector3d& p, double r) {
  const Eigen::Matrix3d& k = camera.calibration().camera_matrix;
  return std::min(k(0, 0), k(1, 1)) * r / (p - camera.centre()).norm();
}

bool Sees(const CameraModel& camera, const Eigen::Vector3d& p, const CoverageRequirement& need) {
  const double radius = BallRadiusLowerBound(camera, p, need.ball_radius);
  if (radius < need.ball_radius_px) return false;
  const auto pixel = camera.Project(p);
  if (!pixel) return false;
  const CameraCalibration& c = camera.calibration();
  return pixel->x() - radius >= -0.5 && pixel->x() + radius < c.width - 0.5 &&
         pixel->y() - radius >= -0.5 && pixel->y() + radius < c.height - 0.5;
}

CoverageReport Coverage(std::span<const CameraModel> cameras, const CoverageVolume& volume,
                        const CoverageRequirement& need) {
  CoverageReport report;
  report.fewest = std::numeric_limits<int>::max();
  report.by_views.assign(cameras.size() + 1, 0);
  const Eigen::Vector3i n = volume.Counts();
  for (int i = 0; i < n.x(); ++i) {
    for (int j = 0; j < n.y(); ++j) {
      for (int l = 0; l < n.z(); ++l) {
        const Eigen::Vector3d p = volume.lower + volume.spacing * Eigen::Vector3d(i, j, l);
        int views = 0;
        for (const CameraModel& camera : cameras)
          views += Sees(camera, p, need);
        ++report.points;
        ++report.by_views[static_cast<std::size_t>(views)];
        report.covered += views >= need.views;
        if (views < report.fewest) {
          report.fewest = views;
          report.worst = p;
        }
      }
    }
  }
  if (report.points == 0) report.fewest = 0;
  return report;
}

}  // namespace ace::perception
