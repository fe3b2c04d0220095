// The simulated court: ball and robot stepped together, contacts in continuous time.
#include "ace/sim/world.hpp"

#include <cmath>
#include <string>
#include <utility>

namespace ace::sim {
namespace {

using physics::BallState;
using physics::ContactEvent;
using physics::ContactSurface;

std::string JoinNames(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& name : names)
    out += (out.empty() ? "" : ", ") + name;
  return out;
}

// Throws unless `names` are the robot's joints in order; `what` says where they come from.
void RequireJointNames(const std::vector<std::string>& robot, const std::vector<std::string>& names,
                       const std::string& what) {
  if (names == robot) return;
  throw core::ConfigError(what + ": expected the joints of the robot model in its order (" +
                          JoinNames(robot) + "), got (" + JoinNames(names) + ")");
}

// The ready pose at rest, once the joint dynamics and the ready pose are known to name the
// model's joints in its order (so that the dynamics can be built from them).
std::vector<robot::JointState> RestAtReady(const robot::RobotKinematics& kinematics,
                                           const robot::JointDynamicsConfig& dynamics,
                                           const WorldRobotConfig& robot) {
  const std::vector<std::string>& names = kinematics.joint_names();
  std::vector<std::string> dynamics_names;
  for (const auto& joint : dynamics.joints)
    dynamics_names.push_back(joint.name);
  RequireJointNames(names, dynamics_names, "robot.joint_dynamics.joints");
  RequireJointNames(names, robot.ready_joints, "sim.robot.ready");
  std::vector<robot::JointState> states;
  states.reserve(robot.ready.size());
  for (const double x : robot.ready)
    states.push_back({x, 0.0});
  return states;
}

}  // namespace

WorldRobotConfig ParseWorldRobotConfig(const core::ConfigNode& robot) {
  using core::NumberRange;
  WorldRobotConfig c;
  c.urdf = robot.String("urdf");
  c.collision = robot.String("collision");
  const core::ConfigNode ready = robot.Child("ready");
  for (const std::string& name : ready.Keys()) {
    c.ready_joints.push_back(name);
    c.ready.push_back(ready.Number(name, NumberRange::Closed(-10.0, 10.0), "m or rad"));
  }
  ready.ExpectNoOtherKeys();
  const core::ConfigNode racket = robot.Child("racket");
  c.racket.radius = racket.Number("radius", NumberRange::Positive(0.5), "m");
  c.racket.thickness = racket.Number("thickness", NumberRange::NonNegative(0.1), "m");
  racket.ExpectNoOtherKeys();
  c.collision_margin = robot.Number("collision_margin", NumberRange::Closed(-0.1, 0.5), "m");
  robot.ExpectNoOtherKeys();
  return c;
}

World::World(const physics::PhysicsParams& physics, const robot::JointDynamicsConfig& dynamics,
             const robot::JointLimits& limits, const WorldRobotConfig& robot,
             const TablePerturbationParams& perturbation, core::Rng perturbation_rng)
    : predictor_(physics),
      racket_model_(physics.ball, physics.racket),
      kinematics_(robot.urdf),
      collision_(robot.urdf, robot.collision),
      dynamics_config_(dynamics),
      dynamics_(dynamics.joints, dynamics.command_period,
                RestAtReady(kinematics_, dynamics, robot)),
      limits_(limits),
      robot_config_(robot),
      perturbation_(perturbation, perturbation_rng),
      period_(dynamics.command_period) {
  const std::vector<std::string>& names = kinematics_.joint_names();
  std::vector<std::string> limit_names;
  for (const auto& joint : limits.joints)
    limit_names.push_back(joint.name);
  RequireJointNames(names, limit_names, limits.section);
  robot::CheckLimitsAgainstModel(limits, kinematics_);

  const auto n = static_cast<Eigen::Index>(names.size());
  joint_states_.resize(names.size());
  q_work_ = robot::JointVector::Zero(n);
  qd_work_ = robot::JointVector::Zero(n);
  robot_.q = robot::JointVector::Zero(n);
  robot_.qd = robot::JointVector::Zero(n);
  robot_before_ = robot_;
  step_.contacts.reserve(8);
  Reset(0.0, BallState{}, Eigen::Map<const robot::JointVector>(robot.ready.data(), n));
}

