// What the simulated court reports instead of the truth (paper: Methods, "Simulation"): a
// triangulated ball position and a spin estimate, each late by a random latency, noisy and
// sometimes missing, and the perturbation of the ball's state after each table bounce that
// keeps a policy from relying on a perfect contact model. docs/sensor_models.md defines every
// model exactly; each model owns a core::Rng stream, so the outputs are reproducible bit for bit.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>

#include <Eigen/Core>

#include "ace/core/config.hpp"
#include "ace/core/random.hpp"
#include "ace/physics/predictor.hpp"

namespace ace::sim {

// The streams the simulator forks from core::Rng(SensorModelsConfig::seed) for these models.
inline constexpr std::uint64_t kBallPositionStream = 1;
inline constexpr std::uint64_t kSpinStream = 2;
inline constexpr std::uint64_t kTablePerturbationStream = 3;

// Below this true |w| the spin axis is undefined: the measured axis is then isotropic.
inline constexpr double kMinSpinForAxis = 1e-6;  // [rad/s]

struct BallPositionMeasurement {
  double capture_time = 0.0;                    // [s]
  double arrival_time = 0.0;                    // capture_time + latency [s]
  Eigen::Vector3d p = Eigen::Vector3d::Zero();  // [m]
};

struct SpinMeasurement {
  double capture_time = 0.0;                    // [s]
  double arrival_time = 0.0;                    // capture_time + latency [s]
  Eigen::Vector3d w = Eigen::Vector3d::Zero();  // [rad/s]
};

// Value-initialised parameters describe an ideal sensor (no latency, noise or dropout); the
// configured values come from ParseSensorModelsConfig.
struct BallPositionSensorParams {
  double period = 0.005;     // sampling period, on the simulator's command-period grid [s]
  double latency_min = 0.0;  // latency ~ U[latency_min, latency_max] [s]
  double latency_max = 0.0;  // [s]
  double noise_std = 0.0;    // zero-mean Gaussian, per axis [m]
  double dropout = 0.0;      // probability that a sample is lost [-]
};

struct SpinSensorParams {
  double period = 0.005;               // sampling period, on the command-period grid [s]
  double latency_min = 0.0;            // latency ~ U[latency_min, latency_max] [s]
  double latency_max = 0.0;            // [s]
  double dropout = 0.0;                // probability per sample [-]
  double dropout_after_contact = 0.0;  // replaces `dropout` within contact_blackout [-]
  double contact_blackout = 0.0;       // window [t_racket, t_racket + blackout) [s]
  double magnitude_noise_std = 0.0;    // precision: per-sample Gaussian on |w| [rad/s]
  double axis_noise_std = 0.0;         // precision: per-sample Gaussian axis angle [rad]
  double magnitude_bias_std = 0.0;     // accuracy: bias on |w|, drawn per contact [rad/s]
  double axis_bias_std = 0.0;          // accuracy: axis rotation angle, drawn per contact [rad]
};

struct TablePerturbationParams {
  double v_std = 0.0;  // zero-mean Gaussian per component of v [m/s]
  double w_std = 0.0;  // zero-mean Gaussian per component of w [rad/s]
};

// Triangulated ball position. Per call: lost with probability `dropout`, otherwise
// p = true_p + n with n ~ N(0, noise_std^2 I), arriving at capture_time + U[latency_min,
// latency_max]. Every call draws the same numbers whether or not the sample is lost, so the
// dropout probability changes which samples are lost and nothing else. Does not allocate.
class BallPositionSensor {
 public:
  // Throws std::invalid_argument for parameters ParseSensorModelsConfig would reject.
  BallPositionSensor(const BallPositionSensorParams& params, core::Rng rng);

  std::optional<BallPositionMeasurement> Measure(double capture_time,
                                                 const Eigen::Vector3d& true_p);

  const BallPositionSensorParams& params() const { return params_; }

 private:
  BallPositionSensorParams params_;
  core::Rng rng_;
};

// Spin estimate with separate precision (per-sample noise) and accuracy (a bias that holds
// from one contact event to the next). With w^ = w/|w|:
//   |w|_measured = max(0, |w| + b_mag + n_mag),   axis_measured = R_bias R_noise w^
// n_mag ~ N(0, magnitude_noise_std^2) per sample; R_noise rotates by theta ~ N(0,
// axis_noise_std^2) about a uniformly random unit vector perpendicular to w^, per sample;
// b_mag ~ N(0, magnitude_bias_std^2) and phi ~ N(0, axis_bias_std^2) are drawn at construction
// and at every OnContact, with a random direction u, isotropic; R_bias rotates by phi about u
// projected perpendicular to w^ (so the bias deviates the axis by exactly |phi| and is a fixed
// rotation while the spin, constant in flight, is). For |w| < kMinSpinForAxis the axis is
// undefined: axis noise and bias are skipped and the axis is uniformly random, the magnitude
// is max(0, b_mag + n_mag). Dropout as BallPositionSensor, with probability
// dropout_after_contact instead of dropout for capture times in [t, t + contact_blackout) of
// the latest racket contact t. Call OnContact and Measure in capture-time order.
class SpinSensor {
 public:
  // Throws std::invalid_argument for parameters ParseSensorModelsConfig would reject.
  SpinSensor(const SpinSensorParams& params, core::Rng rng);

  // A contact event at time t: redraws the bias; a racket contact also opens the blackout.
  void OnContact(double t, bool racket);
  // Any physics contact event (table, net, floor or racket).
  void OnContact(const physics::ContactEvent& event);

  std::optional<SpinMeasurement> Measure(double capture_time, const Eigen::Vector3d& true_w);

  const SpinSensorParams& params() const { return params_; }

 private:
  void DrawBias();

  SpinSensorParams params_;
  core::Rng rng_;
  double bias_magnitude_ = 0.0;                                            // b_mag [rad/s]
  double bias_angle_ = 0.0;                                                // phi [rad]
  Eigen::Vector3d bias_direction_ = Eigen::Vector3d::UnitZ();              // u, not normalised
  double last_racket_contact_ = -std::numeric_limits<double>::infinity();  // [s]
};

// After each table contact, v and w each get independent zero-mean Gaussian noise on every
// component: v += N(0, v_std^2 I), w += N(0, w_std^2 I). Does not allocate.
class TablePerturbation {
 public:
  // Throws std::invalid_argument for a negative or non-finite standard deviation.
  TablePerturbation(const TablePerturbationParams& params, core::Rng rng);

  void Apply(Eigen::Vector3d& v, Eigen::Vector3d& w);

  const TablePerturbationParams& params() const { return params_; }

 private:
  TablePerturbationParams params_;
  core::Rng rng_;
};

struct SensorModelsConfig {
  std::uint64_t seed = 0;
  BallPositionSensorParams ball_position;
  SpinSensorParams spin;
  TablePerturbationParams table_perturbation;
};

// Reads `seed`, `sensors` and `table_perturbation` of the `sim` section, checking each
// subsection for unknown keys. It does not check `sim` itself: the section also holds the
// other simulator models, and whoever parses all of it calls sim.ExpectNoOtherKeys().
SensorModelsConfig ParseSensorModelsConfig(const core::ConfigNode& sim);

}  // namespace ace::sim
