#include "ace/sim/event_camera.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <tuple>

namespace ace::sim {
namespace {

// Intensities are relative (1: a white surface in full light); the log is taken of intensity
// plus this, as v2e does, so that black stays finite.
constexpr double kLogEpsilon = 1e-3;

void Require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("event camera: " + what);
}

}  // namespace

Eigen::Matrix3d BallMotion::Orientation(double t) const {
  const double rate = w.norm();
  if (rate == 0.0) return orientation0;
  return Eigen::AngleAxisd(rate * (t - t0), w / rate).toRotationMatrix() * orientation0;
}

PrintedFace::PrintedFace(const BallAppearance& appearance)
    : appearance_(appearance),
      cos_inner_(std::cos(appearance.logo_inner_angle)),
      cos_outer_(std::cos(appearance.logo_outer_angle)),
      cos_back_(std::cos(appearance.back_mark_angle)) {}

double PrintedFace::Albedo(const Eigen::Vector3d& n) const {
  if (n.z() > cos_outer_) {
    const bool ring = n.z() <= cos_inner_;
    const bool bar = std::abs(n.y()) < appearance_.logo_bar_half_width;
    return ring || bar ? appearance_.print_albedo : appearance_.ball_albedo;
  }
  return -n.z() > cos_back_ ? appearance_.print_albedo : appearance_.ball_albedo;
}

perception::CameraCalibration StraightOnGcsCamera(const Eigen::Vector3d& target, double distance,
                                                  double focal_px, spin::SensorGeometry sensor) {
  perception::CameraCalibration camera;
  camera.width = sensor.width;
  camera.height = sensor.height;
  camera.camera_matrix << focal_px, 0, (sensor.width - 1) / 2.0, 0, focal_px,
      (sensor.height - 1) / 2.0, 0, 0, 1;
  const Eigen::Vector3d centre = target - Eigen::Vector3d(0.0, distance, 0.0);
  camera.rotation = perception::LookAtRotation(centre, target);
  camera.translation = -camera.rotation * centre;
  return camera;
}

CameraView ViewOf(const perception::CameraCalibration& camera, double blur_px) {
  CameraView view;
  view.world_from_camera = camera.rotation.transpose();
  view.centre = -camera.rotation.transpose() * camera.translation;
  view.blur_px = blur_px;
  return view;
}

namespace {

perception::CameraCalibration AtOrigin(perception::CameraCalibration camera) {
  camera.rotation.setIdentity();
  camera.translation.setZero();
  return camera;
}

// The blur circle sampled by seven rays: its centre and six around it at the radius that halves
// the area of the outer six-sevenths (each ray stands for a seventh of the circle).
constexpr int kBlurRays = 7;
constexpr double kBlurRingRadius = 0.756;  // of the circle's radius: sqrt((1/7 + 1) / 2)
constexpr double kHalfRoot3 = 0.8660254037844386;
constexpr double kRingCos[kBlurRays - 1] = {1.0, 0.5, -0.5, -1.0, -0.5, 0.5};  // every 60 degrees
constexpr double kRingSin[kBlurRays - 1] = {0.0, kHalfRoot3,  kHalfRoot3,
                                            0.0, -kHalfRoot3, -kHalfRoot3};
// Below this diameter one ray per pixel: the blur is within the interpolation's own error.
// Above it the seven rays sample a circle smaller by as much, so that the level is continuous
// where the lens's blur crosses it (a jump would make events at the limb).
constexpr double kMinBlurPx = 0.5;

}  // namespace

