// A GCS event camera looking at the spinning ball (issue 5, deliverable 2, first part): the
// official-size ball with its printed logo, rendered analytically through a pinhole camera
// (ray against sphere, the surface point rotated into the ball's frame, the logo looked up
// there, Lambertian light), and the change-detection events an event camera makes of it: the
// log-intensity contrast-threshold model of ESIM and v2e, with per-pixel thresholds, a
// refractory period and background noise. docs/spin.md gives the model and its parameters.
//
// The camera may move between calls (a GCS's virtual camera as its mirrors turn: CameraView),
// and its lens may be out of focus (the blur circle, sampled by seven rays per pixel).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "ace/core/random.hpp"
#include "ace/perception/camera_model.hpp"
#include "ace/spin/event.hpp"

namespace ace::sim {

// The stream of GCS camera k's noise: core::Rng(seed).Fork(kEventCameraStream + k).
inline constexpr std::uint64_t kEventCameraStream = 200;

// The ball's printed face, in the ball's own frame (z through the logo's centre).
struct BallAppearance {
  double radius = 0.02;        // [m], the official 40 mm ball
  double ball_albedo = 0.85;   // the white (or orange) celluloid
  double print_albedo = 0.08;  // the logo's ink
  // The logo, around +z: a ring between these angles from its centre, and a bar across the
  // inside (|y| < logo_bar_half_width on the unit sphere), so that it is not symmetric about
  // its own axis. A smaller disc around -z stands for the print on the other side.
  double logo_inner_angle = 0.30;  // [rad]
  double logo_outer_angle = 0.45;  // [rad]: an 18 mm wide logo on the 40 mm ball
  double logo_bar_half_width = 0.05;
  double back_mark_angle = 0.20;  // [rad]
};

// The light and the background.
struct SceneLighting {
  double ambient = 0.35;
  double diffuse = 0.65;                                          // times max(0, n . toward_light)
  Eigen::Vector3d toward_light = Eigen::Vector3d(0.0, 0.0, 1.0);  // world, unit: from above
  double background = 0.05;  // the background's intensity (the hall behind the ball, dark)
};

struct EventCameraParams {
  // The sensor and its hardware crop (sensor pixels): IMX636 1280 x 720, centred 320 x 320.
  spin::SensorGeometry sensor{1280, 720};
  int crop_x = 480;
  int crop_y = 200;
  int crop_width = 320;
  int crop_height = 320;
  // The contrast-threshold model: an event each time a pixel's log intensity moves by its
  // threshold from the level of its last event. Each pixel's ON and OFF thresholds are drawn
  // once, normal around `threshold` (floored at min_threshold).
  double threshold = 0.25;
  double threshold_sigma = 0.03;
  double min_threshold = 0.05;
  // A pixel's events closer than this are lost. Short: a printed edge crossing a pixel makes
  // a burst of events (nine for the logo's contrast at the default threshold) within the few
  // microseconds the edge takes, and a long refractory period would keep one of them.
  std::int64_t refractory_us = 2;
  double noise_rate_hz = 0.1;  // background events per pixel and second (random polarity)
  // Log intensity is sampled at steps over which no surface point moves more than this many
  // pixels, and interpolated linearly in between to time each crossing (ESIM's scheme).
  double max_step_pixels = 0.5;
  double max_step_us = 50.0;
};

// The ball over a short window: constant velocity and angular velocity (over the 15 ms of a
// spin window gravity moves it by 1 mm and drag changes its speed by under 1 %).
struct BallMotion {
  double t0 = 0.0;                                             // [s]
  Eigen::Vector3d p0 = Eigen::Vector3d::Zero();                // centre at t0, world [m]
  Eigen::Vector3d v = Eigen::Vector3d::Zero();                 // world [m/s]
  Eigen::Matrix3d orientation0 = Eigen::Matrix3d::Identity();  // ball frame to world at t0
  Eigen::Vector3d w = Eigen::Vector3d::Zero();                 // spin, world [rad/s]

  Eigen::Vector3d Position(double t) const { return p0 + v * (t - t0); }
  Eigen::Matrix3d Orientation(double t) const;
};

// The ball's printed face: the albedo at a point of its surface, given by the unit normal
// there in the ball's frame.
class PrintedFace {
 public:
  explicit PrintedFace(const BallAppearance& appearance);
  double Albedo(const Eigen::Vector3d& normal_in_ball) const;

