#include "ace/spin/gaze.hpp"

#include <cmath>
#include <optional>
#include <string>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "ace/core/random.hpp"
#include "source_tree.hpp"

namespace ace::spin {
namespace {

GazeConfig DefaultGazeConfig() {
  const core::ConfigDocument doc = core::ConfigDocument::FromFile(test::DefaultConfigPath());
  return ParseGazeConfig(doc.Root().Child("gcs"));
}

std::string ConfigErrorOf(const std::string& assignment) {
  core::ConfigDocument doc = core::ConfigDocument::FromFile(test::DefaultConfigPath());
  try {
    doc.Set(assignment);
    ParseGazeConfig(doc.Root().Child("gcs"));
  } catch (const core::ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

// The ray from the camera centre along its optical axis, traced through both mirror planes: its
// last point and direction, and the length of the path up to `x` (x's distance along the last
// leg). An independent check of the virtual-image model ImageOffset uses.
struct Traced {
  Eigen::Vector3d origin;
  Eigen::Vector3d direction;
  double length_to_mirror_1 = 0.0;
};
Traced TraceOpticalAxis(const GcsGeometry& g, const GcsState& s) {
  Eigen::Vector3d origin = g.camera_centre;
  Eigen::Vector3d direction = g.world_from_camera.col(2);
  double length = 0.0;
  for (int i : {0, 1}) {
    const Eigen::Vector3d n = g.mirrors[i].Normal(s.mirror[i]);
    const double along = n.dot(g.mirrors[i].pivot - origin) / n.dot(direction);
    origin += along * direction;
    length += along;
    direction -= 2.0 * n.dot(direction) * n;
  }
  return {origin, direction, length};
}

TEST(GazeGeometry, ZeroAnglesLookAlongTheBoresight) {
  const GazeConfig config = DefaultGazeConfig();
  ASSERT_EQ(config.systems.size(), 3u);
  for (const GcsGeometry& g : config.systems) {
    const Eigen::Vector3d x = g.mirrors[1].pivot + 3.0 * g.boresight;
    const GcsState zero;
    EXPECT_LT(ImageOffset(g, zero, x).norm(), 1e-9) << g.name;
    // The path: camera to mirror 0, mirror 0 to the aperture, the aperture to x.
    EXPECT_NEAR((x - VirtualCentre(g, zero)).norm(), 0.05 + 0.03 + 3.0, 1e-12) << g.name;
  }
}

TEST(GazeGeometry, TheLineOfSightTurnsTwiceTheApertureMirrorsAngle) {
  const GcsGeometry g = DefaultGazeConfig().systems[0];
  // Turning the boresight by alpha about the aperture mirror's axis (through its pivot, where the
  // line of sight meets it at any angle of mirror 0 = 0) needs exactly alpha / 2.
  for (double alpha : {-0.3, -0.05, 0.02, 0.4}) {
    const Eigen::Vector3d x =
        g.mirrors[1].pivot + 2.5 * (Eigen::AngleAxisd(alpha, g.mirrors[1].axis) * g.boresight);
    const AimResult aim = Aim(g, x, GcsState{});
    ASSERT_TRUE(aim.converged);
    EXPECT_NEAR(aim.state.mirror[0], 0.0, 1e-9);
    EXPECT_NEAR(std::abs(aim.state.mirror[1]), std::abs(alpha) / 2.0, 1e-7) << alpha;
  }
}

TEST(GazeGeometry, AimCentresPointsAcrossTheFieldOfRegardAndTheTracedRayHitsThem) {
  const GazeConfig config = DefaultGazeConfig();
  core::Rng rng(7);
  int aimed = 0;
  for (const GcsGeometry& g : config.systems) {
    const Eigen::Vector3d x_axis = g.mirrors[1].axis;
    const Eigen::Vector3d y_axis = g.boresight.cross(x_axis);
    for (int i = 0; i < 200; ++i) {
      // Up to 0.5 rad off the boresight each way (0.25 rad of mirror, inside the 0.35 limit).
      const double a = rng.Uniform(-0.5, 0.5);
      const double b = rng.Uniform(-0.5, 0.5);
      const double distance = rng.Uniform(1.5, 6.0);
      const Eigen::Vector3d direction =
          (g.boresight + std::tan(a) * x_axis + std::tan(b) * y_axis).normalized();
      const Eigen::Vector3d x = g.mirrors[1].pivot + distance * direction;
      const AimResult aim = Aim(g, x, GcsState{});
      ASSERT_TRUE(aim.converged) << g.name << " " << a << " " << b;
      ASSERT_TRUE(aim.within_limits);
      EXPECT_LT(ImageOffset(g, aim.state, x).norm(), 1e-3);
      // The optical axis traced through the mirrors passes through x, and the light's path
      // length is what the focus was set for.
      const Traced ray = TraceOpticalAxis(g, aim.state);
      const double along = ray.direction.dot(x - ray.origin);
      EXPECT_GT(along, 0.0);
      EXPECT_LT((ray.origin + along * ray.direction - x).norm(), 1e-6);
      EXPECT_NEAR(1.0 / aim.state.focus, ray.length_to_mirror_1 + along, 1e-6);
      ++aimed;
    }
  }
  EXPECT_EQ(aimed, 600);
}

TEST(GazeGeometry, APointBeyondTheLimitsIsNotCentredAndTheAnglesStayInside) {
  const GcsGeometry g = DefaultGazeConfig().systems[0];
  const double limit = g.mirror_dynamics[0].max;
  const Eigen::Vector3d x_axis = g.mirrors[1].axis;
  for (const Eigen::Vector3d& direction :
       {Eigen::Vector3d(g.boresight + 3.0 * x_axis), Eigen::Vector3d(-g.boresight),
        Eigen::Vector3d(g.boresight + 2.0 * g.boresight.cross(x_axis))}) {
    const AimResult aim = Aim(g, g.mirrors[1].pivot + 2.0 * direction.normalized(), GcsState{});
    EXPECT_FALSE(aim.within_limits);
    for (double angle : aim.state.mirror) {
      EXPECT_TRUE(std::isfinite(angle));
      EXPECT_LE(std::abs(angle), limit);
    }
    EXPECT_TRUE(std::isfinite(aim.state.focus));
  }
}

TEST(GazeGeometry, WithOneMirrorAtItsLimitTheOtherStillComesAsCloseAsItCan) {
  const GcsGeometry g = DefaultGazeConfig().systems[0];
  const Eigen::Vector3d x_axis = g.mirrors[1].axis;
  const Eigen::Vector3d y_axis = g.boresight.cross(x_axis);
  // Far beyond mirror 0's reach across, well within mirror 1's along y.
  const Eigen::Vector3d x =
      g.mirrors[1].pivot + 2.5 * (g.boresight + 3.0 * y_axis + 0.3 * x_axis).normalized();
  const AimResult aim = Aim(g, x, GcsState{});
  EXPECT_FALSE(aim.within_limits);
  EXPECT_FALSE(aim.converged);
  const int pinned = std::abs(aim.state.mirror[0]) == g.mirror_dynamics[0].max ? 0 : 1;
  ASSERT_EQ(std::abs(aim.state.mirror[pinned]), g.mirror_dynamics[pinned].max);
  // The free mirror sits where the offset is least: either way from it, the offset grows.
  const double offset = ImageOffset(g, aim.state, x).norm();
  for (double d : {-1e-4, 1e-4}) {
    GcsState moved = aim.state;
    moved.mirror[1 - pinned] += d;
    EXPECT_GT(ImageOffset(g, moved, x).norm(), offset) << d;
  }
}

TEST(GazeGeometry, TheVirtualCameraProjectsAsTheMirrorsDo) {
  const GazeConfig config = DefaultGazeConfig();
  core::Rng rng(9);
  for (const GcsGeometry& g : config.systems) {
    for (int i = 0; i < 50; ++i) {
      GcsState state;
      state.mirror = {rng.Uniform(-0.3, 0.3), rng.Uniform(-0.3, 0.3)};
      const perception::CameraCalibration calibration = VirtualCamera(g, state, 1280, 720);
      ASSERT_EQ(perception::CheckCalibration(calibration), "");  // a proper rotation among others
      const perception::CameraModel camera(calibration);
      // A point the line of sight passes near, 2 to 5 m out.
      const Eigen::Vector3d x =
          camera.centre() +
          rng.Uniform(2.0, 5.0) *
              camera.Ray(Eigen::Vector2d(rng.Uniform(500.0, 780.0), rng.Uniform(220.0, 500.0)));
      const std::optional<Eigen::Vector2d> pixel = camera.Project(x);
      ASSERT_TRUE(pixel.has_value());
      const Eigen::Vector2d expected = ImageOffset(g, state, x) + Eigen::Vector2d(639.5, 359.5);
      EXPECT_LT((*pixel - expected).norm(), 1e-6) << g.name;
    }
  }
}

TEST(GazeGeometry, DefocusBlurIsPupilTimesTheFocusError) {
  const GcsGeometry g = DefaultGazeConfig().systems[0];
  EXPECT_DOUBLE_EQ(DefocusBlurPx(g, 1.0 / 3.0, 3.0), 0.0);
  // 9000 px x 25 mm x 0.01 dioptres.
  EXPECT_NEAR(DefocusBlurPx(g, 1.0 / 3.0 + 0.01, 3.0), 2.25, 1e-9);
}

TEST(GazeConfig, BadValuesNameTheKey) {
  EXPECT_NE(ConfigErrorOf("gcs.units.side_left.boresight=[0, 0, 1]")
                .find("gcs.units.side_left.boresight"),
            std::string::npos);
  EXPECT_NE(ConfigErrorOf("gcs.lens.max_focus=0.0").find("gcs.lens.max_focus"), std::string::npos);
  EXPECT_NE(ConfigErrorOf("gcs.mirror.limit=2.0").find("gcs.mirror.limit"), std::string::npos);
  EXPECT_NE(ConfigErrorOf("gcs.mirror.bandwidth=-1").find("gcs.mirror.bandwidth"),
            std::string::npos);
  EXPECT_NE(ConfigErrorOf("gcs.command_timeout=0.001").find("gcs.command_timeout"),
            std::string::npos);  // shorter than the 2 ms between commands
  EXPECT_EQ(ConfigErrorOf("gcs.rate_hz=1000"), "(no error)");
}

// A tracker on a straight, gravity-free flight (so the expected point is easy to state).
perception::BallTracker StraightTracker(physics::PhysicsParams& physics) {
  physics.gravity.setZero();
  physics.rho = 0.0;
  return perception::BallTracker(physics, perception::BallTrackerSettings{});
}

TEST(GazeController, AimsAtTheHomePointWithoutATrackAndAheadByTheLagWithOne) {
  const GazeConfig config = DefaultGazeConfig();
  const GcsGeometry& g = config.systems[0];
  physics::PhysicsParams physics;
  perception::BallTracker tracker = StraightTracker(physics);
  GazeController controller(g, config);

  const GazeCommand idle = controller.Update(0.0, tracker);
  EXPECT_FALSE(idle.tracking);
  EXPECT_LT(ImageOffset(g, idle.state, config.home_point).norm(), 1e-3);
  EXPECT_EQ(controller.counters().home, 1u);

  const Eigen::Vector3d p0(1.2, 0.1, 1.0);
  const Eigen::Vector3d v(-8.0, 0.5, 0.0);
  const Eigen::Matrix3d r = Eigen::Matrix3d::Identity() * 1e-6;
  double t = 0.0;
  for (int i = 0; i < 10; ++i, t += 0.005)
    tracker.Update(t, p0 + v * t, r);
  const double now = t;  // 5 ms after the last point
  const GazeCommand command = controller.Update(now, tracker);
  ASSERT_TRUE(command.tracking);
  EXPECT_TRUE(command.within_limits);
  const double lag = g.mirror_dynamics[0].Lag();
  EXPECT_NEAR(lag, 0.0005 + 1.0 / (2.0 * 3.141592653589793 * 150.0), 1e-12);
  const Eigen::Vector3d ahead = p0 + v * (now + lag);
  EXPECT_LT(ImageOffset(g, command.state, ahead).norm(), 1.0);
  EXPECT_GT(ImageOffset(g, command.state, p0 + v * now).norm(), 20.0);
  const Eigen::Vector3d focus_point = p0 + v * (now + g.focus_dynamics.Lag());
  EXPECT_NEAR(command.state.focus, 1.0 / (focus_point - VirtualCentre(g, command.state)).norm(),
              1e-4);

  // The rate is what the next command will be: one period on, the state has moved by it.
  const GazeCommand next = controller.Update(now + 0.002, tracker);
  for (int i = 0; i < 2; ++i) {
    const double moved = (next.state.mirror[i] - command.state.mirror[i]) / 0.002;
    EXPECT_NEAR(command.rate.mirror[i], moved, 0.01 * std::abs(moved) + 1e-6) << i;
  }
  EXPECT_GT(std::abs(command.rate.mirror[0]) + std::abs(command.rate.mirror[1]), 0.5);
  EXPECT_NEAR(command.rate.focus, (next.state.focus - command.state.focus) / 0.002,
              0.01 * std::abs(command.rate.focus) + 1e-6);

  GazeConfig uncompensated = config;
  uncompensated.compensate_delay = false;
  GazeController plain(g, uncompensated);
  // Without compensation it aims at the latest point's estimate, one sample period old here.
  EXPECT_LT(ImageOffset(g, plain.Update(now, tracker).state, p0 + v * (now - 0.005)).norm(), 1.0);
}

}  // namespace
}  // namespace ace::spin