void World::Reset(double t, const BallState& ball, const robot::JointVector& q) {
  for (std::size_t i = 0; i < joint_states_.size(); ++i)
    joint_states_[i] = {q(static_cast<Eigen::Index>(i)), 0.0};
  dynamics_.Reset(joint_states_);
  t0_ = t;
  step_index_ = 0;
  ball_ = ball;
  ball_end_.reset();
  racket_enabled_ = true;
  robot_.q = q;
  robot_.qd.setZero();
  robot_.racket = kinematics_.RacketPose(robot_.q);
  robot_before_ = robot_;
  step_.contacts.clear();
  step_.ball_end.reset();
}

bool World::Collides(const robot::JointVector& q) const {
  // A controller that holds a pose commands the same q every period: check it once.
  if (checked_valid_ && q.size() == checked_q_.size() && q == checked_q_) return checked_result_;
  checked_result_ = collision_.InCollision(q, robot_config_.collision_margin);
  checked_q_ = q;
  checked_valid_ = true;
  return checked_result_;
}

World::RacketGap World::GapToRacket(const Eigen::Vector3d& p,
                                    const Eigen::Isometry3d& racket) const {
  const Eigen::Vector3d d = p - racket.translation();
  const Eigen::Vector3d n = racket.linear().col(2);
  const double along = n.dot(d);
  RacketGap gap;
  gap.side = along >= 0.0 ? 1.0 : -1.0;
  gap.normal =
      std::abs(along) - predictor_.params().ball.radius - 0.5 * robot_config_.racket.thickness;
  gap.radial = (d - along * n).norm();
  return gap;
}

void World::InterpolateRobot(double t, robot::JointVector& q, robot::JointVector& qd) const {
  const double h = period_;
  const double s = (t - step_start_time_) / h;
  const double s2 = s * s;
  const double s3 = s2 * s;
  const double h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
  const double h10 = s3 - 2.0 * s2 + s;
  const double h01 = -2.0 * s3 + 3.0 * s2;
  const double h11 = s3 - s2;
  const double d00 = 6.0 * s2 - 6.0 * s;
  const double d10 = 3.0 * s2 - 4.0 * s + 1.0;
  const double d01 = -d00;
  const double d11 = 3.0 * s2 - 2.0 * s;
  const RobotState& a = robot_before_;
  const RobotState& b = robot_;
  q = h00 * a.q + (h10 * h) * a.qd + h01 * b.q + (h11 * h) * b.qd;
  qd = (d00 / h) * a.q + d10 * a.qd + (d01 / h) * b.q + d11 * b.qd;
}