EventCameraRenderer::EventCameraRenderer(const perception::CameraCalibration& camera,
                                         const EventCameraParams& params,
                                         const BallAppearance& appearance,
                                         const SceneLighting& lighting, std::uint64_t seed)
    : intrinsics_(AtOrigin(camera)),
      view_(ViewOf(camera)),
      params_(params),
      appearance_(appearance),
      face_(appearance),
      lighting_(lighting),
      rng_(seed) {
  const EventCameraParams& p = params_;
  Require(camera.width == p.sensor.width && camera.height == p.sensor.height,
          "the camera's image is not the sensor's size");
  Require(p.crop_width > 0 && p.crop_height > 0 && p.crop_x >= 0 && p.crop_y >= 0 &&
              p.crop_x + p.crop_width <= p.sensor.width &&
              p.crop_y + p.crop_height <= p.sensor.height,
          "the crop is empty or off the sensor");
  Require(p.threshold > 0.0 && p.min_threshold > 0.0 && p.threshold_sigma >= 0.0,
          "thresholds must be positive (sigma >= 0)");
  Require(p.refractory_us >= 0 && p.noise_rate_hz >= 0.0, "refractory and noise must be >= 0");
  Require(p.max_step_pixels > 0.0 && p.max_step_us >= 1.0, "the step bounds must be positive");
  Require(appearance.radius > 0.0 && appearance.ball_albedo > 0.0 && appearance.print_albedo > 0.0,
          "the ball's radius and albedos must be positive");
  Require(std::abs(lighting.toward_light.norm() - 1.0) < 1e-9,
          "toward_light must be a unit vector");
  focal_px_ = camera.camera_matrix(0, 0);
  log_background_ = std::log(lighting.background + kLogEpsilon);

  const auto pixels =
      static_cast<std::size_t>(p.crop_width) * static_cast<std::size_t>(p.crop_height);
  rays_.reserve(pixels);
  for (int y = 0; y < p.crop_height; ++y) {
    for (int x = 0; x < p.crop_width; ++x) {
      rays_.push_back(intrinsics_.Ray(Eigen::Vector2d(p.crop_x + x, p.crop_y + y)));
    }
  }
  const auto draw = [&] {
    return std::max(p.min_threshold, rng_.Normal(p.threshold, p.threshold_sigma));
  };
  on_threshold_.resize(pixels);
  off_threshold_.resize(pixels);
  for (std::size_t i = 0; i < pixels; ++i) {
    on_threshold_[i] = draw();
    off_threshold_[i] = draw();
  }
  level_.assign(pixels, log_background_);
  reference_.assign(pixels, log_background_);
  last_event_us_.assign(pixels, -std::numeric_limits<double>::infinity());
}

EventCameraRenderer::Scene EventCameraRenderer::SceneAt(const BallMotion& motion,
                                                        const CameraView& view, double t) const {
  const Eigen::Matrix3d& r = view.world_from_camera;
  Scene scene;
  scene.centre = r.transpose() * (motion.Position(t) - view.centre);
  scene.ball_from_camera = motion.Orientation(t).transpose() * r;
  scene.toward_light = r.transpose() * lighting_.toward_light;
  scene.blur_px = view.blur_px;
  return scene;
}

EventCameraRenderer::Disc EventCameraRenderer::ImageDisc(const Scene& scene) const {
  Disc disc;
  const double distance = scene.centre.norm();
  const std::optional<Eigen::Vector2d> pixel = intrinsics_.Project(scene.centre);
  if (!pixel || distance <= appearance_.radius) return disc;
  disc.u = pixel->x() - params_.crop_x;
  disc.v = pixel->y() - params_.crop_y;
  // The limb's angular radius through the focal length, widened for the stretch off the axis
  // (a telephoto's few degrees), the blur circle and a pixel and a half so that no touched
  // pixel is missed.
  disc.radius = focal_px_ * std::tan(std::asin(appearance_.radius / distance)) * 1.05 +
                0.5 * scene.blur_px + 1.5;
  return disc;
}

double EventCameraRenderer::RayIntensity(const Eigen::Vector3d& d, const Scene& scene) const {
  const Eigen::Vector3d& oc = scene.centre;
  const double b = d.dot(oc);
  const double r = appearance_.radius;
  const double discriminant = b * b - (oc.squaredNorm() - r * r);
  if (discriminant < 0.0 || b <= 0.0) return lighting_.background;
  const double s = b - std::sqrt(discriminant);  // the first hit along the ray
  const Eigen::Vector3d n = (d * s - oc) / r;    // the surface normal there, camera frame
  const double albedo = face_.Albedo(scene.ball_from_camera * n);
  const double shade =
      lighting_.ambient + lighting_.diffuse * std::max(0.0, n.dot(scene.toward_light));
  return albedo * shade;
}

double EventCameraRenderer::PixelLogIntensity(std::size_t pixel, const Scene& scene) const {
  if (scene.blur_px >= kMinBlurPx) return BlurredLogIntensity(rays_[pixel], scene);
  const double intensity = RayIntensity(rays_[pixel], scene);
  // (the background's log is kept: the pixels around the limb miss the ball at most steps)
  return intensity == lighting_.background ? log_background_ : std::log(intensity + kLogEpsilon);
}

