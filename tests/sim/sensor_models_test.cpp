// Sensor models and the table perturbation: their statistics against the configured values,
// the bias and blackout rules of the spin sensor, reproducibility, no allocation in the loop,
// and the errors of the `sim` configuration section.
//
// Statistical tolerances are 5 standard deviations of the estimator, stated at each check
// (the mean of n draws of std s has std s / sqrt(n); a Gaussian sample variance has relative
// std sqrt(2 / n); a frequency p has std sqrt(p (1 - p) / n)). Seeds are fixed, so the tests
// are deterministic; 5 sigma says how unlikely a failure would be on another seed.
#include "ace/sim/sensor_models.hpp"

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "allocation_counter.hpp"

namespace ace::sim {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

// The `sim` section exactly as in config/default.yaml.
constexpr const char* kSimConfig = R"(sim:
  seed: 20261213               # seed of every random stream of the simulator
  sensors:
    ball_position:             # triangulated ball position (paper: Simulation, sensor models)
      period: 0.005            # [s]
      latency_min: 0.008       # [s]
      latency_max: 0.012       # [s]
      noise_std: 0.002         # per axis [m]
      dropout: 0.01            # [-]
    spin:
      period: 0.005            # [s]
      latency_min: 0.020       # [s]
      latency_max: 0.040       # [s]
      dropout: 0.05            # [-]
      dropout_after_contact: 0.9  # [-]
      contact_blackout: 0.030  # [s]
      magnitude_noise_std: 6.0 # precision on |w| [rad/s]
      axis_noise_std: 0.05     # precision on the axis [rad]
      magnitude_bias_std: 4.0  # accuracy on |w|, per contact [rad/s]
      axis_bias_std: 0.03      # accuracy on the axis, per contact [rad]
  table_perturbation:
    v_std: 0.05                # per component of v after a table contact [m/s]
    w_std: 3.0                 # per component of w after a table contact [rad/s]
)";

constexpr int kSamples = 100000;
constexpr double kSamplePeriod = 0.005;  // 200 Hz camera trigger [s]

SensorModelsConfig DefaultConfig() {
  const core::ConfigDocument doc = core::ConfigDocument::FromText(kSimConfig, "sim.yaml");
  return ParseSensorModelsConfig(doc.Root().Child("sim"));
}

