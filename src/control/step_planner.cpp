// One policy step for all joints: map, plan, check.
#include "ace/control/step_planner.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ace::control {
namespace {

// Setpoints may exceed a limit by the QP's tolerance: 1e-12 in the scaled jerks h^3 j is 1e-12 m
// or rad, 1e-9 per second, 1e-6 per second squared and 1e-3 per cubic second at 1 ms
// (jerk_trajectory.cpp). The check allows this fraction of each limit, and for the jerk at least
// twice the QP's tolerance (1e-6 of a jerk limit of 800 would be less than it).
constexpr double kLimitTolerance = 1e-6;

bool WithinLimits(const robot::JointLimit& l, const JointSample& s, const JointSample& previous,
                  double period, double jerk_tolerance) {
  const double range = l.position_max - l.position_min;
  return s.q >= l.position_min - kLimitTolerance * range &&
         s.q <= l.position_max + kLimitTolerance * range &&
         std::abs(s.qd) <= l.velocity * (1.0 + kLimitTolerance) &&
         std::abs(s.qdd) <= l.acceleration * (1.0 + kLimitTolerance) &&
         std::abs(s.qdd - previous.qdd) <=
             (l.jerk + std::max(kLimitTolerance * l.jerk, jerk_tolerance)) * period;
}

}  // namespace

const char* ToString(StepStatus status) {
  switch (status) {
    case StepStatus::kOk:
      return "ok";
    case StepStatus::kInvalidAction:
      return "invalid_action";
    case StepStatus::kOutsideSafeSet:
      return "outside_safe_set";
    case StepStatus::kQpFailed:
      return "qp_failed";
    case StepStatus::kLimitViolation:
      return "limit_violation";
    case StepStatus::kCollision:
      return "collision";
    case StepStatus::kResetInfeasible:
      return "reset_infeasible";
  }
  return "unknown";
}

StepPlanner::StepPlanner(const robot::JointLimits& limits, int segments, double period,
                         const robot::CollisionModel& model, double margin)
    : StepPlanner(limits, segments, period) {
  std::vector<double> lower, upper;
  for (const auto& joint : limits.joints) {
    lower.push_back(joint.position_min);
    upper.push_back(joint.position_max);
  }
  checker_ = std::make_unique<PathCollisionChecker>(model, lower, upper, margin);
  reset_knots_.resize(static_cast<std::size_t>(max_reset_knots_));
  const auto knots = static_cast<std::size_t>(max_path_knots());
  path_positions_.resize(knots * limits.joints.size());
  path_excursions_.resize(knots * limits.joints.size());
}

StepPlanner::StepPlanner(const robot::JointLimits& limits, int segments, double period)
    : segments_(segments),
      period_(period),
      reset_(limits.size()),
      pending_reset_(limits.size()),
      limits_(limits) {
  for (const auto& joint : limits.joints) {
    reset_configuration_.push_back(0.5 * (joint.position_min + joint.position_max));
    mappers_.emplace_back(joint, segments, period);
    planners_.emplace_back(segments, period);
  }
  // The planners' primal tolerance is in their scaled jerks h^3 j (jerk_trajectory.hpp).
  const double tolerance = planners_.front().solver().settings().primal_tolerance;
  qdd_tolerance_ = tolerance / (period * period);
  jerk_tolerance_ = tolerance / (period * period * period);
  const std::size_t n = limits.joints.size();
  setpoints_.resize(static_cast<std::size_t>(segments) * n);
  pending_.resize(setpoints_.size());
  scratch_.resize(static_cast<std::size_t>(segments));
  targets_.resize(n);
  pending_targets_.resize(n);
  double longest = 0.0;
  for (const auto& joint : limits.joints)
    longest = std::max(longest, MaxResetDuration(joint));
  // Knots 0 .. K of the reset, K stretches of kResetKnotPeriods covering the longest.
  max_reset_knots_ = static_cast<int>(std::ceil(longest / (kResetKnotPeriods * period))) + 2;
}

bool StepPlanner::SetResetConfiguration(std::span<const double> q) {
  if (q.size() != reset_configuration_.size()) return false;
  for (std::size_t j = 0; j < q.size(); ++j) {
    const robot::JointLimit& l = limits_.joints[j];
    if (!(q[j] >= l.position_min && q[j] <= l.position_max)) return false;
  }
  std::copy(q.begin(), q.end(), reset_configuration_.begin());
  return true;
}

