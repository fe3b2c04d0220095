// Episodes, their rules and rewards, the scripted robot, and the simulator that runs them with
// the sensor models.
#include "ace/sim/episode.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

namespace ace::sim {
namespace {

using core::NumberRange;
using physics::BallState;
using physics::ContactEvent;
using physics::ContactSurface;

}  // namespace

std::int64_t CommandPeriodsIn(double period, double command_period, const std::string& key) {
  const double ratio = period / command_period;
  const double whole = std::round(ratio);
  if (whole >= 1.0 && std::abs(ratio - whole) <= 1e-9 * whole)
    return static_cast<std::int64_t>(whole);
  throw core::ConfigError(key + ": expected a whole multiple of robot.joint_dynamics." +
                          "command_period (" + std::to_string(command_period) + " s), got " +
                          std::to_string(period) + " s");
}

double MinimumEpisodeGap(const SensorModelsConfig& sensors) {
  return std::max(
      {sensors.ball_position.latency_max, sensors.spin.latency_max, sensors.spin.contact_blackout});
}

namespace {

std::vector<double> ReadyPose(const World& world) {
  return world.robot_config().ready;
}

}  // namespace

const char* ToString(Outcome outcome) {
  switch (outcome) {
    case Outcome::kMiss:
      return "miss";
    case Outcome::kHitNotReturned:
      return "hit_not_returned";
    case Outcome::kHitReturned:
      return "hit_returned";
  }
  return "?";
}

const char* ToString(EpisodeEnd end) {
  switch (end) {
    case EpisodeEnd::kOutOfPlay:
      return "out_of_play";
    case EpisodeEnd::kIllegal:
      return "illegal";
    case EpisodeEnd::kPassed:
      return "passed";
    case EpisodeEnd::kCollision:
      return "collision";
    case EpisodeEnd::kTimeLimit:
      return "time_limit";
    case EpisodeEnd::kHit:
      return "hit";
  }
  return "?";
}

SimConfig ParseSimConfig(const core::ConfigNode& sim, const SensorModelsConfig& sensors) {
  SimConfig c;
  c.robot = ParseWorldRobotConfig(sim.Child("robot"));

  const core::ConfigNode episode = sim.Child("episode");
  c.episode.max_duration = episode.Number("max_duration", NumberRange::Positive(600.0), "s");
  c.episode.pass_margin = episode.Number("pass_margin", NumberRange::Closed(-1.0, 3.0), "m");
  c.episode.gap = episode.Number("gap", NumberRange::Closed(MinimumEpisodeGap(sensors), 60.0),
                                 "s (at least every sensor's latency_max and the spin "
                                 "contact_blackout)");
  episode.ExpectNoOtherKeys();

  const core::ConfigNode reward = sim.Child("reward");
  const NumberRange any = NumberRange::Closed(-1e6, 1e6);
  RewardParams& r = c.reward;
  r.miss = reward.Number("miss", any);
  r.miss_distance_weight =
      reward.Number("miss_distance_weight", NumberRange::NonNegative(1e6), "1/m");
  r.miss_distance_cap = reward.Number("miss_distance_cap", NumberRange::NonNegative(100.0), "m");
  r.collision = reward.Number("collision", any);
  r.hit_not_returned = reward.Number("hit_not_returned", any);
  r.returned = reward.Number("returned", any);
  r.placement_scale = reward.Number("placement_scale", NumberRange::Positive(100.0), "m");
  r.spin_scale = reward.Number("spin_scale", NumberRange::Positive(1e4), "rad/s");
  reward.ExpectNoOtherKeys();

  const core::ConfigNode scripted = sim.Child("scripted");
  ScriptedConfig& s = c.scripted;
  s.window = ParseStrikeWindow(scripted);
  s.swing_time = scripted.Number("swing_time", NumberRange::Positive(5.0), "s");
  s.follow_time = scripted.Number("follow_time", NumberRange::Positive(5.0), "s");
  s.target_depth = scripted.Number("target_depth", NumberRange::Closed(0.0, 1.37), "m");
  s.face_tilt = scripted.Number("face_tilt_deg", NumberRange::Closed(-80.0, 80.0), "deg") *
                std::numbers::pi / 180.0;
  scripted.ExpectNoOtherKeys();
  return c;
}

double BallFrameSpinY(const Eigen::Vector3d& v, const Eigen::Vector3d& w) {
  const Eigen::Vector2d horizontal = v.head<2>();
  const double speed = horizontal.norm();
  if (!(speed > 0.0)) return 0.0;
  // y = z x u for the unit horizontal direction u = (ux, uy, 0): (-uy, ux, 0).
  return (-horizontal.y() * w.x() + horizontal.x() * w.y()) / speed;
}

double Reward(const EpisodeResult& result, const RewardParams& params) {
  if (result.end == EpisodeEnd::kCollision) return params.collision;
  switch (result.outcome) {
    case Outcome::kMiss:
      return params.miss - params.miss_distance_weight *
                               std::min(result.closest_approach, params.miss_distance_cap);
    case Outcome::kHitNotReturned:
      return params.hit_not_returned;
    case Outcome::kHitReturned: {
      const SkillState& skill = result.initial.skill;
      const double dy = std::abs(result.landing->p.y() - skill.y_desired);
      const double placement = 1.0 - dy / params.placement_scale;
      const double spin = std::clamp(result.landing_spin_y / params.spin_scale, -1.0, 1.0);
      return params.returned + skill.w_p * placement + skill.w_s * spin;
    }
  }
  return 0.0;
}

// ---- Controllers ---------------------------------------------------------------------------

HoldController::HoldController(const World& world) : ready_(ReadyPose(world)) {}

void HoldController::BeginEpisode(const World&, const InitialState&) {}

void HoldController::Command(double, std::span<robot::JointCommand> out) {
  for (std::size_t j = 0; j < out.size(); ++j)
    out[j] = {ready_[j], 0.0};
}

ScriptedStriker::ScriptedStriker(World& world, const ScriptedConfig& config)
    : world_(world), config_(config), planner_(world), ready_(ReadyPose(world)) {}

void ScriptedStriker::Reference(std::size_t j, double t, double& q, double& qd, double& qdd) const {
  // Quintic::At holds the ends: the ready pose before the swing, rest after the follow-through.
  if (t < t_hit_) {
    swing_[j].At(t - t_swing_, q, qd, qdd);
  } else {
    follow_[j].At(t - t_hit_, q, qd, qdd);
  }
}

void ScriptedStriker::BeginEpisode(const World& world, const InitialState& initial) {
  planned_ = false;
  HitRequest request;
  request.window = config_.window;
  request.target.landing = {config_.target_depth, initial.skill.y_desired};
  request.target.face_tilt = config_.face_tilt;
  const auto n = static_cast<Eigen::Index>(ready_.size());
  const robot::JointVector seed = Eigen::Map<const robot::JointVector>(ready_.data(), n);
  HitPlan hit;
  const double t0 = world.time();
  const HitPlanStatus status = planner_.Plan(world.ball(), t0, request, seed, hit);
  status_ = ToString(status);
  if (status != HitPlanStatus::kPlanned) return;

  t_hit_ = hit.t_hit;
  t_swing_ = std::max(t0, t_hit_ - config_.swing_time);
  swing_.resize(ready_.size());
  follow_.resize(ready_.size());
  for (std::size_t j = 0; j < ready_.size(); ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    const double rest = hit.q(i) + 0.5 * hit.qd(i) * config_.follow_time;
    swing_[j] = Quintic::Between(ready_[j], 0.0, 0.0, hit.q(i), hit.qd(i), 0.0, t_hit_ - t_swing_);
    follow_[j] = Quintic::Between(hit.q(i), hit.qd(i), 0.0, rest, 0.0, 0.0, config_.follow_time);
  }
  planned_ = true;
}

void ScriptedStriker::Command(double t, std::span<robot::JointCommand> out) {
  if (!planned_) {
    for (std::size_t j = 0; j < out.size(); ++j)
      out[j] = {ready_[j], 0.0};
    return;
  }
  const robot::JointDynamicsConfig& dynamics = world_.dynamics();
  const double period = dynamics.command_period;
  for (std::size_t j = 0; j < out.size(); ++j) {
    const robot::JointDynamicsParams& joint = dynamics.joints[j];
    double q = 0.0;
    double qd = 0.0;
    double qdd = 0.0;
    Reference(j, t + robot::FollowingLead(joint, period), q, qd, qdd);
    out[j] = robot::FollowingCommand(joint, q, qd, qdd);
  }
}

// ---- Simulator -----------------------------------------------------------------------------

Simulator::Simulator(const physics::PhysicsParams& physics,
                     const robot::JointDynamicsConfig& dynamics, const robot::JointLimits& limits,
                     const SensorModelsConfig& sensors, const SimConfig& sim)
    : sensors_config_(sensors),
      config_(sim),
      world_(physics, dynamics, limits, sim.robot, sensors.table_perturbation,
             core::Rng(sensors.seed).Fork(kTablePerturbationStream)),
      position_sensor_(sensors.ball_position, core::Rng(sensors.seed).Fork(kBallPositionStream)),
      spin_sensor_(sensors.spin, core::Rng(sensors.seed).Fork(kSpinStream)) {
  position_every_ = CommandPeriodsIn(sensors.ball_position.period, dynamics.command_period,
                                     "sim.sensors.ball_position.period");
  spin_every_ =
      CommandPeriodsIn(sensors.spin.period, dynamics.command_period, "sim.sensors.spin.period");
  gap_steps_ = CommandPeriodsIn(sim.episode.gap, dynamics.command_period, "sim.episode.gap");
  if (sim.episode.gap < MinimumEpisodeGap(sensors)) {
    throw core::ConfigError(
        "sim.episode.gap: expected at least every sensor's latency_max and "
        "the spin contact_blackout (" +
        std::to_string(MinimumEpisodeGap(sensors)) + " s), got " + std::to_string(sim.episode.gap) +
        " s");
  }
  commands_.resize(dynamics.joints.size());
  q_command_ = robot::JointVector::Zero(static_cast<Eigen::Index>(dynamics.joints.size()));
  pending_.reserve(64);
}

void Simulator::Measure(std::uint32_t, double t) {
  const auto insert = [this](const Pending& m) {
    auto at =
        std::upper_bound(pending_.begin(), pending_.end(), m.arrival(),
                         [](double arrival, const Pending& p) { return arrival < p.arrival(); });
    pending_.insert(at, m);
  };
  const BallState& ball = world_.ball();
  if (step_ % position_every_ == 0) {
    if (const auto m = position_sensor_.Measure(t, ball.p)) {
      Pending p;
      p.position = *m;
      insert(p);
    }
  }
  if (step_ % spin_every_ == 0) {
    if (const auto m = spin_sensor_.Measure(t, ball.w)) {
      Pending p;
      p.spin = true;
      p.spin_measurement = *m;
      insert(p);
    }
  }
}

void Simulator::Deliver(std::uint32_t episode, double until, EpisodeObserver* observer) {
  std::size_t n = 0;
  while (n < pending_.size() && pending_[n].arrival() <= until) {
    if (observer != nullptr) {
      if (pending_[n].spin) {
        observer->OnSpin(episode, pending_[n].spin_measurement);
      } else {
        observer->OnBallPosition(episode, pending_[n].position);
      }
    }
    ++n;
  }
  pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(n));
}