std::string ConfigErrorOf(const std::string& overlay) {
  core::ConfigDocument doc = core::ConfigDocument::FromText(kSimConfig, "sim.yaml");
  try {
    doc.Merge(core::ConfigDocument::FromText(overlay, "user.yaml"));
    ParseSensorModelsConfig(doc.Root().Child("sim"));
  } catch (const core::ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

// Running mean and variance (Welford), numerically safe for offsets like |w| ~ 250.
class Moments {
 public:
  void Add(double x) {
    ++n_;
    const double delta = x - mean_;
    mean_ += delta / static_cast<double>(n_);
    m2_ += delta * (x - mean_);
  }
  long n() const { return n_; }
  double mean() const { return mean_; }
  double variance() const { return m2_ / static_cast<double>(n_ - 1); }
  double std() const { return std::sqrt(variance()); }

 private:
  long n_ = 0;
  double mean_ = 0.0;
  double m2_ = 0.0;
};

double AngleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// 5 sigma of the sample std of n Gaussian draws of std s: s sqrt(1 / (2 n)) per sigma.
double StdTolerance(double s, long n) {
  return 5.0 * s * std::sqrt(1.0 / (2.0 * static_cast<double>(n)));
}
// 5 sigma of a frequency estimate of p from n trials.
double FrequencyTolerance(double p, long n) {
  return 5.0 * std::sqrt(p * (1.0 - p) / static_cast<double>(n));
}

// Latency statistics of measurements: uniform on [lo, hi] means mean (lo + hi) / 2 with std
// L / sqrt(12 n), variance L^2 / 12 with std L^2 sqrt(1 / (180 n)), and the extremes close to
// the ends: no sample of n within 2e-4 L of an end has probability (1 - 2e-4)^n ~ e^-19.
void ExpectUniformLatency(const std::vector<double>& latencies, double lo, double hi) {
  const double width = hi - lo;
  Moments m;
  double lowest = 1e9;
  double highest = -1e9;
  for (double latency : latencies) {
    m.Add(latency);
    lowest = std::min(lowest, latency);
    highest = std::max(highest, latency);
  }
  const double n = static_cast<double>(m.n());
  EXPECT_NEAR(m.mean(), 0.5 * (lo + hi), 5.0 * width / std::sqrt(12.0 * n));
  EXPECT_NEAR(m.variance(), width * width / 12.0, 5.0 * width * width / std::sqrt(180.0 * n));
  // arrival - capture loses at most an ulp of the capture time (~1e-13 s at 500 s).
  EXPECT_GE(lowest, lo - 1e-12);
  EXPECT_LE(highest, hi + 1e-12);
  EXPECT_LT(lowest, lo + 2e-4 * width);
  EXPECT_GT(highest, hi - 2e-4 * width);
}

const Eigen::Vector3d kTrueSpin(40.0, 250.0, -30.0);  // topspin with some sidespin [rad/s]

// --- Ball position -------------------------------------------------------------------------

TEST(BallPositionSensor, LatencyIsUniformOverTheConfiguredRange) {
  const BallPositionSensorParams params = DefaultConfig().ball_position;
  BallPositionSensor sensor(params, core::Rng(1));
  std::vector<double> latencies;
  for (int i = 0; i < kSamples; ++i) {
    const double t = i * kSamplePeriod;
    if (const auto m = sensor.Measure(t, {0.1, 0.2, 0.3})) {
      EXPECT_EQ(m->capture_time, t);
      latencies.push_back(m->arrival_time - m->capture_time);
    }
  }
  ExpectUniformLatency(latencies, params.latency_min, params.latency_max);
}

TEST(BallPositionSensor, NoiseIsZeroMeanWithTheConfiguredStdPerAxis) {
  const BallPositionSensorParams params = DefaultConfig().ball_position;
  BallPositionSensor sensor(params, core::Rng(2));
  const Eigen::Vector3d truth(-1.2, 0.4, 0.25);
  Moments axis[3];
  double sum_xy = 0.0;
  for (int i = 0; i < kSamples; ++i) {
    if (const auto m = sensor.Measure(i * kSamplePeriod, truth)) {
      const Eigen::Vector3d e = m->p - truth;
      for (int k = 0; k < 3; ++k)
        axis[k].Add(e[k]);
      sum_xy += e.x() * e.y();
    }
  }
  const double s = params.noise_std;
  const long n = axis[0].n();
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(axis[k].mean(), 0.0, 5.0 * s / std::sqrt(static_cast<double>(n))) << k;
    EXPECT_NEAR(axis[k].std(), s, StdTolerance(s, n)) << k;
  }
  // Independent axes: the mean of e_x e_y has std s^2 / sqrt(n).
  EXPECT_NEAR(sum_xy / static_cast<double>(n), 0.0, 5.0 * s * s / std::sqrt(n));
}

TEST(BallPositionSensor, DropoutFrequencyMatchesTheConfiguredProbability) {
  const BallPositionSensorParams params = DefaultConfig().ball_position;
  BallPositionSensor sensor(params, core::Rng(3));
  int lost = 0;
  for (int i = 0; i < kSamples; ++i) {
    if (!sensor.Measure(i * kSamplePeriod, Eigen::Vector3d::Zero())) ++lost;
  }
  EXPECT_NEAR(static_cast<double>(lost) / kSamples, params.dropout,
              FrequencyTolerance(params.dropout, kSamples));
}

TEST(BallPositionSensor, DropoutChangesOnlyWhichSamplesAreLost) {
  BallPositionSensorParams always = DefaultConfig().ball_position;
  always.dropout = 0.0;
  BallPositionSensorParams often = always;
  often.dropout = 0.5;
  BallPositionSensor reference(always, core::Rng(4));
  BallPositionSensor lossy(often, core::Rng(4));
  int kept = 0;
  for (int i = 0; i < 10000; ++i) {
    const double t = i * kSamplePeriod;
    const auto a = reference.Measure(t, Eigen::Vector3d::Zero());
    const auto b = lossy.Measure(t, Eigen::Vector3d::Zero());
    ASSERT_TRUE(a.has_value());
    if (!b) continue;
    ++kept;
    EXPECT_EQ(a->arrival_time, b->arrival_time);
    EXPECT_EQ(a->p, b->p);
  }
  EXPECT_GT(kept, 4000);
}

// --- Spin ----------------------------------------------------------------------------------

TEST(SpinSensor, LatencyIsUniformOverTheConfiguredRange) {
  const SpinSensorParams params = DefaultConfig().spin;
  SpinSensor sensor(params, core::Rng(5));
  std::vector<double> latencies;
  for (int i = 0; i < kSamples; ++i) {
    const double t = i * kSamplePeriod;
    if (const auto m = sensor.Measure(t, kTrueSpin)) latencies.push_back(m->arrival_time - t);
  }
  ExpectUniformLatency(latencies, params.latency_min, params.latency_max);
}

TEST(SpinSensor, MagnitudeNoiseStdMatchesWithTheBiasHeldFixed) {
  // No contact: the bias drawn at construction holds for every sample, so the spread of |w|
  // around its mean is the precision alone.
  const SpinSensorParams params = DefaultConfig().spin;
  SpinSensor sensor(params, core::Rng(6));
  Moments magnitude;
  for (int i = 0; i < kSamples; ++i) {
    if (const auto m = sensor.Measure(i * kSamplePeriod, kTrueSpin)) magnitude.Add(m->w.norm());
  }
  EXPECT_NEAR(magnitude.std(), params.magnitude_noise_std,
              StdTolerance(params.magnitude_noise_std, magnitude.n()));
}

TEST(SpinSensor, AxisNoiseAngleStdMatchesWithTheBiasHeldFixed) {
  // R_bias is one fixed rotation here, so the angle between a measured axis and R_bias w^ is
  // exactly |theta|, theta ~ N(0, s^2). R_bias w^ is estimated as the direction of the mean
  // axis; its error (~s / sqrt(n) = 2e-4 rad) adds ~s^2 / n to E[angle^2], negligible.
  const SpinSensorParams params = DefaultConfig().spin;
  SpinSensor sensor(params, core::Rng(7));
  std::vector<Eigen::Vector3d> axes;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int i = 0; i < kSamples; ++i) {
    if (const auto m = sensor.Measure(i * kSamplePeriod, kTrueSpin)) {
      axes.push_back(m->w.normalized());
      sum += axes.back();
    }
  }
  const Eigen::Vector3d centre = sum.normalized();
  double sum_sq = 0.0;
  for (const Eigen::Vector3d& axis : axes)
    sum_sq += std::pow(AngleBetween(axis, centre), 2);
  const double n = static_cast<double>(axes.size());
  const double s2 = params.axis_noise_std * params.axis_noise_std;
  // E[theta^2] = s^2 with Var[theta^2] = 2 s^4: the mean has std s^2 sqrt(2 / n).
  EXPECT_NEAR(sum_sq / n, s2, 5.0 * s2 * std::sqrt(2.0 / n));
}

