#include "ace/policy/model_based_striker.hpp"

#include "ace/sim/episode.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace ace::policy {

using core::NumberRange;

StrikerConfig ParseStrikerConfig(const core::ConfigNode& striker) {
  StrikerConfig c;
  c.window = sim::ParseStrikeWindow(striker);
  c.target_depth = striker.Number("target_depth", NumberRange::Closed(0.0, 1.37), "m");
  c.face_tilt = striker.Number("face_tilt_deg", NumberRange::Closed(-80.0, 80.0), "deg") *
                std::numbers::pi / 180.0;
  c.swing_time = striker.Number("swing_time", NumberRange::Positive(5.0), "s");
  c.follow_time = striker.Number("follow_time", NumberRange::Positive(5.0), "s");
  c.max_velocity_fraction = striker.Number("max_velocity_fraction", NumberRange::Positive(1.0), "");
  striker.ExpectNoOtherKeys();
  return c;
}

PolicyConfig ParsePolicyConfig(const core::ConfigNode& policy, double command_period) {
  PolicyConfig c;
  const double horizon = control::kPolicyHorizonSegments * command_period;
  c.period = policy.Number("period", NumberRange::Positive(horizon), "s");
  sim::CommandPeriodsIn(c.period, command_period, policy.path() + ".period");
  c.striker = ParseStrikerConfig(policy.Child("striker"));
  policy.ExpectNoOtherKeys();
  return c;
}

const char* ToString(StrikerPhase phase) {
  switch (phase) {
    case StrikerPhase::kReady:
      return "ready";
    case StrikerPhase::kSwing:
      return "swing";
    case StrikerPhase::kFollow:
      return "follow";
  }
  return "?";
}

ModelBasedStriker::ModelBasedStriker(sim::HitPlanner& hits, const control::StepPlanner& planner,
                                     std::span<const double> ready, const StrikerConfig& config)
    : hits_(hits),
      planner_(planner),
      ready_(ready.begin(), ready.end()),
      config_(config),
      horizon_(planner.segments() * planner.period()),
      follow_(ready.size()),
      seed_(Eigen::Map<const robot::JointVector>(ready.data(),
                                                 static_cast<Eigen::Index>(ready.size()))) {}

void ModelBasedStriker::Reset() {
  has_hit_ = false;
  stroke_hint_.reset();
  scan_ = {};
  bounce_t_ = std::numeric_limits<double>::quiet_NaN();
  seed_ =
      Eigen::Map<const robot::JointVector>(ready_.data(), static_cast<Eigen::Index>(ready_.size()));
}

std::optional<sim::HitPlanStatus> ModelBasedStriker::Observe(double t,
                                                             const physics::BallState& ball,
                                                             double y_desired) {
  if (has_hit_ && t >= hit_.t_hit) {
    // The hit is due or past (the ball is struck or gone by): its follow-through runs out
    // before the next ball is planned for.
    if (t < hit_.t_hit + config_.follow_time) return std::nullopt;
    has_hit_ = false;
  }
  if (ball.v.x() >= 0.0) {
    // Flying away: the next ball towards the robot is another one, searched afresh.
    stroke_hint_.reset();
    scan_ = {};
    bounce_t_ = std::numeric_limits<double>::quiet_NaN();
    return std::nullopt;
  }
  sim::HitRequest request;
  request.window = config_.window;
  request.target.landing = {config_.target_depth, y_desired};
  request.target.face_tilt = config_.face_tilt;
  request.max_velocity_fraction = config_.max_velocity_fraction;
  // The hitting point comes within a flight across the table: no need to look further.
  request.horizon = kPredictionHorizon;
  request.quick_search = true;
  // Once the predicted bounce is past, the prediction starts after it.
  if (t >= bounce_t_) request.bounced_at = bounce_t_;
  // From the last plan's joints: the hitting pose moves little from step to step.
  const sim::HitPlanStatus status =
      hits_.Plan(ball, t, request, seed_, hit_, stroke_hint_ ? &*stroke_hint_ : nullptr, &scan_);
  // The next step's search starts from this step's stroke whether or not the pose worked, and
  // the bounce is remembered whether or not there was a stroke.
  stroke_hint_ = hits_.last_stroke();
  if (!std::isnan(hits_.last_bounce())) bounce_t_ = hits_.last_bounce();
  // Keep a plan that is under way rather than drop the swing on one bad estimate.
  if (status != sim::HitPlanStatus::kPlanned) return status;
  has_hit_ = true;
  seed_ = hit_.q;
  for (std::size_t j = 0; j < ready_.size(); ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    const double rest = hit_.q(i) + 0.5 * hit_.qd(i) * config_.follow_time;
    follow_[j] =
        sim::Quintic::Between(hit_.q(i), hit_.qd(i), 0.0, rest, 0.0, 0.0, config_.follow_time);
  }
  return status;
}

