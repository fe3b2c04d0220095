// CMax on the simulated GCS camera's events (issue 5): the spin comes back from rendered windows.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "ace/core/random.hpp"
#include "ace/sim/event_camera.hpp"
#include "ace/spin/cmax.hpp"
#include "test_scale.hpp"

namespace ace::sim {
namespace {

constexpr double kRps = 2.0 * std::numbers::pi;

perception::CameraCalibration GcsCamera() {
  return StraightOnGcsCamera(Eigen::Vector3d(0.0, 0.0, 0.9), 3.0, 9000.0);
}

struct Case {
  BallMotion motion;
  spin::CmaxWindow window;
};

// A window of `duration` seconds of a ball at the camera's target, random orientation.
Case RenderCase(const Eigen::Vector3d& w, double duration, std::uint64_t seed,
                const BallAppearance& appearance = BallAppearance{},
                const Eigen::Vector3d& velocity = Eigen::Vector3d::Zero()) {
  core::Rng rng(seed);
  Case c;
  c.motion.p0 = Eigen::Vector3d(0.0, 0.0, 0.9);
  const Eigen::Vector3d a(rng.Normal(), rng.Normal(), rng.Normal());
  c.motion.orientation0 =
      Eigen::AngleAxisd(rng.Uniform(0.0, 2.0 * std::numbers::pi), a.normalized())
          .toRotationMatrix();
  c.motion.w = w;
  c.motion.v = velocity;
  const perception::CameraCalibration calibration = GcsCamera();
  EventCameraRenderer renderer(calibration, EventCameraParams{}, appearance, SceneLighting{}, seed);
  std::vector<spin::Event> events;
  renderer.Render(c.motion, 0.0, duration, events);
  const perception::CameraModel camera(calibration);
  c.window.camera_centre = camera.centre();
  c.window.t_ref = duration / 2;
  c.window.ball_centre = c.motion.Position(c.window.t_ref);
  c.window.ball_velocity = c.motion.v;
  for (const spin::Event& e : events) {
    c.window.rays.push_back(camera.Ray(Eigen::Vector2d(e.x, e.y)));
    c.window.times.push_back((static_cast<double>(e.t_us) + 0.5) * 1e-6);
  }
  return c;
}

double AxisErrorDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 /
         std::numbers::pi;
}

// The fast estimator's typical error (the paper's online CNN: 8.8 % and 6.4 degrees) as the
// start: 10 % in magnitude, 8 degrees in axis.
Eigen::Vector3d PerturbedStart(const Eigen::Vector3d& w, bool faster) {
  return Eigen::AngleAxisd(8.0 * std::numbers::pi / 180.0, w.normalized().unitOrthogonal()) * w *
         (faster ? 1.1 : 0.9);
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// A window long enough for the ball to turn 2 rad at the starting spin, at least 10 ms: a slow
// spin turns the print too little in 10 ms for the objective to tell 10 % apart (at 10 rps its
// maximum was 5 % and 8 degrees off the truth, at a higher value than the truth's).
double WindowFor(const Eigen::Vector3d& start) {
  return std::clamp(2.0 / start.norm(), 0.010, 0.040);
}

// Under the sanitizers rendering is slow (12 s for this 3 ms window, minutes for the accuracy
// tests' windows): those run in the Release build, and this small window in both, so that the
// sanitizers see CMax on rendered events.
TEST(CmaxRendered, ASmallWindowConvergesInEveryBuild) {
  spin::CmaxConfig config;
  config.max_events = 600;
  config.min_events = 100;
  const spin::CmaxEstimator cmax(config);
  const Eigen::Vector3d w = Eigen::Vector3d(0.2, -0.4, 1.0).normalized() * 100 * kRps;
  const Eigen::Vector3d start = PerturbedStart(w, true);
  const Case c = RenderCase(w, 0.003, 500);
  const spin::CmaxResult r = cmax.Estimate(c.window, start);
  ASSERT_EQ(r.status, spin::CmaxStatus::kOk);
  EXPECT_LE(r.events_used, 600u);  // every n-th of the window's events
  EXPECT_GT(r.events_used, 500u);
  EXPECT_GT(r.objective, r.initial_objective);
  // From 10 % and 8 degrees off to within 3 % and 3 degrees, on 600 events.
  EXPECT_LT(std::abs(r.w.norm() - w.norm()) / w.norm(), 0.03);
  EXPECT_LT(AxisErrorDeg(r.w, w), 3.0);
}

// Issue 5's bad input, the print hidden (here: no print at all). At rest only the sensor's noise
// makes events: too few. Moving across the view at 2 m/s (far more than the gaze control leaves)
// the outline makes tens of thousands, and CMax would find a "spin" for them with a covariance
// as small as a real one's (3 rad/s): the contrast check refuses it, since the outline is
// sharpest unwarped.
TEST(CmaxRendered, AHiddenPrintGivesNoEstimate) {
  if (test::kSweepDivisor > 1)
    GTEST_SKIP() << "renders 40 ms of a moving ball: the Release build runs it";
  BallAppearance blank;
  blank.print_albedo = blank.ball_albedo;
  const spin::CmaxEstimator cmax;
  for (const double rps : {30.0, 120.0}) {
    const Eigen::Vector3d w = Eigen::Vector3d(0.3, -0.5, 0.8).normalized() * rps * kRps;
    const Eigen::Vector3d start = PerturbedStart(w, true);
    const Case still = RenderCase(w, WindowFor(start), 700, blank);
    EXPECT_EQ(cmax.Estimate(still.window, start).status, spin::CmaxStatus::kTooFewEvents);
    const Case moving = RenderCase(w, WindowFor(start), 700, blank, Eigen::Vector3d(2.0, 0.0, 0.0));
    const spin::CmaxResult r = cmax.Estimate(moving.window, start);
    EXPECT_EQ(r.status, spin::CmaxStatus::kNoContrast) << rps << " rps";
    EXPECT_GT(moving.window.rays.size(), 10000u);
  }
}

// Issue 5's bar: median errors <= 2 % in magnitude and <= 3 degrees in axis over 10-150 rps
// about random axes, on windows of the default GCS camera (10 ms from 32 rps up).
TEST(CmaxRendered, RecoversTheSpinFrom10To150RpsFromAFastEstimatesError) {
  if (test::kSweepDivisor > 1)
    GTEST_SKIP() << "minutes under the sanitizers: the Release build runs it";
  const spin::CmaxEstimator cmax;
  core::Rng rng(11);
  std::vector<double> magnitude_errors, axis_errors;
  const std::vector<double> rates = {10, 25, 50, 75, 100, 125, 150, 40, 90, 140};
  for (std::size_t i = 0; i < rates.size(); ++i) {
    const Eigen::Vector3d axis =
        Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()).normalized();
    const Eigen::Vector3d w = axis * rates[i] * kRps;
    const Eigen::Vector3d start = PerturbedStart(w, i % 2 == 0);
    const Case c = RenderCase(w, WindowFor(start), 300 + i);
    const spin::CmaxResult r = cmax.Estimate(c.window, start);
    ASSERT_EQ(r.status, spin::CmaxStatus::kOk) << rates[i] << " rps";
    const double magnitude = 100.0 * std::abs(r.w.norm() - w.norm()) / w.norm();
    const double axis_error = AxisErrorDeg(r.w, w);
    // No window may fail outright (a local maximum): the worst case within 5 % and 5 degrees.
    EXPECT_LT(magnitude, 5.0) << rates[i] << " rps";
    EXPECT_LT(axis_error, 5.0) << rates[i] << " rps";
    EXPECT_GT(r.objective, r.initial_objective);
    EXPECT_GT(r.objective, 3.0 * r.still_objective);  // the contrast bar is 2
    magnitude_errors.push_back(magnitude);
    axis_errors.push_back(axis_error);
  }
  EXPECT_LE(Median(magnitude_errors), 2.0);
  EXPECT_LE(Median(axis_errors), 3.0);
  std::cout << "CMax on " << rates.size() << " windows: magnitude error median "
            << Median(magnitude_errors) << " %, worst "
            << *std::max_element(magnitude_errors.begin(), magnitude_errors.end())
            << " %; axis error median " << Median(axis_errors) << " deg, worst "
            << *std::max_element(axis_errors.begin(), axis_errors.end()) << " deg\n";
}

// The covariance means what it says: over windows not used to calibrate the temperature, the
// median of e' S^-1 e is within a factor 4 of chi-square(3)'s median, 2.37 (a factor 2 in sigma).
TEST(CmaxRendered, TheCovarianceIsCalibratedOnOtherWindows) {
  if (test::kSweepDivisor > 1)
    GTEST_SKIP() << "minutes under the sanitizers: the Release build runs it";
  const spin::CmaxEstimator cmax;
  core::Rng rng(23);
  std::vector<double> chi2;
  for (int i = 0; i < 12; ++i) {
    const Eigen::Vector3d w =
        Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()).normalized() *
        rng.Uniform(10.0, 150.0) * kRps;
    const Eigen::Vector3d start = PerturbedStart(w, i % 2 == 1);
    const Case c = RenderCase(w, WindowFor(start), 400 + static_cast<std::uint64_t>(i));
    const spin::CmaxResult r = cmax.Estimate(c.window, start);
    ASSERT_EQ(r.status, spin::CmaxStatus::kOk);
    const Eigen::Vector3d e = r.w - w;
    chi2.push_back(e.dot(r.covariance.inverse() * e));
  }
  std::cout << "CMax covariance: median of e' S^-1 e " << Median(chi2)
            << " (chi-square(3): 2.37)\n";
  EXPECT_GT(Median(chi2), 2.37 / 4.0);
  EXPECT_LT(Median(chi2), 2.37 * 4.0);
}

}  // namespace
}  // namespace ace::sim
