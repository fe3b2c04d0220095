// Gaze control (issue 5, deliverable 3): the optics of a gaze-control system (GCS: an event camera
// behind a telephoto with an electrically tunable lens and two rotatable mirrors), where a point
// of the world appears in its image for given mirror angles, the mirror angles and the focus that
// put the ball at the centre of the hardware crop and in focus, and the controller that commands
// them from the tracker's prediction, ahead by the actuators' delay. docs/spin.md, "Gaze control",
// gives the geometry, the actuator model and the decisions.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ace/core/config.hpp"
#include "ace/perception/ball_tracker.hpp"
#include "ace/perception/camera_model.hpp"

namespace ace::spin {

// One actuated axis (a mirror's angle or the lens's focus): the command takes effect `latency`
// after it is sent, then the axis follows it as a first-order lag of -3 dB bandwidth
// `bandwidth_hz`, at most `max_rate` fast, within [min, max].
struct AxisDynamics {
  double min = 0.0;
  double max = 0.0;
  double max_rate = 0.0;      // [unit/s]
  double bandwidth_hz = 0.0;  // [Hz]
  double latency = 0.0;       // [s]

  double TimeConstant() const;  // 1 / (2 pi bandwidth) [s]
  // How far behind its command the axis is when following a ramp: latency + time constant [s].
  double Lag() const { return latency + TimeConstant(); }
};

// A mirror turning about `axis` through `pivot`; at angle 0 its normal is `normal_at_zero`.
struct Mirror {
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();            // world [m]
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();            // world, unit
  Eigen::Vector3d normal_at_zero = Eigen::Vector3d::UnitX();  // world, unit

