// Rendering the cameras' detection masks pixel by pixel: each pixel's ray against the swept
// ball, the occluders and the false blobs.
#include "ace/sim/camera_masks.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "ace/perception/ball_candidates.hpp"

namespace ace::sim {
namespace {

using perception::MaskRun;

// Beyond this many standard deviations from the outline a pixel's side is decided without
// drawing noise (a flip there has probability below 1e-9).
constexpr double kNoiseReach = 6.0;

// The closest approach of the ray o + t d (d unit) to the segment a + s (b - a), s in [0, 1]:
// the distance, and the ray's parameter there.
double RaySegmentDistance(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                          const Eigen::Vector3d& a, const Eigen::Vector3d& b, double& t) {
  const Eigen::Vector3d e = b - a;
  const Eigen::Vector3d w = o - a;
  const double de = d.dot(e);
  const double ee = e.dot(e);
  const double dw = d.dot(w);
  const double ew = e.dot(w);
  const double denominator = ee - de * de;  // |e|^2 sin^2 of the angle between ray and segment
  double s = denominator > 1e-18 * std::max(ee, 1.0) ? (ew - dw * de) / denominator : 0.0;
  s = std::clamp(s, 0.0, 1.0);
  t = s * de - dw;  // the best t for that s
  return (w + t * d - s * e).norm();
}

// Where the ray o + t d (t > 0) first enters each kind of occluder; +inf if it does not.
double EntryDistance(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const robot::Capsule& c) {
  double t = 0.0;
  const double distance = RaySegmentDistance(o, d, c.a, c.b, t);
  if (!(distance < c.radius)) return INFINITY;
  // (exact for a sphere; for a capsule's cylinder the entry is at most this far off)
  const double entry = t - std::sqrt(c.radius * c.radius - distance * distance);
  return entry > 0.0 ? entry : (t > 0.0 ? 0.0 : INFINITY);
}

double EntryDistance(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const robot::Box& box) {
  const Eigen::Vector3d local_o = box.rotation.transpose() * (o - box.centre);
  const Eigen::Vector3d local_d = box.rotation.transpose() * d;
  double enter = 0.0;
  double leave = INFINITY;
  for (int axis = 0; axis < 3; ++axis) {
    const double h = box.half_extents[axis];
    if (std::abs(local_d[axis]) < 1e-300) {
      if (std::abs(local_o[axis]) > h) return INFINITY;
      continue;
    }
    double t0 = (-h - local_o[axis]) / local_d[axis];
    double t1 = (h - local_o[axis]) / local_d[axis];
    if (t0 > t1) std::swap(t0, t1);
    enter = std::max(enter, t0);
    leave = std::min(leave, t1);
  }
  return enter <= leave ? enter : INFINITY;
}

double EntryDistance(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const RacketDisc& disc) {
  const double along = disc.normal.dot(d);
  if (std::abs(along) < 1e-12) return INFINITY;
  const double t = disc.normal.dot(disc.centre - o) / along;
  if (!(t > 0.0) || (o + t * d - disc.centre).norm() > disc.radius) return INFINITY;
  return t;
}

bool Hidden(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double ball_entry,
            const CameraOccluders& occluders) {
  for (const robot::Capsule& c : occluders.capsules) {
    if (EntryDistance(o, d, c) < ball_entry) return true;
  }
  for (const robot::Box& b : occluders.boxes) {
    if (EntryDistance(o, d, b) < ball_entry) return true;
  }
  for (const RacketDisc& disc : occluders.discs) {
    if (EntryDistance(o, d, disc) < ball_entry) return true;
  }
  return false;
}

// Appends pixel (row, column) to the runs, extending the last run when it is its neighbour.
void AddPixel(std::vector<MaskRun>& runs, int row, int column) {
  if (!runs.empty() && runs.back().row == row &&
      runs.back().column + runs.back().length == column) {
    ++runs.back().length;
    return;
  }
  runs.push_back({static_cast<std::uint16_t>(row), static_cast<std::uint16_t>(column), 1});
}

// Knuth's method: fine for the small means of false detections.
int Poisson(core::Rng& rng, double mean) {
  const double limit = std::exp(-mean);
  int k = 0;
  double product = rng.Uniform();
  while (product > limit) {
    ++k;
    product *= rng.Uniform();
  }
  return k;
}

}  // namespace

CameraMasksConfig ParseCameraMasksConfig(const core::ConfigNode& cameras) {
  using core::NumberRange;
  CameraMasksConfig c;
  c.calibration = cameras.String("calibration");
  c.period = cameras.Number("period", NumberRange::Positive(1.0), "s");
  c.latency = cameras.Number("latency", NumberRange::NonNegative(1.0), "s");
  c.max_datagram = static_cast<std::size_t>(cameras.Integer(
      "max_datagram",
      static_cast<std::int64_t>(perception::kMaskHeaderBytes + perception::kMaskRunBytes), 65507));
  CameraMaskParams& m = c.masks;
  m.exposure = cameras.Number("exposure", NumberRange::NonNegative(0.1), "s");
  m.edge_noise = cameras.Number("edge_noise", NumberRange::NonNegative(10.0), "px");
  m.false_blobs = cameras.Number("false_blobs", NumberRange::NonNegative(100.0));
  m.false_blob_min_radius =
      cameras.Number("false_blob_min_radius", NumberRange::NonNegative(100.0), "px");
  m.false_blob_max_radius =
      cameras.Number("false_blob_max_radius", NumberRange::NonNegative(100.0), "px");
  if (m.false_blob_min_radius > m.false_blob_max_radius) {
    throw core::ConfigError(cameras.path() +
                            ".false_blob_min_radius: expected at most false_blob_max_radius");
  }
  cameras.ExpectNoOtherKeys();
  return c;
}

void NormaliseRuns(std::vector<MaskRun>& runs) {
  std::sort(runs.begin(), runs.end(), [](const MaskRun& a, const MaskRun& b) {
    return a.row != b.row ? a.row < b.row : a.column < b.column;
  });
  std::size_t out = 0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (out > 0 && runs[out - 1].row == runs[i].row &&
        runs[i].column <= runs[out - 1].column + runs[out - 1].length) {
      const int end =
          std::max(runs[out - 1].column + runs[out - 1].length, runs[i].column + runs[i].length);
      runs[out - 1].length = static_cast<std::uint16_t>(end - runs[out - 1].column);
    } else {
      runs[out++] = runs[i];
    }
  }
  runs.resize(out);
}