std::optional<ContactEvent> World::FindRacketContact(const BallState& from, double t_from,
                                                     double t_to) {
  if (!(t_to > t_from)) return std::nullopt;
  const physics::FlightModel& flight = predictor_.flight();
  const auto racket_at = [&](double t) {
    if (t == step_start_time_) return robot_before_.racket;
    if (t == step_end_time_) return robot_.racket;
    InterpolateRobot(t, q_work_, qd_work_);
    return kinematics_.RacketPose(q_work_);
  };
  const RacketGap start = GapToRacket(from.p, racket_at(t_from));
  // A ball already within the blade's thickness of its plane is beside the disc (it would have
  // hit otherwise): it passes the edge, which is not a contact surface.
  if (start.normal <= 0.0) return std::nullopt;
  // The gap to the face on the ball's starting side, negative once the ball reaches or crosses it.
  const auto gap = [&](double tau, BallState& ball, Eigen::Isometry3d& pose) {
    ball = flight.Step(from, tau);
    pose = racket_at(t_from + tau);
    const Eigen::Vector3d n = pose.linear().col(2);
    return start.side * n.dot(ball.p - pose.translation()) - predictor_.params().ball.radius -
           0.5 * robot_config_.racket.thickness;
  };
  BallState ball;
  Eigen::Isometry3d pose;
  double lo = 0.0;
  double hi = t_to - t_from;
  if (gap(hi, ball, pose) > 0.0) return std::nullopt;
  const double tolerance = predictor_.params().integration.event_time_tolerance;
  while (hi - lo > tolerance) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    if (gap(mid, ball, pose) > 0.0) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  gap(hi, ball, pose);
  if (GapToRacket(ball.p, pose).radial > robot_config_.racket.radius) return std::nullopt;

  // The velocity of the racket's material point where the ball touches it.
  const double t = t_from + hi;
  InterpolateRobot(t, q_work_, qd_work_);
  const robot::Twist twist = kinematics_.RacketTwist(q_work_, qd_work_);
  const Eigen::Vector3d n = pose.linear().col(2);
  const Eigen::Vector3d point = ball.p - start.side * predictor_.params().ball.radius * n;
  physics::RacketPose racket;
  racket.rotation = pose.linear();
  racket.velocity = twist.linear + twist.angular.cross(point - pose.translation());
  // The ball must move into the face on its side, relative to the racket (a racket that moves
  // away faster than the ball is not met).
  if (!(start.side * n.dot(ball.v - racket.velocity) < 0.0)) return std::nullopt;
  const physics::ContactOutcome out = racket_model_.Apply(ball.v, ball.w, racket);
  ContactEvent event;
  event.t = t;
  event.surface = ContactSurface::kRacket;
  event.p = ball.p;
  event.v_in = ball.v;
  event.w_in = ball.w;
  event.v = out.v;
  event.w = out.w;
  return event;
}

const WorldStep& World::Step(std::span<const robot::JointCommand> commands) {
  step_.contacts.clear();
  step_.ball_end.reset();
  robot_before_.q = robot_.q;
  robot_before_.qd = robot_.qd;
  robot_before_.racket = robot_.racket;
  dynamics_.Step(commands, joint_states_);
  for (std::size_t i = 0; i < joint_states_.size(); ++i) {
    robot_.q(static_cast<Eigen::Index>(i)) = joint_states_[i].q;
    robot_.qd(static_cast<Eigen::Index>(i)) = joint_states_[i].qd;
  }
  robot_.racket = kinematics_.RacketPose(robot_.q);
  step_start_time_ = time();
  ++step_index_;
  step_end_time_ = time();
  if (ball_end_) return step_;

  double t = step_start_time_;
  bool racket_hit = false;  // at most one racket contact per step: the ball leaves the face
  while (true) {
    const BallState from = ball_;
    const double t_from = t;
    BallState state = ball_;
    std::optional<ContactEvent> contact;
    physics::TrajectoryEnd end = predictor_.AdvanceToContact(state, t, step_end_time_, contact);
    if (racket_enabled_ && !racket_hit) {
      if (auto hit = FindRacketContact(from, t_from, contact ? contact->t : t)) {
        ball_ = {hit->p, hit->v, hit->w};
        t = hit->t;
        step_.contacts.push_back(*hit);
        racket_hit = true;
        continue;
      }
    }
    if (contact) {
      ContactEvent event = *contact;
      if (event.surface == ContactSurface::kTable) {
        perturbation_.Apply(event.v, event.w);
        state.v = event.v;
        state.w = event.w;
      }
      step_.contacts.push_back(event);
    }
    ball_ = state;
    if (end == physics::TrajectoryEnd::kTimeLimit && step_.contacts.size() >= physics::kMaxContacts)
      end = physics::TrajectoryEnd::kContactLimit;  // degenerate parameters: bouncing in place
    if (end != physics::TrajectoryEnd::kTimeLimit) {
      ball_end_ = end;
      step_.ball_end = end;
      break;
    }
    if (!contact) break;
  }
  return step_;
}

}  // namespace ace::sim