  Eigen::Vector3d Normal(double angle) const;
};

// The two mirror angles (mechanical: the line of sight turns by twice as much) and the lens's
// focus, as the optical power that focuses a point at distance u: 1 / u [dioptres].
struct GcsState {
  std::array<double, 2> mirror = {0.0, 0.0};  // [rad]
  double focus = 0.0;                         // [1/m]
};

struct GcsGeometry {
  std::string name;
  // The event camera: its centre, its axes in the world (column 2 the optical axis), its focal
  // length in pixels. The principal point is the centre of the hardware crop.
  Eigen::Vector3d camera_centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d world_from_camera = Eigen::Matrix3d::Identity();
  double focal_px = 9000.0;
  double entrance_pupil = 0.025;  // the lens's aperture diameter, for the defocus blur [m]
  // The light from the ball meets mirror[1] (the aperture) first, then mirror[0], then the
  // camera.
  std::array<Mirror, 2> mirrors;
  std::array<AxisDynamics, 2> mirror_dynamics;
  AxisDynamics focus_dynamics;  // in dioptres
  // Each command carries a rate: the unit ramps from the commanded value at that rate, for at
  // most this long after the command took effect, then holds (a lost link stops the mirrors) [s].
  double command_timeout = 0.01;
  // The line of sight at zero angles, out of the aperture (world, unit).
  Eigen::Vector3d boresight = Eigen::Vector3d::UnitZ();
};

struct GazeConfig {
  double rate_hz = 500.0;  // commands per second to each GCS
  // Where the mirrors look while there is no track: where the opponent strikes [m].
  Eigen::Vector3d home_point = Eigen::Vector3d(1.6, 0.0, 1.0);
  // Delay compensation on (the default): aim at the ball's position predicted for when the
  // actuators get there (now plus their lag; the prediction also covers the perception's
  // latency). Off aims at the track's latest estimate as it is (for comparison).
  bool compensate_delay = true;
  std::vector<GcsGeometry> systems;
};

// Reads the `gcs` section (config/default.yaml); errors name the file, line and key.
GazeConfig ParseGazeConfig(const core::ConfigNode& gcs);

// Builds a unit's geometry from its mounting: the aperture (mirror[1]'s pivot), the boresight,
// the distances camera to mirror[0] and mirror[0] to mirror[1]. The layout is an XY galvo pair
// (docs/spin.md); the boresight must not be vertical (its local x axis is kept horizontal).
GcsGeometry MakeGalvoGcs(std::string name, const Eigen::Vector3d& aperture,
                         const Eigen::Vector3d& boresight, double camera_to_mirror,
                         double mirror_spacing);

// Where world point x appears, relative to the crop centre [px], with the mirrors at `state`;
// not finite when x is behind the camera's virtual image plane.
Eigen::Vector2d ImageOffset(const GcsGeometry& gcs, const GcsState& state,
                            const Eigen::Vector3d& x);
// The camera's centre as seen from the world through both mirrors (the virtual camera); the
// length of the light's path from x to the camera is |x - VirtualCentre|.
Eigen::Vector3d VirtualCentre(const GcsGeometry& gcs, const GcsState& state);
// The camera as the world sees it through the mirrors at `state`: a pinhole at VirtualCentre,
// its rotation the camera's composed with both reflections (two reflections make a proper
// rotation), the principal point at the centre of a width x height sensor (the crop's centre).
// Its projection of a point is ImageOffset plus the principal point; the event renderer takes it.
perception::CameraCalibration VirtualCamera(const GcsGeometry& gcs, const GcsState& state,
                                            int width, int height);
// The diameter of the defocus blur of a point at distance `distance` with the lens focused at
// `focus` dioptres [px]: focal_px * entrance_pupil * |focus - 1 / distance|.
double DefocusBlurPx(const GcsGeometry& gcs, double focus, double distance);

struct AimResult {
  GcsState state;             // within the actuators' limits
  bool converged = true;      // the solve reached 1e-3 px
  bool within_limits = true;  // false: not centred with a mirror held at its limit
};

// The focus, in dioptres within the lens's range, on x through the mirrors at `mirrors`.
double FocusFor(const GcsGeometry& gcs, const Eigen::Vector3d& x, const GcsState& mirrors);

// The mirror angles that put x at the crop centre (Gauss-Newton from `start`, which should be
// the previous command, within the limits: an axis held at a limit leaves the other to the
// least-squares step), and the focus for its path length. Never allocates.
AimResult Aim(const GcsGeometry& gcs, const Eigen::Vector3d& x, const GcsState& start);

struct GazeCommand {
  double t = 0.0;  // when it was computed and sent [s]
  // Each axis's target from when the command takes effect: state + rate x (time since then).
  // The state is aimed one lag ahead, so the axis, a lag behind its target, is there on time.
  GcsState state;
  GcsState rate;  // [rad/s], [1/(m s)]
  // False: not following a tracked ball (aimed at the home point, or the last command held
  // because the track could not be predicted).
  bool tracking = false;
  bool within_limits = true;
};

struct GazeCounters {
  std::uint64_t commands = 0;
  std::uint64_t home = 0;           // commands without a track
  std::uint64_t out_of_limits = 0;  // the ball could not be centred: a mirror at its limit
  std::uint64_t not_converged = 0;  // the aim did not reach 1e-3 px (no rate sent)
  std::uint64_t no_prediction = 0;  // the track could not be predicted to the aim time
};

// One per GCS. Update runs at GazeConfig::rate_hz on the gcs thread; it does not allocate.
class GazeController {
 public:
  GazeController(const GcsGeometry& gcs, const GazeConfig& config);

  // The command at time `now`: the mirrors aim at the ball predicted (through the tracker's
  // flight model) to now plus the mirrors' lag, the lens focuses on it at now plus the lens's lag
  // (extrapolated from there along the velocity), each with the rate that follows the ball on;
  // or both at the home point, at rest, when the tracker has no track.
  GazeCommand Update(double now, const perception::BallTracker& tracker);

  const GcsGeometry& geometry() const { return gcs_; }
  const GazeCounters& counters() const { return counters_; }

 private:
  GcsGeometry gcs_;
  Eigen::Vector3d home_point_;
  bool compensate_delay_;
  double period_;
  double mirror_lag_;
  double focus_lag_;
  GcsState last_;
  GazeCounters counters_;
};

}  // namespace ace::spin
