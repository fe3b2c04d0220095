#include "ace/spin/ball_centre.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

namespace ace::spin {

BallCentreResult RefineBallCentre(const CmaxWindow& window, double radius,
                                  const Eigen::Matrix3d& covariance, double focal_px,
                                  const BallCentreConfig& config) {
  BallCentreResult result;
  const Eigen::Vector3d start = window.ball_centre;
  result.centre = start;
  const std::size_t n = std::min(window.rays.size(), window.times.size());
  const Eigen::Vector3d sight = start - window.camera_centre;
  if (n == 0 || !(sight.norm() > radius) || !(focal_px > 0.0)) return result;
  const Eigen::Vector3d axis = sight.normalized();
  Eigen::Matrix<double, 3, 2> across;
  across.col(0) = axis.unitOrthogonal();
  across.col(1) = axis.cross(across.col(0));
  // The tracker's estimate as a prior on the offset: its covariance across the line of sight.
  const Eigen::LLT<Eigen::Matrix2d> prior_covariance(across.transpose() * covariance * across);
  if (prior_covariance.info() != Eigen::Success) return result;
  const Eigen::Matrix2d prior = prior_covariance.solve(Eigen::Matrix2d::Identity());
  if (!prior.allFinite()) return result;
  const double limb_sigma = config.limb_sigma_px * sight.norm() / focal_px;
  const double weight = 1.0 / (limb_sigma * limb_sigma);
  const bool moving = !window.origins.empty();
  const std::size_t usable = moving ? std::min(n, window.origins.size()) : n;
  const std::size_t most = std::max<std::size_t>(1, config.max_rays);
  const std::size_t stride = std::max<std::size_t>(1, (usable + most - 1) / most);

  Eigen::Vector2d offset = Eigen::Vector2d::Zero();
  for (int iteration = 0; iteration < config.iterations; ++iteration) {
    Eigen::Matrix2d h = prior;
    Eigen::Vector2d g = prior * offset;
    const Eigen::Vector3d centre = start + across * offset;
    std::size_t outside = 0, used = 0;
    for (std::size_t k = 0; k < usable; k += stride) {
      const Eigen::Vector3d& d = window.rays[k];
      const double dt = window.times[k] - window.t_ref;
      const Eigen::Vector3d& origin = moving ? window.origins[k] : window.camera_centre;
      const Eigen::Vector3d oc = centre + window.ball_velocity * dt - origin;
      const Eigen::Vector3d perp = oc - d.dot(oc) * d;  // from the ray to the centre
      const double distance = perp.norm();
      if (!std::isfinite(distance) || std::abs(d.squaredNorm() - 1.0) > 1e-6) continue;
      ++used;
      const double beyond = distance - radius;
      if (beyond <= 0.0 || beyond > config.outlier_distance) continue;
      ++outside;
      const Eigen::RowVector2d j = (perp / distance).transpose() * across;
      h += weight * j.transpose() * j;
      g += weight * j.transpose() * beyond;
    }
    if (iteration == 0) {
      result.outside = outside;
      result.used = used;
    }
    Eigen::Vector2d step = -h.ldlt().solve(g);
    if (!step.allFinite()) break;
    if (step.norm() > config.max_step) step *= config.max_step / step.norm();
    offset += step;
    if (step.norm() < 1e-6) break;
  }
  result.offset = offset;
  result.centre = start + across * offset;
  return result;
}

}  // namespace ace::spin
