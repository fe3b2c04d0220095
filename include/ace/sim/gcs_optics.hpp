// The simulated optics of a gaze-control unit (issue 5, deliverable 3, sim mode): its two mirrors
// and its tunable lens as the actuators the controller commands, each axis with the latency,
// first-order bandwidth, rate limit and range of spin::AxisDynamics; and what the camera then
// sees of the ball: its offset from the crop centre and its defocus blur. docs/spin.md, "Gaze
// control".
#pragma once

#include <deque>

#include <Eigen/Core>

#include "ace/spin/gaze.hpp"

namespace ace::sim {

class SimulatedGcsOptics {
 public:
  // Starts at rest at `initial` (clamped to the limits), at time t0.
  SimulatedGcsOptics(const spin::GcsGeometry& gcs, const spin::GcsState& initial, double t0);

  // A command sent at command.t (not before the last one). Each axis takes it up after its
  // latency: from then on its target is the commanded value moving at the commanded rate, for at
  // most the unit's command_timeout, then held.
  void Send(const spin::GazeCommand& command);
  // Moves the actuators to time t (not before the current time), in steps of at most 50 us.
  void Advance(double t);

  double time() const { return t_; }
  const spin::GcsState& state() const { return state_; }
  const spin::GcsGeometry& geometry() const { return gcs_; }

  // Where the ball centre `p` is, relative to the crop centre [px], and how far that is.
  Eigen::Vector2d BallOffset(const Eigen::Vector3d& p) const;
  double TrackingErrorPx(const Eigen::Vector3d& p) const { return BallOffset(p).norm(); }
  // The defocus blur of the ball centre at p [px].
  double DefocusPx(const Eigen::Vector3d& p) const;

 private:
  void Step(double dt);
  // Where axis `axis` (0, 1 mirrors, 2 lens) is driven to at time t: by the latest command sent
  // at least its latency before t, or to where it started before any.
  double TargetOf(int axis, double t) const;

  spin::GcsGeometry gcs_;
  spin::GcsState state_;
  spin::GcsState initial_;
  double t_;
  double longest_latency_ = 0.0;  // of the three axes [s]
  std::deque<spin::GazeCommand> sent_;
};

}  // namespace ace::sim