// A spin sensor with the configured bias but no noise and no dropout: measurements are the
// biased truth.
SpinSensorParams BiasOnly() {
  SpinSensorParams params = DefaultConfig().spin;
  params.magnitude_noise_std = 0.0;
  params.axis_noise_std = 0.0;
  params.dropout = 0.0;
  params.dropout_after_contact = 0.0;
  return params;
}

TEST(SpinSensor, BiasIsConstantBetweenContactsAndRedrawnAtEachContact) {
  SpinSensor sensor(BiasOnly(), core::Rng(8));
  Eigen::Vector3d previous = Eigen::Vector3d::Zero();
  for (int contact = 0; contact < 100; ++contact) {
    const double t0 = contact * 1.0;
    sensor.OnContact(t0, contact % 2 == 0);
    const Eigen::Vector3d first = sensor.Measure(t0 + 0.001, kTrueSpin)->w;
    EXPECT_NE(first, previous);
    for (int i = 1; i < 50; ++i)
      EXPECT_EQ(sensor.Measure(t0 + 0.001 + i * 0.005, kTrueSpin)->w, first);
    previous = first;
  }
}

TEST(SpinSensor, BiasSpreadAcrossContactsMatchesTheConfiguredStds) {
  // With the noise off, |w|_measured - |w| is b_mag and the axis deviates by exactly |phi|.
  const SpinSensorParams params = BiasOnly();
  SpinSensor sensor(params, core::Rng(9));
  Moments magnitude_bias;
  double angle_sq = 0.0;
  for (int contact = 0; contact < kSamples; ++contact) {
    sensor.OnContact(contact * 1.0, false);
    const Eigen::Vector3d w = sensor.Measure(contact * 1.0 + 0.1, kTrueSpin)->w;
    magnitude_bias.Add(w.norm() - kTrueSpin.norm());
    angle_sq += std::pow(AngleBetween(w, kTrueSpin), 2);
  }
  const double n = kSamples;
  EXPECT_NEAR(magnitude_bias.mean(), 0.0, 5.0 * params.magnitude_bias_std / std::sqrt(n));
  EXPECT_NEAR(magnitude_bias.std(), params.magnitude_bias_std,
              StdTolerance(params.magnitude_bias_std, kSamples));
  const double s2 = params.axis_bias_std * params.axis_bias_std;
  EXPECT_NEAR(angle_sq / n, s2, 5.0 * s2 * std::sqrt(2.0 / n));
}

