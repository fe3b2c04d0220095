#include "ace/spin/gaze.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

#include <Eigen/Geometry>

namespace ace::spin {
namespace {

using core::NumberRange;

Eigen::Vector3d ToEigen(const std::array<double, 3>& a) {
  return {a[0], a[1], a[2]};
}

// x mirrored in the plane through `pivot` with unit normal n.
Eigen::Vector3d Reflect(const Eigen::Vector3d& x, const Eigen::Vector3d& pivot,
                        const Eigen::Vector3d& n) {
  return x - 2.0 * n.dot(x - pivot) * n;
}

// The image of x through both mirrors, as the camera sees it: the light meets mirror[1] first.
Eigen::Vector3d VirtualImage(const GcsGeometry& gcs, const GcsState& state,
                             const Eigen::Vector3d& x) {
  const Mirror& m0 = gcs.mirrors[0];
  const Mirror& m1 = gcs.mirrors[1];
  const Eigen::Vector3d after_1 = Reflect(x, m1.pivot, m1.Normal(state.mirror[1]));
  return Reflect(after_1, m0.pivot, m0.Normal(state.mirror[0]));
}

AxisDynamics ReadAxis(const core::ConfigNode& node, double min, double max,
                      std::string_view rate_unit) {
  AxisDynamics a;
  a.min = min;
  a.max = max;
  a.max_rate = node.Number("max_rate", NumberRange::Positive(1e6), rate_unit);
  a.bandwidth_hz = node.Number("bandwidth", NumberRange::Positive(1e5), "Hz");
  a.latency = node.Number("latency", NumberRange::NonNegative(0.1), "s");
  return a;
}

}  // namespace

double AxisDynamics::TimeConstant() const {
  return 1.0 / (2.0 * std::numbers::pi * bandwidth_hz);
}

Eigen::Vector3d Mirror::Normal(double angle) const {
  return Eigen::AngleAxisd(angle, axis) * normal_at_zero;
}

GcsGeometry MakeGalvoGcs(std::string name, const Eigen::Vector3d& aperture,
                         const Eigen::Vector3d& boresight, double camera_to_mirror,
                         double mirror_spacing) {
  // The unit's frame: z along the boresight, x horizontal, y = z x x. The camera looks along +x
  // at mirror[0], which sends the line of sight along +y to mirror[1] (the aperture), which sends
  // it out along +z: an XY galvo pair, mirror[0] turning about z, mirror[1] about x.
  const Eigen::Vector3d z = boresight.normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  GcsGeometry g;
  g.name = std::move(name);
  g.boresight = z;
  g.mirrors[1].pivot = aperture;
  g.mirrors[1].axis = x;
  g.mirrors[1].normal_at_zero = (z - y).normalized();
  g.mirrors[0].pivot = aperture - mirror_spacing * y;
  g.mirrors[0].axis = z;
  g.mirrors[0].normal_at_zero = (y - x).normalized();
  g.camera_centre = g.mirrors[0].pivot - camera_to_mirror * x;
  g.world_from_camera.col(0) = y;
  g.world_from_camera.col(1) = z;
  g.world_from_camera.col(2) = x;
  return g;
}

GazeConfig ParseGazeConfig(const core::ConfigNode& gcs) {
  GazeConfig c;
  c.rate_hz = gcs.Number("rate_hz", NumberRange::Closed(1.0, 10000.0), "Hz");
  c.home_point = ToEigen(gcs.Vector3("home_point", NumberRange::Closed(-20.0, 20.0), "m"));
  c.compensate_delay = gcs.Bool("compensate_delay");
  const double focal_px = gcs.Number("focal_px", NumberRange::Positive(1e6), "px");
  const double pupil = gcs.Number("entrance_pupil", NumberRange::Positive(1.0), "m");
  const double camera_to_mirror = gcs.Number("camera_to_mirror", NumberRange::Positive(1.0), "m");
  const double spacing = gcs.Number("mirror_spacing", NumberRange::Positive(1.0), "m");

  const core::ConfigNode mirror = gcs.Child("mirror");
  const double command_timeout = gcs.Number("command_timeout", NumberRange::Positive(1.0), "s");
  if (command_timeout < 1.0 / c.rate_hz)
    throw core::ConfigError(gcs.path() +
                            ".command_timeout: expected at least one command period (" +
                            std::to_string(1.0 / c.rate_hz) +
                            " s at rate_hz), or the units stop ramping between commands");
  const double limit =
      mirror.Number("limit", NumberRange{0.0, std::numbers::pi / 4.0, true, false}, "rad");
  const AxisDynamics mirror_axis = ReadAxis(mirror, -limit, limit, "rad/s");
  mirror.ExpectNoOtherKeys();

  const core::ConfigNode lens = gcs.Child("lens");
  const double min_focus = lens.Number("min_focus", NumberRange::NonNegative(100.0), "1/m");
  const double max_focus = lens.Number("max_focus", NumberRange::Positive(100.0), "1/m");
  if (max_focus <= min_focus)
    throw core::ConfigError(lens.path() + ".max_focus: expected more than min_focus (" +
                            std::to_string(min_focus) + ")");
  const AxisDynamics focus_axis = ReadAxis(lens, min_focus, max_focus, "1/(m s)");
  lens.ExpectNoOtherKeys();

  const core::ConfigNode units = gcs.Child("units");
  for (const std::string& name : units.Keys()) {
    const core::ConfigNode unit = units.Child(name);
    const Eigen::Vector3d aperture =
        ToEigen(unit.Vector3("aperture", NumberRange::Closed(-20.0, 20.0), "m"));
    const Eigen::Vector3d boresight =
        ToEigen(unit.Vector3("boresight", NumberRange::Closed(-1.0, 1.0)));
    const double norm = boresight.norm();
    if (norm < 1e-6 || std::abs(boresight.z()) > 0.99 * norm)
      throw core::ConfigError(unit.path() +
                              ".boresight: expected a direction that is not vertical (the "
                              "unit's x axis is kept horizontal)");
    unit.ExpectNoOtherKeys();
    GcsGeometry g = MakeGalvoGcs(name, aperture, boresight, camera_to_mirror, spacing);
    g.focal_px = focal_px;
    g.entrance_pupil = pupil;
    g.mirror_dynamics = {mirror_axis, mirror_axis};
    g.focus_dynamics = focus_axis;
    g.command_timeout = command_timeout;
    c.systems.push_back(std::move(g));
  }
  if (c.systems.empty() || c.systems.size() > 3)
    throw core::ConfigError(units.path() + ": expected 1 to 3 gaze-control units, found " +
                            std::to_string(c.systems.size()));
  gcs.ExpectNoOtherKeys();
  return c;
}

Eigen::Vector2d ImageOffset(const GcsGeometry& gcs, const GcsState& state,
                            const Eigen::Vector3d& x) {
  const Eigen::Vector3d in_camera =
      gcs.world_from_camera.transpose() * (VirtualImage(gcs, state, x) - gcs.camera_centre);
  if (!(in_camera.z() > 1e-9))
    return Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  return gcs.focal_px * in_camera.head<2>() / in_camera.z();
}

Eigen::Vector3d VirtualCentre(const GcsGeometry& gcs, const GcsState& state) {
  // Reflections are their own inverses, so the camera seen through the mirrors is the camera
  // mirrored in the opposite order: first mirror[0], then mirror[1].
  const Mirror& m0 = gcs.mirrors[0];
  const Mirror& m1 = gcs.mirrors[1];
  const Eigen::Vector3d after_0 = Reflect(gcs.camera_centre, m0.pivot, m0.Normal(state.mirror[0]));
  return Reflect(after_0, m1.pivot, m1.Normal(state.mirror[1]));
}

perception::CameraCalibration VirtualCamera(const GcsGeometry& gcs, const GcsState& state,
                                            int width, int height) {
  // H0(H1(x)) - C = M0 M1 (x - VirtualCentre), M = I - 2 n n' the reflections' linear parts.
  const auto reflection = [](const Eigen::Vector3d& n) -> Eigen::Matrix3d {
    return Eigen::Matrix3d::Identity() - 2.0 * n * n.transpose();
  };
  perception::CameraCalibration camera;
  camera.name = gcs.name;
  camera.width = width;
  camera.height = height;
  camera.camera_matrix << gcs.focal_px, 0.0, (width - 1) / 2.0, 0.0, gcs.focal_px,
      (height - 1) / 2.0, 0.0, 0.0, 1.0;
  camera.rotation = gcs.world_from_camera.transpose() *
                    reflection(gcs.mirrors[0].Normal(state.mirror[0])) *
                    reflection(gcs.mirrors[1].Normal(state.mirror[1]));
  camera.translation = -camera.rotation * VirtualCentre(gcs, state);
  return camera;
}

double DefocusBlurPx(const GcsGeometry& gcs, double focus, double distance) {
  return gcs.focal_px * gcs.entrance_pupil * std::abs(focus - 1.0 / distance);
}

double FocusFor(const GcsGeometry& gcs, const Eigen::Vector3d& x, const GcsState& mirrors) {
  const double distance = (x - VirtualCentre(gcs, mirrors)).norm();
  return std::clamp(1.0 / std::max(distance, 1e-3), gcs.focus_dynamics.min, gcs.focus_dynamics.max);
}

AimResult Aim(const GcsGeometry& gcs, const Eigen::Vector3d& x, const GcsState& start) {
  constexpr int kMaxIterations = 10;
  constexpr double kTolerancePx = 1e-3;
  constexpr double kStep = 1e-6;  // finite-difference step [rad]
  const auto& limits = gcs.mirror_dynamics;

  AimResult out;
  GcsState s = start;
  for (int i = 0; i < 2; ++i)
    s.mirror[i] = std::clamp(s.mirror[i], limits[i].min, limits[i].max);
  Eigen::Vector2d r = ImageOffset(gcs, s, x);
  if (!r.allFinite()) {
    s.mirror = {0.0, 0.0};
    r = ImageOffset(gcs, s, x);
  }
  // Gauss-Newton within the limits: an axis at a limit whose step points outward stays there and
  // the other axis alone takes the least-squares step.
  std::array<bool, 2> pinned = {false, false};
  for (int iteration = 0; iteration < kMaxIterations && r.allFinite(); ++iteration) {
    if (r.norm() < kTolerancePx) break;
    Eigen::Matrix2d jacobian;
    for (int i = 0; i < 2; ++i) {
      GcsState moved = s;
      moved.mirror[i] += s.mirror[i] + kStep <= limits[i].max ? kStep : -kStep;
      jacobian.col(i) = (ImageOffset(gcs, moved, x) - r) / (moved.mirror[i] - s.mirror[i]);
    }
    Eigen::Vector2d step = jacobian.partialPivLu().solve(-r);
    if (!step.allFinite()) break;
    for (int i = 0; i < 2; ++i) {
      pinned[i] = (s.mirror[i] >= limits[i].max && step[i] > 0.0) ||
                  (s.mirror[i] <= limits[i].min && step[i] < 0.0);
    }
    if (pinned[0] && pinned[1]) break;
    for (int i = 0; i < 2; ++i) {
      if (!pinned[1 - i]) continue;
      const Eigen::Vector2d column = jacobian.col(i);
      step[i] = -column.dot(r) / column.squaredNorm();
      step[1 - i] = 0.0;
    }
    GcsState next = s;
    for (int i = 0; i < 2; ++i)
      next.mirror[i] = std::clamp(s.mirror[i] + step[i], limits[i].min, limits[i].max);
    Eigen::Vector2d r_next = ImageOffset(gcs, next, x);
    // A step that loses the point (behind the camera) is halved until it does not.
    for (int halving = 0; halving < 8 && !r_next.allFinite(); ++halving) {
      for (int i = 0; i < 2; ++i)
        next.mirror[i] = 0.5 * (next.mirror[i] + s.mirror[i]);
      r_next = ImageOffset(gcs, next, x);
    }
    if (!r_next.allFinite()) break;
    s = next;
    r = r_next;
  }
  out.converged = r.allFinite() && r.norm() < kTolerancePx;
  // Not centred with an axis held at a limit, or not in view at all: beyond the limits.
  out.within_limits = out.converged || (r.allFinite() && !(pinned[0] || pinned[1]));
  s.focus = FocusFor(gcs, x, s);
  out.state = s;
  return out;
}

GazeController::GazeController(const GcsGeometry& gcs, const GazeConfig& config)
    : gcs_(gcs),
      home_point_(config.home_point),
      compensate_delay_(config.compensate_delay),
      period_(1.0 / config.rate_hz),
      mirror_lag_(std::max(gcs.mirror_dynamics[0].Lag(), gcs.mirror_dynamics[1].Lag())),
      focus_lag_(gcs.focus_dynamics.Lag()) {
  last_ = Aim(gcs_, home_point_, GcsState{}).state;
}

GazeCommand GazeController::Update(double now, const perception::BallTracker& tracker) {
  ++counters_.commands;
  GazeCommand command;
  command.t = now;
  // Where the mirrors and the lens should be when the command takes effect, and one command
  // period later (the rate comes from the difference).
  std::array<Eigen::Vector3d, 2> mirror_target = {home_point_, home_point_};
  std::array<Eigen::Vector3d, 2> focus_target = {home_point_, home_point_};
  if (tracker.Status(now) == perception::TrackStatus::kTracking) {
    // The track's time is its latest point's capture time: the perception's latency behind.
    const double t_track = tracker.state().t;
    const double t_mirror = compensate_delay_ ? std::max(t_track, now + mirror_lag_) : t_track;
    perception::TrackedBall at;
    if (!tracker.StateAt(t_mirror, at)) {
      ++counters_.no_prediction;
      command.state = last_;
      command.within_limits = false;
      return command;
    }
    // Uncompensated, the units hold the latest estimate: no rate either.
    const double ahead = compensate_delay_ ? period_ : 0.0;
    // The lens's target is extrapolated from the mirrors' along the velocity rather than
    // predicted again (which would double the cost): over the lags' difference (5 ms by default)
    // that is 0.1 mm off, or 3 cm across a bounce, and either is far inside the depth of field.
    const double to_focus = compensate_delay_ ? focus_lag_ - mirror_lag_ : 0.0;
    mirror_target = {at.p, at.p + ahead * at.v};
    focus_target = {at.p + to_focus * at.v, at.p + (to_focus + ahead) * at.v};
    command.tracking = true;
  } else {
    ++counters_.home;
  }
  const AimResult aim = Aim(gcs_, mirror_target[0], last_);
  const AimResult next = Aim(gcs_, mirror_target[1], aim.state);
  command.state = aim.state;
  command.state.focus = FocusFor(gcs_, focus_target[0], aim.state);
  if (aim.converged && next.converged)
    for (int i = 0; i < 2; ++i)
      command.rate.mirror[i] = (next.state.mirror[i] - aim.state.mirror[i]) / period_;
  command.rate.focus =
      (FocusFor(gcs_, focus_target[1], next.state) - command.state.focus) / period_;
  command.within_limits = aim.within_limits;
  if (!aim.within_limits) ++counters_.out_of_limits;
  if (!aim.converged) ++counters_.not_converged;
  last_ = command.state;
  return command;
}

}  // namespace ace::spin
