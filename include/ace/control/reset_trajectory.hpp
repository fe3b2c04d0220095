// Reset trajectories (issue 6, deliverable 5): from the terminal state of a plan to rest at a
// stationary reset configuration (the ready pose, or the prepare policy's), near time-optimal
// within every joint's position, velocity, acceleration and jerk limits. Each joint's reset is a
// few pieces of constant jerk, closed form up to one scalar root, so it is computed with every
// plan (microseconds) and is ready to be executed at once when the episode ends or the next plan
// is rejected. docs/control.md, "Reset trajectories".
#pragma once

#include <array>
#include <span>
#include <vector>

#include "ace/control/jerk_trajectory.hpp"
#include "ace/robot/joint_limits.hpp"

namespace ace::control {

// A stretch of constant jerk.
struct JerkPiece {
  double duration = 0.0;  // [s], > 0
  double jerk = 0.0;      // [../s^3]
};

// One joint's reset: pieces of constant jerk from `start` to rest at `goal`. The profile has one
// velocity extremum v_p after the start, where the acceleration is zero: the fastest change from
// the start to (v_p, 0), a cruise at v_p, the fastest change from (v_p, 0) to rest, with v_p
// found so that it stops at the goal, on the branch of v_p where the stop moves monotonically
// with it (reset_trajectory.cpp). Where that leaves a limit (a
// goal near a limit the start heads for, within the least excursion of any stop, or a start on
// the boundary of S, whose limits hold at the samples only), the joint stops with the least
// excursion, allowed the excess S allows between samples, and goes to the goal from rest.
class JointReset {
 public:
  static constexpr int kMaxPieces = 13;  // a stop (3 + 3), then 3 + cruise + 3

  // Plans the reset, to be sampled every `period` seconds; false (and the previous reset kept)
  // when the goal is outside the position limits or no profile of this form stays within the
  // limits (the start is outside the safe set S; from S there always is one). The profile keeps
  // the limits in continuous time, except that the braking from a start on S's boundary may
  // exceed them between samples by as much as S allows (reset_trajectory.cpp). Does not
  // allocate.
  bool Plan(const JointSample& start, double goal, const robot::JointLimit& limits, double period);

  const JointSample& start() const { return start_; }
  double goal() const { return goal_; }
  // Time from the start to rest at the goal [s].
  double duration() const { return duration_; }
  std::span<const JerkPiece> pieces() const {
    return std::span<const JerkPiece>(pieces_).first(static_cast<std::size_t>(count_));
  }
  // The state t seconds after the start (at rest at the goal from duration() on).
  JointSample At(double t) const;
  // The states at dt, 2 dt, ..., out.size() dt after the start, in one pass.
  void Sample(double dt, std::span<JointSample> out) const;

 private:
  JointSample start_;
  double goal_ = 0.0;
  double duration_ = 0.0;
  std::array<JerkPiece, kMaxPieces> pieces_{};
  int count_ = 0;
};

// The reset of every joint; each joint comes to rest on its own, the configuration is reached
// at duration(), the longest of them.
class ResetTrajectory {
 public:
  explicit ResetTrajectory(std::size_t joints = 0) : joints_(joints) {}

  // Plans every joint (the limits in joint order); false, and this reset left part-planned, when
  // a joint's Plan() fails. Does not allocate once sized.
  bool Plan(std::span<const JointSample> start, std::span<const double> goal,
            const robot::JointLimits& limits, double period);

  std::size_t joints() const { return joints_.size(); }
  const JointReset& joint(std::size_t j) const { return joints_[j]; }
  double duration() const;

 private:
  std::vector<JointReset> joints_;
};

// An upper bound of the duration of every reset Plan() accepts for a joint with these limits:
// the time-optimal braking from the worst corner of the limit box plus the time-optimal
// rest-to-rest move over the whole range, with room. Sizes the buffers that hold sampled resets
// (a longer reset would be refused by the step planner, not written past them).
double MaxResetDuration(const robot::JointLimit& limits);

}  // namespace ace::control