double EventCameraRenderer::BlurredLogIntensity(const Eigen::Vector3d& d,
                                                const Scene& scene) const {
  // The mean intensity over the blur circle, by rays through points of the image plane around
  // the pixel's.
  const Eigen::Matrix3d& k = intrinsics_.calibration().camera_matrix;
  const double ring = kBlurRingRadius * 0.5 * (scene.blur_px - kMinBlurPx);
  const Eigen::Vector2d plane(d.x() / d.z(), d.y() / d.z());
  double sum = RayIntensity(d, scene);
  for (int j = 0; j < kBlurRays - 1; ++j) {
    const Eigen::Vector3d ray(plane.x() + ring * kRingCos[j] / k(0, 0),
                              plane.y() + ring * kRingSin[j] / k(1, 1), 1.0);
    sum += RayIntensity(ray.normalized(), scene);
  }
  return std::log(sum / kBlurRays + kLogEpsilon);
}

double EventCameraRenderer::StepSeconds(const BallMotion& motion, const CameraPath& path,
                                        double t) const {
  const CameraView view = path.At(t);
  const Eigen::Matrix3d& r = view.world_from_camera;
  const Eigen::Vector3d centre = r.transpose() * (motion.Position(t) - view.centre);
  const double distance = std::max(centre.norm(), appearance_.radius);
  const Eigen::Vector3d along = centre / distance;
  // The ball's centre as the camera sees it move (a camera that follows the ball sees it slow).
  const Eigen::Vector3d omega = r.transpose() * path.angular_velocity;
  const Eigen::Vector3d v = r.transpose() * (motion.v - path.centre_velocity) - omega.cross(centre);
  const double radial = std::abs(v.dot(along));
  const double across = (v - v.dot(along) * along).norm();
  // The fastest image motion of a surface point: the centre's across the line of sight, the
  // spin at the limb, the image growing as the ball comes closer, and the image turning about
  // the centre with the camera.
  const double rim = appearance_.radius / distance;
  const double speed_px = (across + motion.w.norm() * appearance_.radius + radial * rim +
                           omega.norm() * appearance_.radius) *
                          focal_px_ / distance;
  const double max_step = params_.max_step_us * 1e-6;
  if (speed_px <= 0.0) return max_step;
  return std::clamp(params_.max_step_pixels / speed_px, 1e-6, max_step);
}

EventCameraRenderer::CameraPath::CameraPath(const CameraView& begin, const CameraView& end,
                                            double t_begin, double t_end)
    : begin_(begin),
      end_(end),
      q_begin_(begin.world_from_camera),
      q_end_(end.world_from_camera),
      t_begin_(t_begin),
      duration_(t_end - t_begin) {
  if (duration_ > 0.0) {
    const Eigen::AngleAxisd turn(end.world_from_camera * begin.world_from_camera.transpose());
    angular_velocity = turn.axis() * (turn.angle() / duration_);
    centre_velocity = (end.centre - begin.centre) / duration_;
  }
}

CameraView EventCameraRenderer::CameraPath::At(double t) const {
  if (duration_ <= 0.0) return end_;
  const double a = std::clamp((t - t_begin_) / duration_, 0.0, 1.0);
  CameraView view;
  view.world_from_camera = q_begin_.slerp(a, q_end_).toRotationMatrix();
  view.centre = begin_.centre + a * (end_.centre - begin_.centre);
  view.blur_px = begin_.blur_px + a * (end_.blur_px - begin_.blur_px);
  return view;
}

void EventCameraRenderer::Emit(std::size_t pixel, double t_us, std::uint8_t polarity,
                               std::vector<spin::Event>& step_events) {
  if (t_us - last_event_us_[pixel] < static_cast<double>(params_.refractory_us)) {
    ++refractory_losses_;
    return;
  }
  last_event_us_[pixel] = t_us;
  const auto width = static_cast<std::size_t>(params_.crop_width);
  step_events.push_back(spin::Event{static_cast<std::int64_t>(std::floor(t_us)),
                                    static_cast<std::uint16_t>(params_.crop_x + pixel % width),
                                    static_cast<std::uint16_t>(params_.crop_y + pixel / width),
                                    polarity});
}

std::vector<double> EventCameraRenderer::LogIntensity(const BallMotion& motion, double t) const {
  const Scene scene = SceneAt(motion, view_, t);
  std::vector<double> image(rays_.size());
  for (std::size_t i = 0; i < rays_.size(); ++i)
    image[i] = PixelLogIntensity(i, scene);
  return image;
}

void EventCameraRenderer::Render(const BallMotion& motion, double t_begin, double t_end,
                                 std::vector<spin::Event>& out) {
  Render(motion, view_, t_begin, t_end, out);
}