StepStatus StepPlanner::Plan(std::span<const JointSample> start, std::span<const double> action,
                             bool warm_start) {
  const int n = joints();
  if (static_cast<int>(start.size()) != n || static_cast<int>(action.size()) != 2 * n) {
    return StepStatus::kInvalidAction;
  }
  for (const double a : action) {
    if (!(std::abs(a) <= 1.0)) return StepStatus::kInvalidAction;
  }
  qp_iterations_ = 0;
  for (int j = 0; j < n; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    const JointActionMapper& mapper = mappers_[ju];
    MappedTarget& target = pending_targets_[ju];
    const MapStatus mapped =
        mapper.Map(start[ju], action[ju], action[ju + static_cast<std::size_t>(n)], target);
    if (mapped != MapStatus::kOk) return StepStatus::kOutsideSafeSet;
    // The QP may exceed an inactive bound by its tolerance: give it the interval shrunk by
    // twice that, never so far as to lose the witness.
    const Interval qdd{std::min(target.qdd.lo + 2.0 * qdd_tolerance_, target.witness_qdd),
                       std::max(target.qdd.hi - 2.0 * qdd_tolerance_, target.witness_qdd)};
    const QpExit exit = planners_[ju].Plan(start[ju], target.q, target.qd, qdd, mapper.limits(),
                                           scratch_, warm_start);
    qp_iterations_ += planners_[ju].solver().iterations();
    if (exit != QpExit::kOptimal) return StepStatus::kQpFailed;
    // The safety check of every setpoint before the plan can be accepted.
    JointSample previous = start[ju];
    for (int k = 0; k < segments_; ++k) {
      const JointSample& s = scratch_[static_cast<std::size_t>(k)];
      if (!WithinLimits(mapper.limits(), s, previous, period_, 2.0 * jerk_tolerance_)) {
        return StepStatus::kLimitViolation;
      }
      previous = s;
      pending_[static_cast<std::size_t>(k * n + j)] = s;
    }
  }
  const std::span<const JointSample> terminal =
      std::span<const JointSample>(pending_).last(static_cast<std::size_t>(n));
  // (A reset longer than MaxResetDuration would be a bug; the check could not cover it.)
  if (!pending_reset_.Plan(terminal, reset_configuration_, limits_, period_) ||
      ResetKnots(pending_reset_) > max_reset_knots_) {
    return StepStatus::kResetInfeasible;
  }
  collision_check_ = {};
  if (checker_ && !CheckCollisions(start)) return StepStatus::kCollision;
  // Accepted: the plan being made becomes the plan (the old one's storage is the next scratch).
  std::swap(pending_, setpoints_);
  std::swap(pending_targets_, targets_);
  std::swap(pending_reset_, reset_);
  has_plan_ = true;
  return StepStatus::kOk;
}

int StepPlanner::ResetKnots(const ResetTrajectory& reset) const {
  return static_cast<int>(std::ceil(reset.duration() / (kResetKnotPeriods * period_))) + 1;
}

bool StepPlanner::CheckCollisions(std::span<const JointSample> start) {
  const int n = joints();
  const double h = period_;
  // How far joint j strays from state s over dt under a jerk of at most |jerk|.
  const auto excursion = [](const JointSample& s, double jerk, double dt) {
    return std::abs(s.qd) * dt + 0.5 * std::abs(s.qdd) * dt * dt +
           std::abs(jerk) * dt * dt * dt / 6.0;
  };
  const auto put = [&](int knot, int j, double q, double stray) {
    const auto i = static_cast<std::size_t>(knot * n + j);
    path_positions_[i] = q;
    path_excursions_[i] = stray;
  };
  // The start and the plan's samples, a period apart (the jerk of the stretch from sample k is
  // the difference of the accelerations); the plan's last sample starts the reset.
  for (int j = 0; j < n; ++j) {
    const double jerk_limit = mappers_[static_cast<std::size_t>(j)].limits().jerk;
    for (int k = 0; k < segments_; ++k) {
      const JointSample& s = k == 0 ? start[static_cast<std::size_t>(j)]
                                    : pending_[static_cast<std::size_t>((k - 1) * n + j)];
      put(k, j, s.q, excursion(s, jerk_limit, h));
    }
  }
  // The reset at its knots, kResetKnotPeriods apart until every joint is at rest; the last
  // knot is at rest at the reset configuration, where nothing strays.
  const double dt = kResetKnotPeriods * h;
  const int reset_knots = ResetKnots(pending_reset_);
  for (int j = 0; j < n; ++j) {
    const JointReset& reset = pending_reset_.joint(static_cast<std::size_t>(j));
    const double jerk_limit = mappers_[static_cast<std::size_t>(j)].limits().jerk;
    const std::span<JointSample> knots =
        std::span<JointSample>(reset_knots_).first(static_cast<std::size_t>(reset_knots));
    knots[0] = reset.start();
    reset.Sample(dt, knots.subspan(1));
    for (int i = 0; i < reset_knots; ++i) {
      const JointSample& s = knots[static_cast<std::size_t>(i)];
      put(segments_ + i, j, s.q, i + 1 < reset_knots ? excursion(s, jerk_limit, dt) : 0.0);
    }
  }
  collision_check_ = checker_->Check(path_positions_, path_excursions_, segments_ + reset_knots);
  return collision_check_.verdict == CollisionVerdict::kClear;
}

}  // namespace ace::control
