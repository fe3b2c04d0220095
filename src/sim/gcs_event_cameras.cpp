#include "ace/sim/gcs_event_cameras.hpp"

#include <cmath>

#include <Eigen/Geometry>

#include "ace/sim/episode.hpp"

namespace ace::sim {

EventCamerasConfig ParseEventCamerasConfig(const core::ConfigNode& node) {
  using core::NumberRange;
  EventCamerasConfig c;
  EventCameraParams& p = c.camera;
  p.threshold = node.Number("threshold", NumberRange::Positive(5.0));
  p.threshold_sigma = node.Number("threshold_sigma", NumberRange::NonNegative(1.0));
  p.min_threshold = node.Number("min_threshold", NumberRange::Positive(5.0));
  p.refractory_us = node.Integer("refractory_us", 0, 100000);
  p.noise_rate_hz = node.Number("noise_rate", NumberRange::NonNegative(1e4), "Hz");
  node.ExpectNoOtherKeys();
  return c;
}

struct GcsEventCameras::Unit {
  Unit(const spin::GcsGeometry& gcs, const spin::GazeConfig& gaze) : controller(gcs, gaze) {}
  spin::GazeController controller;
  std::unique_ptr<SimulatedGcsOptics> optics;
  std::unique_ptr<EventCameraRenderer> renderer;
};

namespace {

// A rotation drawn uniformly: a unit quaternion of four normal components.
Eigen::Matrix3d RandomOrientation(core::Rng& rng) {
  Eigen::Quaterniond q;
  do {
    q = Eigen::Quaterniond(rng.Normal(), rng.Normal(), rng.Normal(), rng.Normal());
  } while (q.norm() < 1e-6);
  return q.normalized().toRotationMatrix();
}

}  // namespace

GcsEventCameras::GcsEventCameras(const spin::GazeConfig& gaze, const EventCamerasConfig& cameras,
                                 const physics::PhysicsParams& physics,
                                 const perception::BallTrackerSettings& tracker, double period,
                                 double position_noise_std, std::uint64_t seed)
    : gaze_(gaze),
      cameras_(cameras),
      tracker_(physics, tracker),
      period_(period),
      position_variance_(position_noise_std * position_noise_std),
      steps_per_command_(CommandPeriodsIn(1.0 / gaze.rate_hz, period, "gcs.rate_hz")),
      orientation_rng_(core::Rng(seed).Fork(kBallOrientationStream)) {
  cameras_.appearance.radius = physics.ball.radius;
  const core::Rng root(seed);
  for (std::size_t k = 0; k < gaze_.systems.size(); ++k) {
    auto unit = std::make_unique<Unit>(gaze_.systems[k], gaze_);
    // The mirrors start where the unit's first command (the home point) puts them.
    const spin::GazeCommand home = unit->controller.Update(0.0, tracker_);
    unit->optics = std::make_unique<SimulatedGcsOptics>(gaze_.systems[k], home.state, 0.0);
    const EventCameraParams& p = cameras_.camera;
    unit->renderer = std::make_unique<EventCameraRenderer>(
        spin::VirtualCamera(gaze_.systems[k], home.state, p.sensor.width, p.sensor.height), p,
        cameras_.appearance, cameras_.lighting, root.Fork(kEventCameraStream + k).seed());
    units_.push_back(std::move(unit));
  }
}

GcsEventCameras::~GcsEventCameras() = default;

void GcsEventCameras::OnBallPosition(const BallPositionMeasurement& m) {
  tracker_.Update(m.capture_time, m.p, Eigen::Matrix3d::Identity() * position_variance_);
}

void GcsEventCameras::OnSpin(const SpinMeasurement& m) {
  tracker_.SetSpin(m.w);
}

void GcsEventCameras::OnBallReset() {
  reset_ = true;
}

void GcsEventCameras::Step(double t, const physics::BallState& ball,
                           std::vector<GcsUnitStep>& out) {
  out.resize(units_.size());
  for (GcsUnitStep& s : out) {
    s.events.clear();
    s.commanded = false;
  }
  const EventCameraParams& p = cameras_.camera;
  if (!started_) orientation_ = RandomOrientation(orientation_rng_);
  BallMotion motion;
  motion.t0 = started_ ? t_ : t;
  motion.orientation0 = orientation_;
  if (!started_) {
    motion.p0 = ball.p;  // (the first call only starts the cameras)
  } else if (reset_) {
    // Up to the new episode the old ball lies where its flight ended; the new one appears at t
    // (its first step's events are its appearance).
    motion.p0 = ball_.p;
  } else {
    motion.p0 = ball_.p;
    motion.v = t > t_ ? Eigen::Vector3d((ball.p - ball_.p) / (t - t_)) : ball_.v;
    motion.w = ball_.w;
  }
  // In steps of the simulation's period at most, so that the cameras follow the mirrors as
  // they move (the pause between episodes is one call).
  for (std::size_t k = 0; k < units_.size(); ++k) {
    Unit& u = *units_[k];
    for (double from = motion.t0;;) {
      const double to = t - from > 1.5 * period_ ? from + period_ : t;
      u.optics->Advance(to);
      const perception::CameraCalibration camera = spin::VirtualCamera(
          u.optics->geometry(), u.optics->state(), p.sensor.width, p.sensor.height);
      u.renderer->Render(motion, ViewOf(camera, u.optics->DefocusPx(motion.Position(to))), from, to,
                         out[k].events);
      if (to >= t) break;
      from = to;
    }
  }
  if (reset_ && started_) {
    orientation_ = RandomOrientation(orientation_rng_);  // the new ball's print
  } else {
    // Re-orthonormalised each step: the products of many small rotations drift.
    orientation_ = Eigen::Quaterniond(motion.Orientation(t)).normalized().toRotationMatrix();
  }
  started_ = true;
  reset_ = false;
  t_ = t;
  ball_ = ball;

  // Commands on the gaze rate's grid of the simulator's clock, once each (a truth time may be
  // reported twice, when an episode starts where the last ended).
  const std::int64_t step = std::llround(t / period_);
  if (step % steps_per_command_ != 0 || step <= last_command_step_) return;
  last_command_step_ = step;
  for (std::size_t k = 0; k < units_.size(); ++k) {
    Unit& u = *units_[k];
    GcsUnitStep& s = out[k];
    s.commanded = true;
    s.state = u.optics->state();
    s.tracking_error_px = u.optics->TrackingErrorPx(ball.p);
    s.blur_px = u.optics->DefocusPx(ball.p);
    s.command = u.controller.Update(t, tracker_);
    u.optics->Send(s.command);
  }
}

}  // namespace ace::sim