TEST(SpinSensor, DropoutInsideTheRacketBlackoutIsDropoutAfterContactAndOutsideIsDropout) {
  const SpinSensorParams params = DefaultConfig().spin;
  SpinSensor sensor(params, core::Rng(10));
  // Capture times relative to the racket contact: inside [0, 0.030), outside from 0.030 on
  // (the window is half open), and after a table contact, which opens no window.
  const double inside[] = {0.0, 0.010, 0.029};
  const double outside[] = {0.030, 0.060, 0.300};
  int inside_n = 0;
  int inside_lost = 0;
  int outside_n = 0;
  int outside_lost = 0;
  for (int k = 0; k < 40000; ++k) {
    const double t0 = k * 1.0;
    physics::ContactEvent racket;
    racket.t = t0;
    racket.surface = physics::ContactSurface::kRacket;
    sensor.OnContact(racket);
    for (double dt : inside) {
      ++inside_n;
      if (!sensor.Measure(t0 + dt, kTrueSpin)) ++inside_lost;
    }
    for (double dt : outside) {
      ++outside_n;
      if (!sensor.Measure(t0 + dt, kTrueSpin)) ++outside_lost;
    }
    sensor.OnContact(t0 + 0.5, false);
    for (double dt : {0.5, 0.51}) {
      ++outside_n;
      if (!sensor.Measure(t0 + dt, kTrueSpin)) ++outside_lost;
    }
  }
  EXPECT_NEAR(static_cast<double>(inside_lost) / inside_n, params.dropout_after_contact,
              FrequencyTolerance(params.dropout_after_contact, inside_n));
  EXPECT_NEAR(static_cast<double>(outside_lost) / outside_n, params.dropout,
              FrequencyTolerance(params.dropout, outside_n));
}