StrikerPhase ModelBasedStriker::phase(double t) const {
  if (!has_hit_) return StrikerPhase::kReady;
  if (t < hit_.t_hit) {
    return hit_.t_hit - t <= config_.swing_time ? StrikerPhase::kSwing : StrikerPhase::kReady;
  }
  return t < hit_.t_hit + config_.follow_time ? StrikerPhase::kFollow : StrikerPhase::kReady;
}

void ModelBasedStriker::Reference(std::size_t j, double t, double te,
                                  const control::JointSample& start, double& q, double& qd) const {
  double qdd = 0.0;
  q = ready_[j];
  qd = 0.0;
  if (!has_hit_) return;
  const auto i = static_cast<Eigen::Index>(j);
  const double t_hit = hit_.t_hit;
  if (te >= t_hit) {
    // On the follow-through, then at the ready pose again.
    if (te < t_hit + config_.follow_time) follow_[j].At(te - t_hit, q, qd, qdd);
    return;
  }
  if (t_hit - t > config_.swing_time) return;  // waiting at the ready pose
  // From where the joint is now to the hitting state (te < t_hit, so more than a horizon
  // away), re-planned every step.
  const sim::Quintic swing =
      sim::Quintic::Between(start.q, start.qd, start.qdd, hit_.q(i), hit_.qd(i), 0.0, t_hit - t);
  swing.At(te - t, q, qd, qdd);
}

void ModelBasedStriker::Act(double t, std::span<const control::JointSample> start,
                            std::span<double> action) {
  const std::size_t n = ready_.size();
  const double te = t + horizon_;
  for (std::size_t j = 0; j < n; ++j) {
    double q = 0.0;
    double qd = 0.0;
    Reference(j, t, te, start[j], q, qd);
    // Pull the reference into F, velocity first as the map goes (keep the velocity the swing
    // needs where F allows it, then the nearest position at that velocity), a hair inside so
    // that the inverse takes it.
    const control::JointActionMapper& mapper = planner_.mapper(static_cast<int>(j));
    mapper.Region(start[j], region_);
    double a_q = 0.0;
    double a_qd = 0.0;
    if (!region_.empty()) {
      constexpr double kInside = 1e-6;  // of the range
      const control::Interval v = region_.velocity;
      const double v_margin = kInside * (v.hi - v.lo);
      const double qd_in = std::clamp(qd, v.lo + v_margin, v.hi - v_margin);
      const control::Interval slice = region_.Slice(qd_in);
      const double q_margin = kInside * (slice.hi - slice.lo);
      const double q_in = std::clamp(q, slice.lo + q_margin, slice.hi - q_margin);
      if (q_in != q || qd_in != qd) ++clamped_;
      if (mapper.Inverse(start[j], q_in, qd_in, a_q, a_qd) != control::MapStatus::kOk) {
        a_q = a_qd = 0.0;
        ++refused_;
      }
    }
    action[j] = a_q;
    action[n + j] = a_qd;
  }
}

}  // namespace ace::policy
