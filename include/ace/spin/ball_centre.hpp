// The ball's centre across the line of sight, refined from a CMax window's own events
// (docs/spin.md, "The ball's centre"). Every event lies on the ball's image, so a ray that passes
// outside the ball's limb says the centre is off. Starting from the tracker's centre, the centre
// moves in the plane across the line of sight to the least-squares compromise between the tracker's
// estimate (weighted by its covariance) and the limb: each ray passing up to `outlier_distance`
// outside it pulls the ball over by the distance, weighted by 1 / limb_sigma^2 (rays farther out
// are noise, or another object, and do not count). The depth along the line of sight is the
// tracker's. Gauss-Newton, a few iterations; does not allocate.
#pragma once

#include <cstddef>

#include <Eigen/Core>

#include "ace/spin/cmax.hpp"

namespace ace::spin {

struct BallCentreConfig {
  double limb_sigma_px = 1.0;       // how far an event may sit outside the limb by chance [px]
  double outlier_distance = 0.003;  // rays farther outside the limb are left out [m]
  double max_step = 0.001;          // per iteration [m]
  int iterations = 10;
  std::size_t max_rays = 3000;  // every n-th of the window's rays, at most this many
};

struct BallCentreResult {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // at the window's t_ref, world [m]
  Eigen::Vector2d offset = Eigen::Vector2d::Zero();  // from the tracker's, across the sight [m]
  std::size_t outside = 0;  // rays outside the limb (within outlier_distance) at the start
  std::size_t used = 0;     // rays looked at
};

// `window.ball_centre` is the tracker's centre and `covariance` its position covariance (world
// [m^2]); `focal_px` the camera's focal length, to turn limb_sigma_px into metres at the ball.
// Returns the tracker's centre unchanged for a window without rays or a covariance that is not
// positive definite across the line of sight.
BallCentreResult RefineBallCentre(const CmaxWindow& window, double radius,
                                  const Eigen::Matrix3d& covariance, double focal_px,
                                  const BallCentreConfig& config = {});

}  // namespace ace::spin