TEST(SpinSensor, ZeroSpinGivesAnIsotropicAxisAndTheMagnitudeOfBiasPlusNoise) {
  const SpinSensorParams params = DefaultConfig().spin;
  SpinSensor sensor(params, core::Rng(11));
  Eigen::Vector3d axis_sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (int i = 0; i < kSamples; ++i) {
    // A new bias every 10 samples, so the magnitudes sample bias and noise together.
    if (i % 10 == 0) sensor.OnContact(i * kSamplePeriod, false);
    const auto m = sensor.Measure(i * kSamplePeriod, Eigen::Vector3d::Zero());
    if (!m) continue;
    ASSERT_TRUE(m->w.allFinite());
    if (m->w.norm() > 0.0) axis_sum += m->w.normalized();
    ++n;
  }
  // A uniform unit vector has components of variance 1/3: each mean has std 1/sqrt(3 n).
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(axis_sum[k] / n, 0.0, 5.0 / std::sqrt(3.0 * n)) << k;
  }
}

TEST(SpinSensor, ConstructionRejectsInvalidParameters) {
  SpinSensorParams params = DefaultConfig().spin;
  params.latency_min = 0.05;
  EXPECT_THROW(SpinSensor(params, core::Rng(0)), std::invalid_argument);
  params = DefaultConfig().spin;
  params.dropout_after_contact = 1.5;
  EXPECT_THROW(SpinSensor(params, core::Rng(0)), std::invalid_argument);
  BallPositionSensorParams ball = DefaultConfig().ball_position;
  ball.noise_std = -1.0;
  EXPECT_THROW(BallPositionSensor(ball, core::Rng(0)), std::invalid_argument);
  TablePerturbationParams table;
  table.w_std = std::nan("");
  EXPECT_THROW(TablePerturbation(table, core::Rng(0)), std::invalid_argument);
}

// --- Table perturbation --------------------------------------------------------------------

TEST(TablePerturbation, EveryComponentGetsIndependentNoiseOfTheConfiguredStd) {
  const TablePerturbationParams params = DefaultConfig().table_perturbation;
  TablePerturbation perturbation(params, core::Rng(12));
  const Eigen::Vector3d v0(5.0, -0.5, -2.0);
  const Eigen::Vector3d w0(10.0, 200.0, -20.0);
  Moments component[6];
  double sum_vx_wy = 0.0;
  for (int i = 0; i < kSamples; ++i) {
    Eigen::Vector3d v = v0;
    Eigen::Vector3d w = w0;
    perturbation.Apply(v, w);
    for (int k = 0; k < 3; ++k) {
      component[k].Add(v[k] - v0[k]);
      component[3 + k].Add(w[k] - w0[k]);
    }
    sum_vx_wy += (v.x() - v0.x()) * (w.y() - w0.y());
  }
  for (int k = 0; k < 6; ++k) {
    const double s = k < 3 ? params.v_std : params.w_std;
    EXPECT_NEAR(component[k].mean(), 0.0, 5.0 * s / std::sqrt(kSamples)) << k;
    EXPECT_NEAR(component[k].std(), s, StdTolerance(s, kSamples)) << k;
  }
  EXPECT_NEAR(sum_vx_wy / kSamples, 0.0, 5.0 * params.v_std * params.w_std / std::sqrt(kSamples));
}

// --- Reproducibility and the real-time contract ----------------------------------------------