CameraMaskRenderer::CameraMaskRenderer(std::vector<perception::CameraModel> cameras,
                                       const CameraMaskParams& params, std::uint64_t seed)
    : cameras_(std::move(cameras)), params_(params) {
  const auto valid = [](double x) { return std::isfinite(x) && x >= 0.0; };
  if (!valid(params.exposure) || !valid(params.edge_noise) || !valid(params.false_blobs) ||
      !valid(params.false_blob_min_radius) ||
      !(params.false_blob_max_radius >= params.false_blob_min_radius) ||
      !std::isfinite(params.false_blob_max_radius)) {
    throw std::invalid_argument(
        "camera masks: expected finite, non-negative parameters and false_blob_min_radius <= "
        "false_blob_max_radius");
  }
  const core::Rng root(seed);
  for (std::size_t k = 0; k < cameras_.size(); ++k)
    rngs_.push_back(root.Fork(kCameraMaskStream + k));
}

void CameraMaskRenderer::Render(std::size_t camera, const Eigen::Vector3d& p,
                                const Eigen::Vector3d& v, double radius,
                                const CameraOccluders& occluders, std::vector<MaskRun>& runs) {
  scratch_.clear();
  const perception::CameraModel& model = cameras_.at(camera);
  core::Rng& rng = rngs_[camera];
  RenderBall(model, rng, p, v, radius, occluders);
  RenderFalseBlobs(model, rng);
  NormaliseRuns(scratch_);
  runs.assign(scratch_.begin(), scratch_.end());
}

