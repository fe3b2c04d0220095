// Sensor models and the table perturbation; the definitions are in
// include/ace/sim/sensor_models.hpp and docs/sensor_models.md. Each call draws a fixed list of
// numbers in a fixed order, whatever the outcome, so that one parameter (say a dropout
// probability) never shifts the random numbers that another part of the model sees.
#include "ace/sim/sensor_models.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

namespace ace::sim {
namespace {

using core::NumberRange;

void Require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("sensor model parameters: ") + what);
}

bool IsProbability(double p) {
  return p >= 0.0 && p <= 1.0;
}
bool IsStd(double s) {
  return std::isfinite(s) && s >= 0.0;
}
bool IsLatencyRange(double lo, double hi) {
  return std::isfinite(lo) && std::isfinite(hi) && lo >= 0.0 && lo <= hi;
}

Eigen::Vector3d DrawVector(core::Rng& rng) {
  const double x = rng.Normal();
  const double y = rng.Normal();
  const double z = rng.Normal();
  return {x, y, z};
}

// A unit vector perpendicular to the unit vector `axis`, in the direction of the part of `g`
// perpendicular to it. For an isotropic `g` it is uniform on the circle around `axis`. When
// `g` is (nearly) parallel to `axis`, an event of probability ~1e-12, any perpendicular.
Eigen::Vector3d PerpendicularUnit(const Eigen::Vector3d& g, const Eigen::Vector3d& axis) {
  const Eigen::Vector3d perpendicular = g - g.dot(axis) * axis;
  const double norm = perpendicular.norm();
  if (norm > 1e-6 * g.norm()) return perpendicular / norm;
  return axis.unitOrthogonal();
}

// Reads latency_min and latency_max of `node`, requiring latency_min <= latency_max.
void ReadLatency(const core::ConfigNode& node, double& latency_min, double& latency_max) {
  const NumberRange range = NumberRange::NonNegative(1.0);
  latency_min = node.Number("latency_min", range, "s");
  latency_max = node.Number("latency_max", range, "s");
  if (latency_min <= latency_max) return;
  // Reading latency_min again with the bound from latency_max yields the usual message with
  // the file, line and key; the second key is appended.
  try {
    node.Number("latency_min", NumberRange::Closed(0.0, latency_max), "s");
  } catch (const core::ConfigError& e) {
    throw core::ConfigError(std::string(e.what()) + " (may not exceed " + node.path() +
                            ".latency_max)");
  }
}

}  // namespace

BallPositionSensor::BallPositionSensor(const BallPositionSensorParams& params, core::Rng rng)
    : params_(params), rng_(rng) {
  Require(IsLatencyRange(params.latency_min, params.latency_max),
          "ball position: need 0 <= latency_min <= latency_max");
  Require(IsStd(params.noise_std), "ball position: noise_std must be finite and >= 0");
  Require(IsProbability(params.dropout), "ball position: dropout must be in [0, 1]");
}

std::optional<BallPositionMeasurement> BallPositionSensor::Measure(double capture_time,
                                                                   const Eigen::Vector3d& true_p) {
  const bool lost = rng_.Bernoulli(params_.dropout);
  const double latency = rng_.Uniform(params_.latency_min, params_.latency_max);
  const Eigen::Vector3d noise = params_.noise_std * DrawVector(rng_);
  if (lost) return std::nullopt;
  return BallPositionMeasurement{capture_time, capture_time + latency, true_p + noise};
}

SpinSensor::SpinSensor(const SpinSensorParams& params, core::Rng rng) : params_(params), rng_(rng) {
  Require(IsLatencyRange(params.latency_min, params.latency_max),
          "spin: need 0 <= latency_min <= latency_max");
  Require(IsProbability(params.dropout), "spin: dropout must be in [0, 1]");
  Require(IsProbability(params.dropout_after_contact),
          "spin: dropout_after_contact must be in [0, 1]");
  Require(IsStd(params.contact_blackout), "spin: contact_blackout must be finite and >= 0");
  Require(IsStd(params.magnitude_noise_std) && IsStd(params.axis_noise_std) &&
              IsStd(params.magnitude_bias_std) && IsStd(params.axis_bias_std),
          "spin: noise and bias standard deviations must be finite and >= 0");
  DrawBias();
}

void SpinSensor::DrawBias() {
  bias_magnitude_ = rng_.Normal(0.0, params_.magnitude_bias_std);
  bias_angle_ = rng_.Normal(0.0, params_.axis_bias_std);
  bias_direction_ = DrawVector(rng_);
}

void SpinSensor::OnContact(double t, bool racket) {
  DrawBias();
  if (racket) last_racket_contact_ = t;
}

void SpinSensor::OnContact(const physics::ContactEvent& event) {
  OnContact(event.t, event.surface == physics::ContactSurface::kRacket);
}

