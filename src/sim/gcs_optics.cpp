#include "ace/sim/gcs_optics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ace::sim {
namespace {

constexpr double kMaxStep = 50e-6;  // [s]

const spin::AxisDynamics& DynamicsOf(const spin::GcsGeometry& gcs, int axis) {
  return axis < 2 ? gcs.mirror_dynamics[axis] : gcs.focus_dynamics;
}

double& ValueOf(spin::GcsState& s, int axis) {
  return axis < 2 ? s.mirror[axis] : s.focus;
}
double ValueOf(const spin::GcsState& s, int axis) {
  return axis < 2 ? s.mirror[axis] : s.focus;
}

}  // namespace

SimulatedGcsOptics::SimulatedGcsOptics(const spin::GcsGeometry& gcs, const spin::GcsState& initial,
                                       double t0)
    : gcs_(gcs), state_(initial), t_(t0) {
  for (int axis = 0; axis < 3; ++axis) {
    const spin::AxisDynamics& d = DynamicsOf(gcs_, axis);
    ValueOf(state_, axis) = std::clamp(ValueOf(state_, axis), d.min, d.max);
  }
  initial_ = state_;
  for (int axis = 0; axis < 3; ++axis)
    longest_latency_ = std::max(longest_latency_, DynamicsOf(gcs_, axis).latency);
}

void SimulatedGcsOptics::Send(const spin::GazeCommand& command) {
  if (!sent_.empty() && command.t < sent_.back().t)
    throw std::invalid_argument("SimulatedGcsOptics::Send: a command sent before the last one");
  sent_.push_back(command);
}

double SimulatedGcsOptics::TargetOf(int axis, double t) const {
  const double latency = DynamicsOf(gcs_, axis).latency;
  for (auto it = sent_.rbegin(); it != sent_.rend(); ++it) {
    const double since = t - (it->t + latency);
    if (since >= -1e-12)
      return ValueOf(it->state, axis) +
             ValueOf(it->rate, axis) * std::clamp(since, 0.0, gcs_.command_timeout);
  }
  return ValueOf(initial_, axis);
}

void SimulatedGcsOptics::Step(double dt) {
  for (int axis = 0; axis < 3; ++axis) {
    const spin::AxisDynamics& d = DynamicsOf(gcs_, axis);
    // The target at the middle of the step (a ramp's mean over it).
    const double target = std::clamp(TargetOf(axis, t_ + 0.5 * dt), d.min, d.max);
    double& value = ValueOf(state_, axis);
    // The first-order response over dt, exactly for a constant target, then the rate limit.
    const double wanted = (target - value) * (1.0 - std::exp(-dt / d.TimeConstant()));
    const double max_move = d.max_rate * dt;
    value = std::clamp(value + std::clamp(wanted, -max_move, max_move), d.min, d.max);
  }
  t_ += dt;
  // A command is no longer needed once the next one has taken effect on every axis.
  while (sent_.size() > 1 && sent_[1].t + longest_latency_ <= t_)
    sent_.pop_front();
}

void SimulatedGcsOptics::Advance(double t) {
  if (t < t_) throw std::invalid_argument("SimulatedGcsOptics::Advance: time going back");
  while (t - t_ > 1e-12) {
    // Steps end where a command takes effect on an axis, so each step has one target per axis.
    double t_step = std::min(t, t_ + kMaxStep);
    for (const spin::GazeCommand& sent : sent_)
      for (int axis = 0; axis < 3; ++axis) {
        const double starts = sent.t + DynamicsOf(gcs_, axis).latency;
        if (starts > t_ + 1e-12 && starts < t_step) t_step = starts;
      }
    Step(t_step - t_);
  }
}

Eigen::Vector2d SimulatedGcsOptics::BallOffset(const Eigen::Vector3d& p) const {
  return spin::ImageOffset(gcs_, state_, p);
}

double SimulatedGcsOptics::DefocusPx(const Eigen::Vector3d& p) const {
  return spin::DefocusBlurPx(gcs_, state_.focus, (p - spin::VirtualCentre(gcs_, state_)).norm());
}

}  // namespace ace::sim