 private:
  BallAppearance appearance_;
  double cos_inner_;  // the logo's angles as cosines, for a test on the normal's z
  double cos_outer_;
  double cos_back_;
};

// A GCS camera looking straight at `target` along world +y from `distance` before it, level, a
// pinhole of `focal_px` on the whole sensor: the camera of `ace-tool events render`, the
// benchmarks and the tests. A unit's view through its mirrors is spin::VirtualCamera.
perception::CameraCalibration StraightOnGcsCamera(const Eigen::Vector3d& target, double distance,
                                                  double focal_px,
                                                  spin::SensorGeometry sensor = {});

// Where the camera is and how sharp it sees: its pose in the world and the diameter of the
// defocus blur circle (spin::DefocusBlurPx; 0: in focus).
struct CameraView {
  Eigen::Matrix3d world_from_camera = Eigen::Matrix3d::Identity();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // world [m]
  double blur_px = 0.0;                              // [px]
};
// The view of a calibrated camera (its extrinsics), with a blur.
CameraView ViewOf(const perception::CameraCalibration& camera, double blur_px = 0.0);

// Renders one GCS camera's events, window after window of one continuous stream: each pixel
// keeps its reference level, its last event time and its thresholds between calls. Not
// thread-safe. Event times are microseconds of the simulation's clock (t = 0 is 0 us).
class EventCameraRenderer {
 public:
  // `camera` is the camera's calibration on the full sensor (its size must be the sensor's): its
  // intrinsics for good, its pose the view until Render is given another. Throws
  // std::invalid_argument for a crop off the sensor or parameters out of range.
  EventCameraRenderer(const perception::CameraCalibration& camera, const EventCameraParams& params,
                      const BallAppearance& appearance, const SceneLighting& lighting,
                      std::uint64_t seed);

  // Appends the events of [t_begin, t_end) seconds to `out`, in time order (and by row and
  // column within a microsecond of one sampling step). The first call only sets each pixel's
  // reference level at t_begin (a camera that has been looking at the scene); later calls must
  // continue where the previous one ended (std::invalid_argument otherwise).
  void Render(const BallMotion& motion, double t_begin, double t_end,
              std::vector<spin::Event>& out);
  // The same with the camera moving: from the view the previous call ended at (the first call:
  // `view_at_end` throughout) to `view_at_end` at t_end, its centre and blur linearly, its
  // rotation by slerp. Keep each call short against the mirrors' motion (a GCS command period).
  void Render(const BallMotion& motion, const CameraView& view_at_end, double t_begin, double t_end,
              std::vector<spin::Event>& out);

  // The crop's log intensity at time t seen from the current view, row-major (for tests and
  // pictures).
  std::vector<double> LogIntensity(const BallMotion& motion, double t) const;

  std::uint64_t steps() const { return steps_; }
  std::uint64_t refractory_losses() const { return refractory_losses_; }

 private:
  struct Disc {  // the ball's image in the crop (pixels), a bound
    double u = 0.0;
    double v = 0.0;
    double radius = -1.0;  // < 0: not in front of the camera
  };
  // The scene at one instant in the camera's frame: the ball's centre, the rotation from the
  // camera's frame to the ball's, the light, the blur.
  struct Scene {
    Eigen::Vector3d centre;
    Eigen::Matrix3d ball_from_camera;
    Eigen::Vector3d toward_light;
    double blur_px = 0.0;
  };
  // The camera over one call: from one view to the next.
  class CameraPath {
   public:
    CameraPath(const CameraView& begin, const CameraView& end, double t_begin, double t_end);
    CameraView At(double t) const;
    Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  // world [rad/s]
    Eigen::Vector3d centre_velocity = Eigen::Vector3d::Zero();   // world [m/s]

   private:
    CameraView begin_, end_;
    Eigen::Quaterniond q_begin_, q_end_;
    double t_begin_ = 0.0;
    double duration_ = 0.0;
  };
  Scene SceneAt(const BallMotion& motion, const CameraView& view, double t) const;
  Disc ImageDisc(const Scene& scene) const;
  double RayIntensity(const Eigen::Vector3d& ray, const Scene& scene) const;  // linear
  double PixelLogIntensity(std::size_t pixel, const Scene& scene) const;
  double BlurredLogIntensity(const Eigen::Vector3d& ray, const Scene& scene) const;
  // The longest step at time t: no point of the ball's image moves more than max_step_pixels.
  double StepSeconds(const BallMotion& motion, const CameraPath& path, double t) const;
  void Emit(std::size_t pixel, double t_us, std::uint8_t polarity,
            std::vector<spin::Event>& step_events);

  perception::CameraModel intrinsics_;  // the camera at the origin of its own frame
  CameraView view_;                     // where the last call ended
  EventCameraParams params_;
  BallAppearance appearance_;
  PrintedFace face_;
  SceneLighting lighting_;
  core::Rng rng_;
  double focal_px_ = 0.0;
  double log_background_ = 0.0;
  std::vector<Eigen::Vector3d> rays_;  // per crop pixel, camera frame, unit
  std::vector<double> level_;          // per pixel: log intensity at the last sample
  std::vector<double> reference_;      // per pixel: the level of its last event
  std::vector<double> on_threshold_;
  std::vector<double> off_threshold_;
  std::vector<double> last_event_us_;
  bool started_ = false;
  double t_ = 0.0;              // where the stream is [s]
  double next_noise_us_ = 0.0;  // the next background event's time
  Disc previous_disc_;
  std::uint64_t steps_ = 0;
  std::uint64_t refractory_losses_ = 0;
};

}  // namespace ace::sim
