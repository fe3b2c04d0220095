// The simulated court's gaze-control units as the robot has them (issue 5, deliverables 2 and 3,
// sim mode): each unit's GazeController follows a BallTracker fed with the ball-position
// sensor's measurements (and the spin sensor's estimates, as the pipeline's fusion would give
// them), SimulatedGcsOptics turn its mirrors and focus its lens, and an EventCameraRenderer
// renders the true ball through them (its virtual camera, the defocus of its lens). The
// recorder of `ace-tool sim run --render events` logs what it makes (app/sim_log.hpp).
// docs/spin.md, "The GCS units in the simulator".
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "ace/core/config.hpp"
#include "ace/core/random.hpp"
#include "ace/perception/ball_tracker.hpp"
#include "ace/physics/ball_state.hpp"
#include "ace/physics/params.hpp"
#include "ace/sim/event_camera.hpp"
#include "ace/sim/gcs_optics.hpp"
#include "ace/sim/sensor_models.hpp"
#include "ace/spin/gaze.hpp"

namespace ace::sim {

// The stream of the ball's orientation at each episode's start (the print's pose is random).
inline constexpr std::uint64_t kBallOrientationStream = 210;

// `sim.event_cameras`: the GCS event cameras' contrast-threshold model (the sensor, its crop and
// the ball's print are EventCameraParams' and BallAppearance's defaults).
struct EventCamerasConfig {
  EventCameraParams camera;
  BallAppearance appearance;
  SceneLighting lighting;
};
// Throws core::ConfigError naming the key.
EventCamerasConfig ParseEventCamerasConfig(const core::ConfigNode& node);

// What one unit did over one step of the simulation.
struct GcsUnitStep {
  std::vector<spin::Event> events;  // over the step, in time order
  // A command sent at the step's end (at the gaze rate), and where the unit was then.
  bool commanded = false;
  spin::GazeCommand command;
  spin::GcsState state;
  double tracking_error_px = std::numeric_limits<double>::quiet_NaN();  // the true ball's
  double blur_px = std::numeric_limits<double>::quiet_NaN();
};

class GcsEventCameras {
 public:
  // `period`: the simulation's step (the truth's period), of which the gaze period must be a
  // whole multiple; `tracker` the pipeline's tracker settings; `position_noise_std` what the
  // tracker takes each measurement's noise to be. Throws core::ConfigError for a gaze rate that
  // does not fit, std::invalid_argument for a camera the renderer refuses.
  GcsEventCameras(const spin::GazeConfig& gaze, const EventCamerasConfig& cameras,
                  const physics::PhysicsParams& physics,
                  const perception::BallTrackerSettings& tracker, double period,
                  double position_noise_std, std::uint64_t seed);
  ~GcsEventCameras();

  // The inputs the pipeline has, as they arrive (in time order, before the Step that passes
  // their arrival).
  void OnBallPosition(const BallPositionMeasurement& m);
  void OnSpin(const SpinMeasurement& m);
  // The ball was put somewhere new (an episode's start, after the pause between episodes): up to
  // the next Step's time the old ball lies where its flight ended, then the new one appears at its
  // place, in a new orientation.
  void OnBallReset();

  // The simulation reached time t with the true ball `ball`: renders every unit's events from
  // the previous step (the first call only starts the cameras), the ball moving along the chord
  // between the two states with the earlier one's spin, the mirrors and lens as their commands
  // moved them; then, at the gaze rate, sends each unit its next command. `out` gets one entry
  // per unit (its events vectors reused).
  void Step(double t, const physics::BallState& ball, std::vector<GcsUnitStep>& out);

  std::size_t units() const { return units_.size(); }
  const spin::GazeConfig& gaze() const { return gaze_; }
  const EventCameraParams& camera() const { return cameras_.camera; }
  const perception::BallTracker& tracker() const { return tracker_; }

 private:
  struct Unit;
  spin::GazeConfig gaze_;
  EventCamerasConfig cameras_;
  perception::BallTracker tracker_;
  double period_;
  double position_variance_;
  std::int64_t steps_per_command_ = 1;
  core::Rng orientation_rng_;
  std::vector<std::unique_ptr<Unit>> units_;
  bool started_ = false;
  bool reset_ = false;
  std::int64_t last_command_step_ = -1;
  double t_ = 0.0;
  physics::BallState ball_;                                    // at t_
  Eigen::Matrix3d orientation_ = Eigen::Matrix3d::Identity();  // the ball's, at t_
};

}  // namespace ace::sim