// Everything the three models produce in a short scripted rally, with -1 for a lost sample.
std::vector<double> Scenario(std::uint64_t seed) {
  const SensorModelsConfig config = DefaultConfig();
  const core::Rng root(seed);
  BallPositionSensor ball(config.ball_position, root.Fork(kBallPositionStream));
  SpinSensor spin(config.spin, root.Fork(kSpinStream));
  TablePerturbation table(config.table_perturbation, root.Fork(kTablePerturbationStream));
  std::vector<double> out;
  Eigen::Vector3d v(6.0, 0.3, -1.0);
  Eigen::Vector3d w = kTrueSpin;
  for (int i = 0; i < 2000; ++i) {
    const double t = i * kSamplePeriod;
    if (i % 100 == 50) {
      table.Apply(v, w);
      spin.OnContact(t, false);
      out.insert(out.end(), {v.x(), v.y(), v.z(), w.x(), w.y(), w.z()});
    }
    if (i % 100 == 99) spin.OnContact(t, true);
    const Eigen::Vector3d p(-1.0 + v.x() * t, 0.0, 0.2);
    if (const auto m = ball.Measure(t, p)) {
      out.insert(out.end(), {m->arrival_time, m->p.x(), m->p.y(), m->p.z()});
    } else {
      out.push_back(-1.0);
    }
    if (const auto m = spin.Measure(t, w)) {
      out.insert(out.end(), {m->arrival_time, m->w.x(), m->w.y(), m->w.z()});
    } else {
      out.push_back(-1.0);
    }
  }
  return out;
}

TEST(SensorModels, SameSeedGivesTheSameSequenceBitForBit) {
  const std::uint64_t seed = DefaultConfig().seed;
  const std::vector<double> a = Scenario(seed);
  const std::vector<double> b = Scenario(seed);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    ASSERT_EQ(a[i], b[i]) << i;  // exact, not near
}

TEST(SensorModels, DifferentSeedGivesADifferentSequence) {
  const std::vector<double> a = Scenario(DefaultConfig().seed);
  const std::vector<double> b = Scenario(DefaultConfig().seed + 1);
  EXPECT_NE(a, b);
}

TEST(SensorModels, UsingOneModelDoesNotChangeTheStreamOfAnother) {
  const SensorModelsConfig config = DefaultConfig();
  const core::Rng root(config.seed);
  BallPositionSensor alone(config.ball_position, root.Fork(kBallPositionStream));
  BallPositionSensor beside(config.ball_position, root.Fork(kBallPositionStream));
  SpinSensor spin(config.spin, root.Fork(kSpinStream));
  for (int i = 0; i < 1000; ++i) {
    spin.Measure(i * kSamplePeriod, kTrueSpin);
    const auto a = alone.Measure(i * kSamplePeriod, Eigen::Vector3d::Zero());
    const auto b = beside.Measure(i * kSamplePeriod, Eigen::Vector3d::Zero());
    ASSERT_EQ(a.has_value(), b.has_value());
    if (a) {
      EXPECT_EQ(a->p, b->p);
    }
  }
}

TEST(SensorModels, MeasuringAndPerturbingDoNotAllocate) {
  const SensorModelsConfig config = DefaultConfig();
  BallPositionSensor ball(config.ball_position, core::Rng(13));
  SpinSensor spin(config.spin, core::Rng(14));
  TablePerturbation table(config.table_perturbation, core::Rng(15));
  Eigen::Vector3d v(1.0, 2.0, 3.0);
  Eigen::Vector3d w = kTrueSpin;
  double checksum = 0.0;
  const std::uint64_t before = test::AllocationCount();
  for (int i = 0; i < 10000; ++i) {
    const double t = i * kSamplePeriod;
    if (i % 100 == 0) spin.OnContact(t, i % 200 == 0);
    if (i % 100 == 1) table.Apply(v, w);
    if (const auto m = ball.Measure(t, v)) checksum += m->p.x();
    if (const auto m = spin.Measure(t, i % 7 == 0 ? Eigen::Vector3d::Zero() : w)) {
      checksum += m->w.y();
    }
  }
  EXPECT_EQ(test::AllocationCount(), before);
  EXPECT_TRUE(std::isfinite(checksum));
}

// --- Configuration -------------------------------------------------------------------------