EpisodeResult Simulator::RunEpisode(const InitialState& initial, RobotController& controller,
                                    EpisodeObserver* observer) {
  EpisodeResult result;
  result.index = next_episode_++;
  result.initial = initial;
  result.t_start = time();
  const auto n = static_cast<Eigen::Index>(commands_.size());
  world_.Reset(result.t_start, initial.shot.State(),
               Eigen::Map<const robot::JointVector>(config_.robot.ready.data(), n));
  controller.BeginEpisode(world_, initial);
  // The opening shot left the opponent's racket: a contact event for the spin estimator (its
  // bias is redrawn, so every episode's stretches are independent), without the blackout (the
  // opponent's contact is not simulated).
  spin_sensor_.OnContact(result.t_start, false);
  if (observer != nullptr) {
    observer->OnEpisodeStart(result.index, result.t_start, initial);
    observer->OnTruth(result.index, result.t_start, world_.ball(), true, world_.robot());
  }
  Measure(result.index, result.t_start);

  // The rules of the incoming ball (docs/simulation.md, "Episodes").
  const bool serve = initial.shot.kind == ShotKind::kServe;
  bool served = false;   // a serve bounced on the server's half
  bool bounced = false;  // bounced on the robot's half
  bool hit = false;
  std::optional<EpisodeEnd> end;
  result.closest_approach = std::numeric_limits<double>::infinity();
  const auto approach = [&] {
    const double d = (world_.ball().p - world_.robot().racket.translation()).norm();
    result.closest_approach = std::min(result.closest_approach, d);
  };
  approach();

  while (!end) {
    const double t = world_.time();
    controller.Command(t, commands_);
    for (Eigen::Index j = 0; j < n; ++j)
      q_command_(j) = commands_[static_cast<std::size_t>(j)].q;
    if (world_.Collides(q_command_)) {
      end = EpisodeEnd::kCollision;
      break;
    }
    const WorldStep& step = world_.Step(commands_);
    ++step_;
    const double now = world_.time();
    // The observer hears everything in time order: measurements that arrived before each
    // contact, the contact, the rest that arrived by now, then the truth at now.
    for (const ContactEvent& contact : step.contacts) {
      Deliver(result.index, contact.t, observer);
      spin_sensor_.OnContact(contact);
      if (observer != nullptr) observer->OnContact(result.index, contact);
      if (end) continue;
      if (hit) {
        result.landing = contact;
        end = EpisodeEnd::kHit;
        continue;
      }
      switch (contact.surface) {
        case ContactSurface::kRacket:
          hit = true;
          result.hit = contact;
          world_.set_racket_enabled(false);
          break;
        case ContactSurface::kTable:
          if (contact.p.x() < 0.0) {
            if ((serve && !served) || bounced) end = EpisodeEnd::kIllegal;
            bounced = true;
          } else {
            if (!serve || served || bounced) end = EpisodeEnd::kIllegal;
            served = true;
          }
          break;
        case ContactSurface::kNet:
        case ContactSurface::kFloor:
          end = EpisodeEnd::kOutOfPlay;
          break;
      }
    }
    if (!hit) approach();
    Deliver(result.index, now, observer);
    if (observer != nullptr)
      observer->OnTruth(result.index, now, world_.ball(), world_.ball_in_flight(), world_.robot());
    Measure(result.index, now);
    if (end) break;
    if (step.ball_end) {
      end = hit ? EpisodeEnd::kHit : EpisodeEnd::kOutOfPlay;
    } else if (!hit && world_.ball().v.x() < 0.0 &&
               world_.ball().p.x() <
                   world_.robot().racket.translation().x() - config_.episode.pass_margin) {
      end = EpisodeEnd::kPassed;
    } else if (now - result.t_start >= config_.episode.max_duration) {
      end = hit ? EpisodeEnd::kHit : EpisodeEnd::kTimeLimit;
    }
  }
  result.end = *end;
  result.t_end = world_.time();
  if (hit) {
    const bool returned = result.landing && result.landing->surface == ContactSurface::kTable &&
                          result.landing->p.x() > 0.0;
    result.outcome = returned ? Outcome::kHitReturned : Outcome::kHitNotReturned;
    if (result.landing)
      result.landing_spin_y = BallFrameSpinY(result.landing->v_in, result.landing->w_in);
  }
  result.reward = Reward(result, config_.reward);
  if (observer != nullptr) observer->OnEpisodeEnd(result);
  // Measurements still in flight arrive within the gap, before the next episode starts.
  Deliver(result.index, std::numeric_limits<double>::infinity(), observer);
  step_ += gap_steps_;
  return result;
}

}  // namespace ace::sim
