#include "ace/sim/event_camera.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "test_scale.hpp"

namespace ace::sim {
namespace {

constexpr double kRps = 2.0 * std::numbers::pi;  // rad/s per revolution per second

// A GCS camera 3 m from the ball, looking along +y: a 9000 px focal length (44 mm on the
// IMX636's 4.86 um pixels) makes the 40 mm ball 120 px across, in the middle of the crop.
perception::CameraCalibration GcsCamera() {
  return StraightOnGcsCamera(Eigen::Vector3d(0.0, 0.0, 0.9), 3.0, 9000.0);
}

// The ball at the camera's target, its logo (+z of the ball) facing the camera (world -y).
BallMotion FacingBall(const Eigen::Vector3d& w) {
  BallMotion m;
  m.p0 = Eigen::Vector3d(0.0, 0.0, 0.9);
  m.orientation0 =
      Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  m.w = w;
  return m;
}

EventCameraParams Noiseless() {
  EventCameraParams p;
  p.noise_rate_hz = 0.0;
  return p;
}

std::vector<spin::Event> Render(const EventCameraParams& params, const BallMotion& motion,
                                double duration, std::uint64_t seed = 1,
                                const SceneLighting& lighting = {}) {
  EventCameraRenderer renderer(GcsCamera(), params, BallAppearance{}, lighting, seed);
  std::vector<spin::Event> events;
  renderer.Render(motion, 0.0, duration, events);
  return events;
}

// The renderer runs some 300 times slower unoptimised under the sanitizers (36 s for a still
// ball's 10 ms). There the tests that would only run more of the same code are skipped: the
// ones kept (the print, ESIM's integral property, the stream's continuation) cover it.
constexpr const char* kReleaseOnly = "a longer rendering: the Release build runs it";

TEST(PrintedFace, RingBarAndBackMark) {
  const BallAppearance a;
  const PrintedFace face(a);
  const auto at = [](double polar, double azimuth) {
    return Eigen::Vector3d(std::sin(polar) * std::cos(azimuth), std::sin(polar) * std::sin(azimuth),
                           std::cos(polar));
  };
  EXPECT_EQ(face.Albedo(at(0.38, 1.0)), a.print_albedo);                    // on the ring
  EXPECT_EQ(face.Albedo(at(0.2, 0.0)), a.print_albedo);                     // on the bar (y = 0)
  EXPECT_EQ(face.Albedo(at(0.2, std::numbers::pi / 2)), a.ball_albedo);     // inside, off the bar
  EXPECT_EQ(face.Albedo(at(0.6, 0.3)), a.ball_albedo);                      // outside the logo
  EXPECT_EQ(face.Albedo(at(std::numbers::pi - 0.1, 2.0)), a.print_albedo);  // the back mark
  EXPECT_EQ(face.Albedo(at(std::numbers::pi / 2, 0.0)), a.ball_albedo);
}

TEST(EventCamera, AStillBallMakesNoEvents) {
  if (test::kSweepDivisor > 1) GTEST_SKIP() << kReleaseOnly;
  EXPECT_TRUE(Render(Noiseless(), FacingBall(Eigen::Vector3d::Zero()), 0.01).empty());
}

TEST(EventCamera, ASpinningBallsEventsLieOnItsImageInTimeOrder) {
  if (test::kSweepDivisor > 1) GTEST_SKIP() << kReleaseOnly;
  const std::vector<spin::Event> events = Render(
      Noiseless(), FacingBall(Eigen::Vector3d(0.3, 0.2, 1.0).normalized() * 100 * kRps), 0.01);
  ASSERT_GT(events.size(), 10000u);
  for (std::size_t i = 0; i < events.size(); ++i) {
    const spin::Event& e = events[i];
    // The ball's image: 60 px radius about the principal point (639.5, 359.5).
    ASSERT_LE(std::hypot(e.x - 639.5, e.y - 359.5), 61.5) << i;
    ASSERT_GE(e.t_us, 0);
    ASSERT_LE(e.t_us, 10000);
    if (i > 0) {
      ASSERT_LE(events[i - 1].t_us, e.t_us) << i;
    }
  }
}

// Without refractory losses a revolution makes the same crossings whatever its speed: two
// revolutions in 40 ms make twice the events of one.
TEST(EventCamera, EventsGrowWithTheSpinRate) {
  if (test::kSweepDivisor > 1) GTEST_SKIP() << kReleaseOnly;
  EventCameraParams params = Noiseless();
  params.refractory_us = 0;
  const Eigen::Vector3d axis = Eigen::Vector3d(0.0, 0.3, 1.0).normalized();
  const double one = static_cast<double>(Render(params, FacingBall(axis * 25 * kRps), 0.04).size());
  const double two = static_cast<double>(Render(params, FacingBall(axis * 50 * kRps), 0.04).size());
  EXPECT_GT(one, 10000.0);
  EXPECT_NEAR(two / one, 2.0, 0.1);
}

// ESIM's defining property: a pixel's events add up its change of log intensity to within one
// threshold (with no refractory losses and equal thresholds).
TEST(EventCamera, EachPixelsEventsIntegrateItsLogIntensityChange) {
  EventCameraParams params = Noiseless();
  params.threshold_sigma = 0.0;
  params.refractory_us = 0;
  const BallMotion motion = FacingBall(Eigen::Vector3d(1.0, 0.5, 0.2).normalized() * 60 * kRps);
  EventCameraRenderer renderer(GcsCamera(), params, BallAppearance{}, SceneLighting{}, 3);
  std::vector<spin::Event> events;
  renderer.Render(motion, 0.0, 0.004, events);
  const std::vector<double> begin = renderer.LogIntensity(motion, 0.0);
  const std::vector<double> end = renderer.LogIntensity(motion, 0.004);
  std::map<std::size_t, int> sum;  // pixel -> #ON - #OFF
  for (const spin::Event& e : events) {
    sum[static_cast<std::size_t>(e.y - params.crop_y) * 320 + (e.x - params.crop_x)] +=
        e.polarity ? 1 : -1;
  }
  ASSERT_GT(sum.size(), 1000u);
  int changed = 0;
  for (std::size_t i = 0; i < begin.size(); ++i) {
    const double change = end[i] - begin[i];
    const auto it = sum.find(i);
    const double integrated = params.threshold * (it == sum.end() ? 0 : it->second);
    ASSERT_LT(std::abs(change - integrated), params.threshold + 1e-9) << "pixel " << i;
    if (std::abs(change) > params.threshold) ++changed;
  }
  EXPECT_GT(changed, 100);
}

// The front of the ball moves +x (spin about +z seen from -y): the dark logo's leading edge
// darkens pixels ahead of it (OFF), its trailing edge brightens those behind (ON).
TEST(EventCamera, TheLogosLeadingEdgeMakesOffEventsAheadOfTheOnEvents) {
  if (test::kSweepDivisor > 1) GTEST_SKIP() << kReleaseOnly;
  const perception::CameraModel camera(GcsCamera());
  const double u_ahead = camera.Project(Eigen::Vector3d(0.01, 0.0, 0.9))->x();
  const double u_centre = camera.Project(Eigen::Vector3d(0.0, 0.0, 0.9))->x();
  const double direction = u_ahead > u_centre ? 1.0 : -1.0;  // image u along world +x
  const std::vector<spin::Event> events =
      Render(Noiseless(), FacingBall(Eigen::Vector3d::UnitZ() * 20 * kRps), 0.002);
  double on = 0, off = 0;
  int n_on = 0, n_off = 0;
  for (const spin::Event& e : events) {
    (e.polarity ? on : off) += e.x;
    ++(e.polarity ? n_on : n_off);
  }
  ASSERT_GT(n_on, 100);
  ASSERT_GT(n_off, 100);
  EXPECT_GT(direction * (off / n_off - on / n_on), 5.0);  // pixels
}

TEST(EventCamera, APixelsEventsKeepTheRefractoryPeriod) {
  if (test::kSweepDivisor > 1) GTEST_SKIP() << kReleaseOnly;
  EventCameraParams params = Noiseless();
  params.refractory_us = 300;
  EventCameraRenderer renderer(GcsCamera(), params, BallAppearance{}, SceneLighting{}, 4);
  std::vector<spin::Event> events;
  renderer.Render(FacingBall(Eigen::Vector3d(0.0, 1.0, 1.0).normalized() * 120 * kRps), 0.0, 0.01,
                  events);
  std::map<std::pair<int, int>, std::int64_t> last;
  for (const spin::Event& e : events) {
    const auto key = std::make_pair(static_cast<int>(e.x), static_cast<int>(e.y));
    const auto it = last.find(key);
    // Whole microseconds: the exact times were 300 us apart, their floors at least 299.
    if (it != last.end()) {
      ASSERT_GE(e.t_us - it->second, 299);
    }
    last[key] = e.t_us;
  }
  EXPECT_GT(renderer.refractory_losses(), 0u);
}

TEST(EventCamera, BackgroundNoiseHasItsRateAndASeed) {
  if (test::kSweepDivisor > 1) GTEST_SKIP() << kReleaseOnly;
  EventCameraParams params;
  params.noise_rate_hz = 50.0;
  params.refractory_us = 0;
  const BallMotion still = FacingBall(Eigen::Vector3d::Zero());
  const std::vector<spin::Event> a = Render(params, still, 0.01, 7);
  // 50 Hz x 102 400 pixels x 0.01 s = 51 200, Poisson: sigma 226.
  EXPECT_NEAR(static_cast<double>(a.size()), 51200.0, 4 * 226.0);
  EXPECT_EQ(a, Render(params, still, 0.01, 7));
  EXPECT_NE(a, Render(params, still, 0.01, 8));
  const auto on =
      std::count_if(a.begin(), a.end(), [](const spin::Event& e) { return e.polarity == 1; });
  EXPECT_NEAR(static_cast<double>(on) / static_cast<double>(a.size()), 0.5, 0.02);
}

TEST(EventCamera, AWindowMustContinueTheStream) {
  EventCameraRenderer renderer(GcsCamera(), Noiseless(), BallAppearance{}, SceneLighting{}, 1);
  std::vector<spin::Event> events;
  const BallMotion motion = FacingBall(Eigen::Vector3d::UnitZ() * 50 * kRps);
  renderer.Render(motion, 0.0, 0.001, events);
  renderer.Render(motion, 0.001, 0.002, events);
  EXPECT_THROW(renderer.Render(motion, 0.003, 0.004, events), std::invalid_argument);
  EventCameraParams off_sensor = Noiseless();
  off_sensor.crop_x = 1000;
  EXPECT_THROW(EventCameraRenderer(GcsCamera(), off_sensor, BallAppearance{}, SceneLighting{}, 1),
               std::invalid_argument);
}

// A camera turning with a ball that crosses its view (10 m/s, 0.1 m in 10 ms: some 300 px of a
// still camera's image) sees it stand still: a plain, unspinning ball then makes almost no
// events, where the still camera sees its edge sweep across the crop.
TEST(EventCamera, ACameraTurningWithTheBallSeesItStandStill) {
  if (test::kSweepDivisor > 1) GTEST_SKIP() << kReleaseOnly;
  BallAppearance plain;
  plain.print_albedo = plain.ball_albedo;
  BallMotion motion;
  motion.p0 = Eigen::Vector3d(-0.05, 0.0, 0.9);
  motion.v = Eigen::Vector3d(10.0, 0.0, 0.0);
  const perception::CameraCalibration still = GcsCamera();
  const Eigen::Vector3d centre = ViewOf(still).centre;
  const auto following = [&](double t) {
    CameraView view;
    view.world_from_camera = perception::LookAtRotation(centre, motion.Position(t)).transpose();
    view.centre = centre;
    return view;
  };
  const auto render = [&](bool follow) {
    EventCameraRenderer renderer(still, Noiseless(), plain, SceneLighting{}, 1);
    std::vector<spin::Event> events;
    for (int k = 0; k <= 20; ++k) {  // 0.5 ms calls, a GCS command period's order
      const double t0 = k == 0 ? 0.0 : (k - 1) * 0.0005;
      const double t1 = k * 0.0005;
      if (follow) {
        renderer.Render(motion, following(t1), t0, t1, events);
      } else {
        renderer.Render(motion, t0, t1, events);
      }
    }
    return events;
  };
  const std::vector<spin::Event> fixed = render(false);
  const std::vector<spin::Event> followed = render(true);
  ASSERT_GT(fixed.size(), 10000u);
  EXPECT_LT(followed.size(), fixed.size() / 100) << followed.size() << " of " << fixed.size();
}

// Out of focus, the ball's limb spreads over the blur circle: a pixel just outside the sharp
// limb brightens, the upper half of the white ball (lit from above, its intensity linear across
// the blur circle there) stays as it was, and the steepest step of the image flattens.
TEST(EventCamera, ALensOutOfFocusBlursTheBallsEdge) {
  BallAppearance plain;
  plain.print_albedo = plain.ball_albedo;
  const BallMotion motion = FacingBall(Eigen::Vector3d::Zero());
  const auto image = [&](double blur_px) {
    EventCameraRenderer renderer(GcsCamera(), Noiseless(), plain, SceneLighting{}, 1);
    std::vector<spin::Event> events;
    renderer.Render(motion, ViewOf(GcsCamera(), blur_px), 0.0, 0.0, events);
    return renderer.LogIntensity(motion, 0.0);
  };
  const std::vector<double> sharp = image(0.0);
  const std::vector<double> blurred = image(16.0);
  const EventCameraParams p;
  const auto at = [&](const std::vector<double>& img, int x, int y) {
    return img[static_cast<std::size_t>(y * p.crop_width + x)];
  };
  // The ball's image: 60 px in radius about the crop centre (159.5, 159.5).
  const int row = 160;
  const int outside = 160 + 60 + 3;
  EXPECT_EQ(at(sharp, outside, row), at(sharp, 0, 0));  // the background
  EXPECT_GT(at(blurred, outside, row), at(sharp, outside, row) + 0.5);
  EXPECT_NEAR(at(blurred, 160, 130), at(sharp, 160, 130), 2e-3);
  double steepest_sharp = 0.0, steepest_blurred = 0.0;
  for (int x = 1; x < p.crop_width; ++x) {
    steepest_sharp = std::max(steepest_sharp, std::abs(at(sharp, x, row) - at(sharp, x - 1, row)));
    steepest_blurred =
        std::max(steepest_blurred, std::abs(at(blurred, x, row) - at(blurred, x - 1, row)));
  }
  EXPECT_LT(steepest_blurred, 0.5 * steepest_sharp);
}

}  // namespace
}  // namespace ace::sim