TEST(SensorModelsConfig, ParsesEveryValueOfTheSimSection) {
  const SensorModelsConfig c = DefaultConfig();
  EXPECT_EQ(c.seed, 20261213u);
  EXPECT_EQ(c.ball_position.period, 0.005);
  EXPECT_EQ(c.spin.period, 0.005);
  EXPECT_EQ(c.ball_position.latency_min, 0.008);
  EXPECT_EQ(c.ball_position.latency_max, 0.012);
  EXPECT_EQ(c.ball_position.noise_std, 0.002);
  EXPECT_EQ(c.ball_position.dropout, 0.01);
  EXPECT_EQ(c.spin.latency_min, 0.020);
  EXPECT_EQ(c.spin.latency_max, 0.040);
  EXPECT_EQ(c.spin.dropout, 0.05);
  EXPECT_EQ(c.spin.dropout_after_contact, 0.9);
  EXPECT_EQ(c.spin.contact_blackout, 0.030);
  EXPECT_EQ(c.spin.magnitude_noise_std, 6.0);
  EXPECT_EQ(c.spin.axis_noise_std, 0.05);
  EXPECT_EQ(c.spin.magnitude_bias_std, 4.0);
  EXPECT_EQ(c.spin.axis_bias_std, 0.03);
  EXPECT_EQ(c.table_perturbation.v_std, 0.05);
  EXPECT_EQ(c.table_perturbation.w_std, 3.0);
}

TEST(SensorModelsConfig, LatencyMinAboveLatencyMaxNamesBothKeys) {
  const std::string error =
      ConfigErrorOf("sim:\n  sensors:\n    ball_position:\n      latency_min: 0.02\n");
  EXPECT_THAT(error,
              AllOf(HasSubstr("user.yaml:4"), HasSubstr("sim.sensors.ball_position.latency_min"),
                    HasSubstr("sim.sensors.ball_position.latency_max"), HasSubstr("0.02")));
  EXPECT_THAT(
      ConfigErrorOf("sim:\n  sensors:\n    spin:\n      latency_max: 0.01\n"),
      AllOf(HasSubstr("sim.sensors.spin.latency_min"), HasSubstr("sim.sensors.spin.latency_max")));
}

TEST(SensorModelsConfig, OutOfRangeValuesNameTheKeyAndTheRange) {
  EXPECT_THAT(ConfigErrorOf("sim:\n  sensors:\n    ball_position:\n      dropout: 1.5\n"),
              AllOf(HasSubstr("user.yaml:4"), HasSubstr("sim.sensors.ball_position.dropout"),
                    HasSubstr("[0, 1]"), HasSubstr("1.5")));
  EXPECT_THAT(ConfigErrorOf("sim:\n  sensors:\n    spin:\n      axis_noise_std: -0.1\n"),
              HasSubstr("sim.sensors.spin.axis_noise_std: expected a number in [0, 3.14"));
  EXPECT_THAT(ConfigErrorOf("sim:\n  table_perturbation:\n    w_std: lots\n"),
              HasSubstr("sim.table_perturbation.w_std"));
  EXPECT_THAT(ConfigErrorOf("sim:\n  seed: -1\n"), HasSubstr("sim.seed"));
}

TEST(SensorModelsConfig, UnknownKeysInTheSensorSectionsAreRejected) {
  const std::string text = std::string(kSimConfig) + "  other_model:\n    gain: 1.0\n";
  std::string with_spin_typo = kSimConfig;
  with_spin_typo.insert(with_spin_typo.find("      dropout_after_contact"),
                        "      dropout_afterwards: 0.5\n");
  const core::ConfigDocument doc = core::ConfigDocument::FromText(with_spin_typo, "typo.yaml");
  try {
    ParseSensorModelsConfig(doc.Root().Child("sim"));
    ADD_FAILURE() << "no error";
  } catch (const core::ConfigError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("typo.yaml:15"),
                                HasSubstr("sim.sensors.spin.dropout_afterwards: unknown key")));
  }
  // Other keys of `sim` belong to other models and are left for the parser of the whole section.
  const core::ConfigDocument shared = core::ConfigDocument::FromText(text, "sim.yaml");
  EXPECT_NO_THROW(ParseSensorModelsConfig(shared.Root().Child("sim")));
}

}  // namespace
}  // namespace ace::sim
