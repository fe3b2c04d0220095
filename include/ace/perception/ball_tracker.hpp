// The ball tracker (issue 4, deliverable 6): an extended Kalman filter on the ball's position and
// velocity whose process model is the physics module's flight model through its contacts
// (physics::BallPredictor: gravity, drag, the Magnus force of the spin given, table bounces),
// updated by the triangulated positions with their covariances. Its Jacobian is the predictor's,
// by finite differences, so a bounce inside a prediction step is linearised through the contact
// model too. Measurements that do not fit the prediction (a racket hit, a wrong triangulation)
// are gated out; a run of them restarts the track. docs/perception.md, "Tracking".
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "ace/physics/predictor.hpp"

namespace ace::perception {

struct BallTrackerSettings {
  // White-noise acceleration spectral density per axis, for what the flight model misses
  // (air, a spin estimate's error) [m^2/s^3].
  double acceleration_noise = 0.05;
  // Added to the velocity's variance per axis at a table bounce the prediction crosses (the
  // contact model's own error) [m/s].
  double bounce_velocity_noise = 0.05;
  // The velocity's standard deviation per axis when a track starts from one position [m/s].
  double initial_velocity_std = 10.0;
  // Gate: the squared Mahalanobis distance of an innovation beyond which a measurement is
  // refused (16.27: chi-square with 3 degrees of freedom at 0.999).
  double gate = 16.27;
  // This many refused measurements in a row restart the track from the latest one.
  int restart_after = 3;
  // Without a measurement for this long the track is lost [s].
  double lost_after = 0.1;
  // Added to each measurement's covariance per axis [m]: the centroid's bias from the sphere's
  // projection, the calibration's error.
  double measurement_floor = 0.0003;
};

enum class TrackStatus : int { kNone = 0, kTracking, kLost };
const char* ToString(TrackStatus status);

enum class TrackUpdate : int {
  kStarted = 0,  // no track before (or lost): started at this position
  kUpdated,
  kGated,      // refused by the gate; the track went on by prediction
  kRestarted,  // the gate refused too many in a row: started again at this position
  kStale,      // older than the track's time: ignored
  kEnded,      // the prediction ended (net, floor, rolling): started again at this position
};
inline constexpr int kTrackUpdateCount = 6;
const char* ToString(TrackUpdate update);

struct TrackedBall {
  double t = 0.0;  // [s]
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();  // of (p, v)
};

// The track as a value: what another thread's tracker needs to predict as this one would (the gcs
// thread aims the mirrors with its own copy, fed through a mailbox).
struct TrackSnapshot {
  bool tracking = false;
  TrackedBall state;
  double last_measurement_t = 0.0;  // [s]
  Eigen::Vector3d spin = Eigen::Vector3d::Zero();
  std::uint32_t track_length = 0;
};

// Not thread-safe (its predictions share a work buffer): one per thread. Update, StateAt,
// Snapshot and Restore do not allocate.
class BallTracker {
 public:
  BallTracker(const physics::PhysicsParams& physics, const BallTrackerSettings& settings);

  // A triangulated position at time t [s] with its covariance [m^2].
  TrackUpdate Update(double t, const Eigen::Vector3d& p, const Eigen::Matrix3d& covariance);

  // Moves the track itself to time t by prediction (as Update would before its correction, so
  // that an Update at the same t does not predict again); false, leaving the track, without a
  // track, for t before the track's time, or if the flight ends before t.
  bool PredictTo(double t);

  // The spin the process model uses from now on (the spin estimate; zero until one is given).
  void SetSpin(const Eigen::Vector3d& w) { spin_ = w; }
  const Eigen::Vector3d& spin() const { return spin_; }

  // The state predicted to time t >= the track's time (the track itself is not changed); false
  // without a track or if the flight ends before t.
  bool StateAt(double t, TrackedBall& out) const;

  // The ball's predicted flight from the track's state to t_end, sampled every sample_dt, with
  // its contacts (for the policy and the gaze control). Reuses `out`'s capacity.
  void PredictTrajectory(double t_end, double sample_dt, physics::Trajectory& out) const;

  TrackStatus Status(double now) const;
  TrackSnapshot Snapshot() const;
  // Takes another tracker's track (its counts stay this tracker's own): Status, StateAt and
  // PredictTrajectory then answer as that tracker's would.
  void Restore(const TrackSnapshot& snapshot);
  // Points taken into the current track since it started (the start's included).
  std::uint32_t track_length() const { return track_length_; }
  const TrackedBall& state() const { return state_; }
  std::uint64_t count(TrackUpdate update) const { return counts_[static_cast<int>(update)]; }

 private:
  void Start(double t, const Eigen::Vector3d& p, const Eigen::Matrix3d& r);
  // The state at t >= from.t predicted from `from` (to may be from); false if the flight ended
  // first.
  bool Propagate(const TrackedBall& from, double t, TrackedBall& to) const;
  physics::BallState Lifted(const Eigen::Vector3d& p, const Eigen::Vector3d& v) const;

  physics::BallPredictor predictor_;
  BallTrackerSettings settings_;
  Eigen::Vector3d spin_ = Eigen::Vector3d::Zero();
  bool tracking_ = false;
  TrackedBall state_;
  double last_measurement_t_ = 0.0;
  int refused_in_a_row_ = 0;
  std::uint32_t track_length_ = 0;
  std::uint64_t counts_[kTrackUpdateCount] = {};
  mutable std::vector<physics::ContactEvent> events_;  // reserved once
};

}  // namespace ace::perception