void CameraMaskRenderer::RenderBall(const perception::CameraModel& camera, core::Rng& rng,
                                    const Eigen::Vector3d& p, const Eigen::Vector3d& v,
                                    double radius, const CameraOccluders& occluders) {
  const Eigen::Vector3d a = p - 0.5 * params_.exposure * v;
  const Eigen::Vector3d b = p + 0.5 * params_.exposure * v;
  const auto outline_a = perception::ProjectBallOutline(camera, a, radius);
  const auto outline_b = perception::ProjectBallOutline(camera, b, radius);
  if (!outline_a || !outline_b) return;  // (not wholly in front of the camera)
  // The box of both ends' outlines, grown for the distortion's non-linearity across the ball
  // and for the edge noise.
  const double reach =
      1.25 * std::max(outline_a->major, outline_b->major) + 2.0 + kNoiseReach * params_.edge_noise;
  const perception::CameraCalibration& c = camera.calibration();
  // The box in doubles, clamped to the image before any conversion to int.
  const auto clamp = [](double x, int hi) {
    return static_cast<int>(std::clamp(x, 0.0, static_cast<double>(hi)));
  };
  const int first_column =
      clamp(std::floor(std::min(outline_a->pixel.x(), outline_b->pixel.x()) - reach), c.width - 1);
  const int last_column =
      clamp(std::ceil(std::max(outline_a->pixel.x(), outline_b->pixel.x()) + reach), c.width - 1);
  const int first_row =
      clamp(std::floor(std::min(outline_a->pixel.y(), outline_b->pixel.y()) - reach), c.height - 1);
  const int last_row =
      clamp(std::ceil(std::max(outline_a->pixel.y(), outline_b->pixel.y()) + reach), c.height - 1);
  if (!std::isfinite(reach)) return;
  const double focal = std::sqrt(c.camera_matrix(0, 0) * c.camera_matrix(1, 1));
  const Eigen::Vector3d& o = camera.centre();
  for (int row = first_row; row <= last_row; ++row) {
    for (int column = first_column; column <= last_column; ++column) {
      const Eigen::Vector3d d = camera.Ray(Eigen::Vector2d(column, row));
      double t = 0.0;
      const double distance = RaySegmentDistance(o, d, a, b, t);
      if (!(t > 0.0)) continue;
      // The pixel's signed distance inside the outline, in pixels at the ball's depth.
      const double inside = (radius - distance) * focal / t;
      if (inside < -kNoiseReach * params_.edge_noise - 1e-12) continue;
      if (inside < kNoiseReach * params_.edge_noise &&
          !(inside + params_.edge_noise * rng.Normal() > 0.0)) {
        continue;
      }
      if (!(distance < radius)) {
        // (a pixel just outside the outline, segmented as ball: its ray misses the ball, so it is
        // hidden only by what is in front of the ball's nearest point to it)
        if (Hidden(o, d, t, occluders)) continue;
      } else if (Hidden(o, d, t - std::sqrt(radius * radius - distance * distance), occluders)) {
        continue;
      }
      AddPixel(scratch_, row, column);
    }
  }
}

void CameraMaskRenderer::RenderFalseBlobs(const perception::CameraModel& camera, core::Rng& rng) {
  const perception::CameraCalibration& c = camera.calibration();
  const int count = params_.false_blobs > 0.0 ? Poisson(rng, params_.false_blobs) : 0;
  for (int k = 0; k < count; ++k) {
    const double u = rng.Uniform(0.0, c.width - 1.0);
    const double v = rng.Uniform(0.0, c.height - 1.0);
    const double mean_radius =
        rng.Uniform(params_.false_blob_min_radius, params_.false_blob_max_radius);
    const double ratio = rng.Uniform(1.0, 3.0);
    const double angle = rng.Uniform(0.0, M_PI);
    const double major = mean_radius * std::sqrt(ratio);
    const double minor = mean_radius / std::sqrt(ratio);
    const double cos_a = std::cos(angle);
    const double sin_a = std::sin(angle);
    const int first_row = std::max(0, static_cast<int>(std::floor(v - major)));
    const int last_row = std::min(c.height - 1, static_cast<int>(std::ceil(v + major)));
    const int first_column = std::max(0, static_cast<int>(std::floor(u - major)));
    const int last_column = std::min(c.width - 1, static_cast<int>(std::ceil(u + major)));
    for (int row = first_row; row <= last_row; ++row) {
      for (int column = first_column; column <= last_column; ++column) {
        const double x = column - u;
        const double y = row - v;
        const double along = cos_a * x + sin_a * y;
        const double across = -sin_a * x + cos_a * y;
        if (along * along / (major * major) + across * across / (minor * minor) <= 1.0) {
          AddPixel(scratch_, row, column);
        }
      }
    }
  }
}

}  // namespace ace::sim
