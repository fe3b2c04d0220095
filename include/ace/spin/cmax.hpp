// Contrast maximisation on the sphere (issue 5, deliverable 5): the spin w that, undoing the
// ball's rotation, brings a window's events back onto the few lines of the print that made
// them. Each event's ray is intersected with the ball (its centre from the tracker, radius
// 20 mm); the surface point is rotated by exp(-[w]x (t - t_ref)) to the reference time and
// voted (a quadratic B-spline over 3 x 3 cells) into an image of warped events on the ball's
// surface (a cube map); the objective is that image's sum of squares over the event count (its
// variance up to a constant). It is maximised over w in R^3 by Newton steps on an analytic
// gradient, coarse to fine, from an initial w (the previous estimate, or the fast estimator's). The
// covariance of w comes from the curvature of -log(objective) at the maximum (docs/spin.md).
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

namespace ace::spin {

// One stage of the coarse-to-fine search: the window's events within `rotation` of t_ref at the
// current spin (|w| |t - t_ref| <= rotation), at most `max_events` of them, on a cube map of
// `cells` per face. The last stage is the objective: its events give the estimate and the
// covariance.
struct CmaxStage {
  double rotation = std::numeric_limits<double>::infinity();  // [rad]
  int cells = 48;
  std::size_t max_events = 0;  // at most CmaxConfig::max_events; 0: that many
};

struct CmaxConfig {
  double ball_radius = 0.02;  // [m]
  // A stage's events are every n-th of those in its part of the window (evenly in time at a
  // steady event rate), at most this many.
  std::size_t max_events = 2000;
  std::size_t min_events = 200;  // fewer in the last stage: no estimate
  int max_iterations = 20;       // Newton steps per stage
  // A stage stops when a step moves its outermost events by less than this many cells.
  double step_tolerance = 0.1;
  // A relative error e of the spin misplaces an event by e times the rotation it has made since
  // t_ref, so in the first stage (within 0.8 rad, 24 cells of 1.7 mm) a start 17 % off (the
  // fast estimator's 10 % and 8 degrees) misplaces its outermost events by under two coarse
  // cells; each later one takes more rotation, and so more precision, on 0.83 mm cells. Sized on 46
  // rendered windows (docs/spin.md).
  std::vector<CmaxStage> stages = {{0.8, 24, 1000}, {2.0, 48, 1500}, {3.0, 48, 0}};
  // The estimate must sharpen the image: objective(w) >= min_contrast_gain x objective(0). On
  // rendered windows the gain was 4 to 11 with the print in view, under 1 with it hidden (the
  // ball's moving outline is sharpest unwarped).
  double min_contrast_gain = 2.0;
  // The Laplace approximation's scale: covariance = temperature x inverse curvature of
  // -log(objective) per event (calibrated on rendered windows, docs/spin.md).
  double temperature = 1.8;

  static constexpr double kAllEvents = std::numeric_limits<double>::infinity();
};

// One view's window: the events' rays (world, unit, from the camera's centre) and times, and the
// ball's centre over the window (constant velocity).
struct CmaxWindow {
  Eigen::Vector3d camera_centre = Eigen::Vector3d::Zero();
  double t_ref = 0.0;                                     // [s], the window's reference time
  Eigen::Vector3d ball_centre = Eigen::Vector3d::Zero();  // at t_ref, world
  Eigen::Vector3d ball_velocity = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> rays;
  std::vector<double> times;  // [s], one per ray
  // Where each ray starts, when the camera moves over the window (a GCS's virtual camera moves by
  // millimetres as its mirrors turn); empty: every ray starts at camera_centre.
  std::vector<Eigen::Vector3d> origins;
};

enum class CmaxStatus : std::uint8_t {
  kOk = 0,
  kTooFewEvents,  // fewer than min_events rays hit the ball
  kNoCurvature,   // the objective is flat or not a maximum there: no usable covariance
  kBadStart,      // the initial w is not finite
  kNoContrast,    // warping by w sharpens the image too little: no print in view (docs/spin.md)
};
const char* ToString(CmaxStatus status);

struct CmaxResult {
  CmaxStatus status = CmaxStatus::kTooFewEvents;
  Eigen::Vector3d w = Eigen::Vector3d::Zero();  // [rad/s], world
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity() * 1e6;
  double objective = 0.0;          // at w
  double initial_objective = 0.0;  // at the initial w
  double still_objective = 0.0;    // at w = 0: the events unwarped
  int iterations = 0;              // the solver's, over all stages
  int evaluations = 0;             // of the objective, with or without its gradient
  std::size_t events_used = 0;
  // Rays that missed the ball (background, noise, a bad centre), or with a non-finite ray or time.
  std::size_t events_off_ball = 0;
};

// The events of a window, prepared for the objective: each a unit vector from the ball's centre
// to where its ray meets the ball, and its time from t_ref.
struct CmaxPoints {
  std::vector<Eigen::Vector3d> surface;
  std::vector<double> dt;
  std::size_t off_ball = 0;
};

class CmaxEstimator {
 public:
  // Throws std::invalid_argument for a non-positive radius, cell count or event bounds, or no
  // stage.
  explicit CmaxEstimator(CmaxConfig config = {});

  // The window's events within half_length of t_ref (all of them by default), at most max_events
  // of them (every n-th), on the ball.
  CmaxPoints Prepare(const CmaxWindow& window,
                     double half_length = std::numeric_limits<double>::infinity()) const;
  // The objective at w: the last stage's image's sum of squares over the event count.
  double Objective(const CmaxPoints& points, const Eigen::Vector3d& w) const;
  // The objective's gradient with respect to w (analytic; for tests and tools).
  Eigen::Vector3d ObjectiveGradient(const CmaxPoints& points, const Eigen::Vector3d& w) const;
  CmaxResult Estimate(const CmaxWindow& window, const Eigen::Vector3d& initial_w) const;

  // For a caller that computes each event's ray: every how-many-th event of a window of `events`
  // spread evenly over `window_length` seconds is enough, at the spin `w`, for every stage to
  // keep twice the events it samples (at least 1). Building only those rays costs nothing in
  // accuracy; a 10 ms window at 100 rps holds some 60 000 events, of which CMax uses 2000.
  std::size_t EventStride(std::size_t events, double window_length, const Eigen::Vector3d& w) const;

  const CmaxConfig& config() const { return config_; }

 private:
  // True if every time is finite and none is earlier than the one before.
  static bool TimeOrdered(const CmaxWindow& window);
  CmaxPoints Sample(const CmaxWindow& window, double half_length, std::size_t max_events,
                    bool time_ordered) const;

  CmaxConfig config_;
};

}  // namespace ace::spin