void EventCameraRenderer::Render(const BallMotion& motion, const CameraView& view_at_end,
                                 double t_begin, double t_end, std::vector<spin::Event>& out) {
  const double noise_rate_per_us =
      params_.noise_rate_hz * static_cast<double>(rays_.size()) * 1e-6;  // the whole crop's
  const auto next_noise_gap_us = [&] {
    return noise_rate_per_us > 0.0 ? -std::log(1.0 - rng_.Uniform()) / noise_rate_per_us
                                   : std::numeric_limits<double>::infinity();
  };
  if (!started_) {
    view_ = view_at_end;
    level_ = LogIntensity(motion, t_begin);
    reference_ = level_;
    t_ = t_begin;
    previous_disc_ = ImageDisc(SceneAt(motion, view_, t_begin));
    next_noise_us_ = t_begin * 1e6 + next_noise_gap_us();
    started_ = true;
  } else if (std::abs(t_begin - t_) > 1e-12) {
    throw std::invalid_argument("event camera: a window from " + std::to_string(t_begin) +
                                " s does not continue the stream at " + std::to_string(t_) + " s");
  }
  const CameraPath path(view_, view_at_end, t_begin, t_end);
  const int width = params_.crop_width;
  const int height = params_.crop_height;
  std::vector<spin::Event> step_events;
  while (t_ < t_end) {
    const double t1 = std::min(t_end, t_ + StepSeconds(motion, path, t_));
    const double ta_us = t_ * 1e6;
    const double tb_us = t1 * 1e6;
    const Scene scene = SceneAt(motion, path.At(t1), t1);
    const Disc disc = ImageDisc(scene);
    step_events.clear();

    // Only pixels the ball covers now or covered at the last sample can have changed.
    const auto inside = [](const Disc& d, int x, int y) {
      const double du = x - d.u;
      const double dv = y - d.v;
      return d.radius >= 0.0 && du * du + dv * dv <= d.radius * d.radius;
    };
    int x0 = width, x1 = -1, y0 = height, y1 = -1;
    for (const Disc* d : {static_cast<const Disc*>(&previous_disc_), &disc}) {
      if (d->radius < 0.0) continue;
      x0 = std::min(x0, std::max(0, static_cast<int>(std::floor(d->u - d->radius))));
      x1 = std::max(x1, std::min(width - 1, static_cast<int>(std::ceil(d->u + d->radius))));
      y0 = std::min(y0, std::max(0, static_cast<int>(std::floor(d->v - d->radius))));
      y1 = std::max(y1, std::min(height - 1, static_cast<int>(std::ceil(d->v + d->radius))));
    }
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        if (!inside(previous_disc_, x, y) && !inside(disc, x, y)) continue;
        const std::size_t i = static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                              static_cast<std::size_t>(x);
        const double before = level_[i];
        const double after = PixelLogIntensity(i, scene);
        level_[i] = after;
        // Each threshold crossing of the level, timed by linear interpolation over the step.
        double& reference = reference_[i];
        const auto time_of = [&](double level) {
          return ta_us +
                 (tb_us - ta_us) * std::clamp((level - before) / (after - before), 0.0, 1.0);
        };
        if (after > before) {
          while (after - reference >= on_threshold_[i]) {
            reference += on_threshold_[i];
            Emit(i, time_of(reference), 1, step_events);
          }
        } else if (after < before) {
          while (reference - after >= off_threshold_[i]) {
            reference -= off_threshold_[i];
            Emit(i, time_of(reference), 0, step_events);
          }
        }
      }
    }
    while (next_noise_us_ < tb_us) {
      const auto pixel =
          static_cast<std::size_t>(rng_.Uniform() * static_cast<double>(rays_.size()));
      const auto polarity = static_cast<std::uint8_t>(rng_.Bernoulli(0.5) ? 1 : 0);
      Emit(std::min(pixel, rays_.size() - 1), next_noise_us_, polarity, step_events);
      next_noise_us_ += next_noise_gap_us();
    }
    std::sort(step_events.begin(), step_events.end(),
              [](const spin::Event& a, const spin::Event& b) {
                return std::tie(a.t_us, a.y, a.x) < std::tie(b.t_us, b.y, b.x);
              });
    out.insert(out.end(), step_events.begin(), step_events.end());
    previous_disc_ = disc;
    t_ = t1;
    ++steps_;
  }
  view_ = path.At(t_end);
}

}  // namespace ace::sim
