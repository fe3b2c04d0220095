// Jerk-minimising joint trajectories as one small QP per joint; the formulation is in
// docs/control.md.
#include "ace/control/jerk_trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ace::control {
namespace {

// A jerk j held over segment i moves the state at sample k > i (m = k - i periods after the
// segment's start) by q: j h^3 (3m^2 - 3m + 1) / 6, qd: j h^2 (m - 1/2), qdd: j h.
double PositionGain(int m) {
  return (3.0 * m * m - 3.0 * m + 1.0) / 6.0;
}
double VelocityGain(int m) {
  return m - 0.5;
}

QpSettings PlannerSettings() {
  QpSettings s;
  // Constraint units are positions (x = h^3 j): 1e-12 m or rad, i.e. 1e-9 in velocity, 1e-6 in
  // acceleration and 1e-3 in jerk at h = 1 ms.
  s.primal_tolerance = 1e-12;
  return s;
}

}  // namespace

JerkTrajectoryPlanner::JerkTrajectoryPlanner(int segments, double period)
    : segments_(segments),
      period_(period),
      solver_(segments, segments + 3 + 3 * (segments - 1), PlannerSettings()) {
  if (segments < 1 || !(period > 0.0)) {
    throw std::invalid_argument(
        "JerkTrajectoryPlanner: need at least one segment and a period > 0");
  }
  const int T = segments_;
  const int general = 3 + 3 * (T - 1);
  rows_ = Eigen::MatrixXd::Zero(general, T);
  for (int i = 0; i < T; ++i) {
    rows_(0, i) = PositionGain(T - i);
    rows_(1, i) = VelocityGain(T - i);
    rows_(2, i) = 1.0;
  }
  for (int k = 1; k < T; ++k) {
    const int r = 3 + 3 * (k - 1);
    for (int i = 0; i < k; ++i) {
      rows_(r, i) = PositionGain(k - i);
      rows_(r + 1, i) = VelocityGain(k - i);
      rows_(r + 2, i) = 1.0;
    }
  }
  f_ = Eigen::VectorXd::Zero(T);
  jerks_ = Eigen::VectorXd::Zero(T);
  bl_ = Eigen::VectorXd::Zero(T + general);
  bu_ = Eigen::VectorXd::Zero(T + general);
  solver_.Setup(Eigen::MatrixXd::Identity(T, T), rows_, T);  // sum of squared (scaled) jerks
}

QpExit JerkTrajectoryPlanner::Plan(const JointSample& start, double q_target, double qd_target,
                                   const JointTrajectoryLimits& limits, std::span<JointSample> out,
                                   bool warm_start) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  return Plan(start, q_target, qd_target, Interval{-kInf, kInf}, limits, out, warm_start);
}

QpExit JerkTrajectoryPlanner::Plan(const JointSample& start, double q_target, double qd_target,
                                   Interval qdd_target, const JointTrajectoryLimits& limits,
                                   std::span<JointSample> out, bool warm_start) {
  const int T = segments_;
  const double h = period_;
  if (static_cast<int>(out.size()) != T) return QpExit::kInvalidInput;
  // The last sample's position and velocity are the equalities: a target outside the limits is
  // infeasible as such (and would otherwise meet the limit rows the equalities replace).
  if (q_target < limits.position_min || q_target > limits.position_max ||
      std::abs(qd_target) > limits.velocity ||
      Interval{std::max(qdd_target.lo, -limits.acceleration),
               std::min(qdd_target.hi, limits.acceleration)}
          .empty()) {
    return QpExit::kInfeasible;
  }
  const double h2 = h * h;
  const double h3 = h2 * h;
  for (int i = 0; i < T; ++i) {
    bl_(i) = -limits.jerk * h3;
    bu_(i) = limits.jerk * h3;
  }
  // Each row's value is the sample minus the start state's free motion to it.
  const auto free_q = [&](double t) { return start.q + t * start.qd + 0.5 * t * t * start.qdd; };
  const auto free_qd = [&](double t) { return start.qd + t * start.qdd; };
  const double t_end = T * h;
  bl_(T) = bu_(T) = q_target - free_q(t_end);
  bl_(T + 1) = bu_(T + 1) = h * (qd_target - free_qd(t_end));
  bl_(T + 2) = h2 * (std::max(qdd_target.lo, -limits.acceleration) - start.qdd);
  bu_(T + 2) = h2 * (std::min(qdd_target.hi, limits.acceleration) - start.qdd);
  for (int k = 1; k < T; ++k) {
    const int r = T + 3 + 3 * (k - 1);
    const double t = k * h;
    bl_(r) = limits.position_min - free_q(t);
    bu_(r) = limits.position_max - free_q(t);
    bl_(r + 1) = h * (-limits.velocity - free_qd(t));
    bu_(r + 1) = h * (limits.velocity - free_qd(t));
    bl_(r + 2) = h2 * (-limits.acceleration - start.qdd);
    bu_(r + 2) = h2 * (limits.acceleration - start.qdd);
  }
  const QpExit exit = solver_.Solve(f_, bl_, bu_, warm_start);
  if (exit != QpExit::kOptimal) return exit;
  // The samples by the exact constant-jerk recursion.
  JointSample s = start;
  const Eigen::Ref<const Eigen::VectorXd> x = solver_.x();
  for (int i = 0; i < T; ++i) {
    const double j = x(i) / h3;
    jerks_(i) = j;
    s.q += h * s.qd + 0.5 * h2 * s.qdd + h3 / 6.0 * j;
    s.qd += h * s.qdd + 0.5 * h2 * j;
    s.qdd += h * j;
    out[static_cast<std::size_t>(i)] = s;
  }
  return exit;
}

}  // namespace ace::control