std::optional<SpinMeasurement> SpinSensor::Measure(double capture_time,
                                                   const Eigen::Vector3d& true_w) {
  const bool in_blackout = capture_time >= last_racket_contact_ &&
                           capture_time < last_racket_contact_ + params_.contact_blackout;
  const bool lost = rng_.Bernoulli(in_blackout ? params_.dropout_after_contact : params_.dropout);
  const double latency = rng_.Uniform(params_.latency_min, params_.latency_max);
  const double magnitude_noise = rng_.Normal(0.0, params_.magnitude_noise_std);
  const double axis_noise = rng_.Normal(0.0, params_.axis_noise_std);
  const Eigen::Vector3d direction = DrawVector(rng_);
  if (lost) return std::nullopt;

  const double speed = true_w.norm();
  const double magnitude = std::max(0.0, speed + bias_magnitude_ + magnitude_noise);
  Eigen::Vector3d axis;
  if (speed < kMinSpinForAxis) {
    const double norm = direction.norm();
    axis = norm > 0.0 ? Eigen::Vector3d(direction / norm) : Eigen::Vector3d::UnitZ();
  } else {
    const Eigen::Vector3d w_hat = true_w / speed;
    // R_noise w^: rotation by axis_noise about e_n, perpendicular to w^.
    const Eigen::Vector3d e_noise = PerpendicularUnit(direction, w_hat);
    const Eigen::Vector3d noisy =
        std::cos(axis_noise) * w_hat + std::sin(axis_noise) * e_noise.cross(w_hat);
    // R_bias: rotation by phi about u projected perpendicular to w^.
    const Eigen::Vector3d e_bias = PerpendicularUnit(bias_direction_, w_hat);
    axis = Eigen::AngleAxisd(bias_angle_, e_bias) * noisy;
  }
  return SpinMeasurement{capture_time, capture_time + latency, magnitude * axis};
}

TablePerturbation::TablePerturbation(const TablePerturbationParams& params, core::Rng rng)
    : params_(params), rng_(rng) {
  Require(IsStd(params.v_std) && IsStd(params.w_std),
          "table perturbation: v_std and w_std must be finite and >= 0");
}

void TablePerturbation::Apply(Eigen::Vector3d& v, Eigen::Vector3d& w) {
  v += params_.v_std * DrawVector(rng_);
  w += params_.w_std * DrawVector(rng_);
}

SensorModelsConfig ParseSensorModelsConfig(const core::ConfigNode& sim) {
  SensorModelsConfig c;
  c.seed =
      static_cast<std::uint64_t>(sim.Integer("seed", 0, std::numeric_limits<std::int64_t>::max()));

  const NumberRange probability = NumberRange::Closed(0.0, 1.0);
  const NumberRange spin_std = NumberRange::NonNegative(1000.0);
  const NumberRange angle_std = NumberRange::NonNegative(std::numbers::pi);
  const core::ConfigNode sensors = sim.Child("sensors");

  const core::ConfigNode ball = sensors.Child("ball_position");
  BallPositionSensorParams& b = c.ball_position;
  b.period = ball.Number("period", NumberRange::Positive(1.0), "s");
  ReadLatency(ball, b.latency_min, b.latency_max);
  b.noise_std = ball.Number("noise_std", NumberRange::NonNegative(1.0), "m");
  b.dropout = ball.Number("dropout", probability);
  ball.ExpectNoOtherKeys();

  const core::ConfigNode spin = sensors.Child("spin");
  SpinSensorParams& s = c.spin;
  s.period = spin.Number("period", NumberRange::Positive(1.0), "s");
  ReadLatency(spin, s.latency_min, s.latency_max);
  s.dropout = spin.Number("dropout", probability);
  s.dropout_after_contact = spin.Number("dropout_after_contact", probability);
  s.contact_blackout = spin.Number("contact_blackout", NumberRange::NonNegative(1.0), "s");
  s.magnitude_noise_std = spin.Number("magnitude_noise_std", spin_std, "rad/s");
  s.axis_noise_std = spin.Number("axis_noise_std", angle_std, "rad");
  s.magnitude_bias_std = spin.Number("magnitude_bias_std", spin_std, "rad/s");
  s.axis_bias_std = spin.Number("axis_bias_std", angle_std, "rad");
  spin.ExpectNoOtherKeys();
  sensors.ExpectNoOtherKeys();

  const core::ConfigNode table = sim.Child("table_perturbation");
  c.table_perturbation.v_std = table.Number("v_std", NumberRange::NonNegative(10.0), "m/s");
  c.table_perturbation.w_std = table.Number("w_std", NumberRange::NonNegative(1000.0), "rad/s");
  table.ExpectNoOtherKeys();
  return c;
}

}  // namespace ace::sim
