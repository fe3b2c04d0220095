// How well a camera rig sees the playing volume (issue 4, deliverables 1 and 2): a point counts
// as seen by a camera when a ball there would be wholly on the camera's image and at least a
// given radius in pixels, and as covered when enough cameras see it. The camera placement
// maximises this; the default rig's test checks it. docs/perception.md, "Rig coverage".
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

#include "ace/perception/camera_model.hpp"

namespace ace::perception {

struct CoverageRequirement {
  int views = 3;                // cameras that must see a point
  double ball_radius_px = 5.0;  // the least projected ball radius [px]
  double ball_radius = 0.02;    // [m] (an official 40 mm ball)
};

// An axis-aligned box sampled on a grid of `spacing` (both ends included on every axis).
struct CoverageVolume {
  Eigen::Vector3d lower = Eigen::Vector3d::Zero();
  Eigen::Vector3d upper = Eigen::Vector3d::Zero();
  double spacing = 0.1;  // [m]

  // The volume: over the table (2.74 x 1.525 m, its surface the world's z = 0) up to
  // 1 m high and 1.5 m beyond each end.
  static CoverageVolume OverTheTable(double spacing = 0.1);
  // The grid's points per axis.
  Eigen::Vector3i Counts() const;
};

// A lower bound of the projected radius [px] of a ball of radius r centred at p: f r / d with f
// the smaller focal length and d the distance from the optical centre. (The exact outline is an
// ellipse whose minor semi-axis is f tan(asin(r / d)) on the optical axis and grows off it;
// distortion is left out: the placed rig has none, and a measured calibration's must be
// checked against this bound before it is trusted.)
double BallRadiusLowerBound(const CameraModel& camera, const Eigen::Vector3d& p, double r);

// Whether `camera` sees a ball at p: in front of it, its centre's pixel at least the bound
// above inside the image, and that bound at least the required radius.
bool Sees(const CameraModel& camera, const Eigen::Vector3d& p, const CoverageRequirement& need);

struct CoverageReport {
  int points = 0;
  int covered = 0;  // points seen by at least `views` cameras
  int fewest = 0;   // the fewest cameras that see any point
  double Fraction() const { return points > 0 ? static_cast<double>(covered) / points : 0.0; }
  Eigen::Vector3d worst = Eigen::Vector3d::Zero();  // a point seen by `fewest` cameras
  std::vector<int> by_views;  // [v]: the points seen by exactly v cameras, v = 0 .. cameras
};

CoverageReport Coverage(std::span<const CameraModel> cameras, const CoverageVolume& volume,
                        const CoverageRequirement& need);

}  // namespace ace::perception
