// The simulated court (issue 3, deliverable 4): the ball and the robot stepped together at the
// command period, with every contact located in continuous time. The ball flies by the paper's
// models (physics::BallPredictor) and meets the table, the net, the floor and the racket; the
// robot follows its commands through the joint dynamics (eq. 9); the racket is a disc on the
// flange that moves with the joints within each step. docs/simulation.md, "World".
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "ace/core/config.hpp"
#include "ace/physics/predictor.hpp"
#include "ace/physics/racket_model.hpp"
#include "ace/robot/collision.hpp"
#include "ace/robot/joint_dynamics.hpp"
#include "ace/robot/kinematics.hpp"
#include "ace/sim/sensor_models.hpp"

namespace ace::sim {

// The blade the ball can hit: a disc of `radius` centred on the racket frame's origin, normal
// to its z axis, `thickness` thick (both faces at +-thickness/2).
struct RacketGeometry {
  double radius = 0.08;     // [m]
  double thickness = 0.01;  // [m]
};

// The `sim.robot` section: where the robot's files are and the pose it waits in.
struct WorldRobotConfig {
  std::string urdf;       // relative to the working directory
  std::string collision;  // collision geometry file, relative to the working directory
  std::vector<std::string> ready_joints;  // the ready pose's joint names, as read
  std::vector<double> ready;              // its joint positions in that order [m] or [rad]
  RacketGeometry racket;
  double collision_margin = 0.0;  // a commanded pose closer than this collides [m]
};

// Reads `sim.robot`; the ready pose is keyed by joint name in the robot's joint order. Throws
// core::ConfigError naming the key.
WorldRobotConfig ParseWorldRobotConfig(const core::ConfigNode& robot);

// The robot's state at a step boundary, with the racket it carries.
struct RobotState {
  robot::JointVector q;                                      // [m] or [rad]
  robot::JointVector qd;                                     // [m/s] or [rad/s]
  Eigen::Isometry3d racket = Eigen::Isometry3d::Identity();  // racket frame in the world
};

// What one step did to the ball. Contacts are in time order; a table contact's v and w are the
// perturbed state after the bounce (TablePerturbation), v_in and w_in the state before it.
struct WorldStep {
  std::vector<physics::ContactEvent> contacts;
  // Set when the ball's flight ended in this step (kNet, kFloor, kRolling, kDiverged,
  // kContactLimit): the ball stays where it stopped.
  std::optional<physics::TrajectoryEnd> ball_end;
};

// Everything the world is made of, built once: the kinematics and collision model read their
// files here. Not thread-safe (the kinematics and the racket model keep work buffers): one World
// per thread.
class World {
 public:
  // Throws core::ConfigError for unreadable robot files or a ready pose of the wrong size, and
  // when the joint dynamics, the limits and the URDF do not name the same joints in the same
  // order.
  World(const physics::PhysicsParams& physics, const robot::JointDynamicsConfig& dynamics,
        const robot::JointLimits& limits, const WorldRobotConfig& robot,
        const TablePerturbationParams& perturbation, core::Rng perturbation_rng);

  // Starts over at time `t` with the ball in `ball` and the robot at rest in `q` (the delay
  // buffers hold `q`). Racket contacts are enabled.
  void Reset(double t, const physics::BallState& ball, const robot::JointVector& q);

  // True if the pose `q` comes closer than the collision margin to the robot itself, the table,
  // the net or the floor. Does not allocate.
  bool Collides(const robot::JointVector& q) const;

  // Advances one command period with `commands` (one per joint) issued now. Contacts of the
  // ball with the table, net and floor come from the predictor; with the racket, the ball's gap
  // to the face it is on is followed through the step with the joints interpolated (cubic
  // Hermite between the step's end states) and the contact time located by bisection. The
  // result is reused: it stays valid until the next call.
  const WorldStep& Step(std::span<const robot::JointCommand> commands);

  // Racket contacts happen only while enabled (the simulator turns them off after the hit that
  // ends an episode's play, so the ball flies on to its landing).
  void set_racket_enabled(bool enabled) { racket_enabled_ = enabled; }

  double time() const { return static_cast<double>(step_index_) * period_ + t0_; }
  const physics::BallState& ball() const { return ball_; }
  bool ball_in_flight() const { return !ball_end_.has_value(); }
  const RobotState& robot() const { return robot_; }
  double period() const { return period_; }

  const physics::BallPredictor& predictor() const { return predictor_; }
  const robot::RobotKinematics& kinematics() const { return kinematics_; }
  const robot::CollisionModel& collision() const { return collision_; }
  const robot::JointLimits& limits() const { return limits_; }
  const robot::JointDynamicsConfig& dynamics() const { return dynamics_config_; }
  const WorldRobotConfig& robot_config() const { return robot_config_; }
  physics::RacketContactModel& racket_model() { return racket_model_; }

  // Signed distance from the ball's surface to the racket face on the ball's side, along the
  // face normal, and the ball centre's distance from the normal axis through the face centre,
  // for the ball at `p` and the racket pose `racket`.
  struct RacketGap {
    double normal = 0.0;  // [m], |n.(p - c)| - r_ball - thickness/2
    double radial = 0.0;  // [m]
    double side = 1.0;    // +1 on the racket's +z side, -1 on the -z side
  };
  RacketGap GapToRacket(const Eigen::Vector3d& p, const Eigen::Isometry3d& racket) const;

 private:
  // Looks for a racket contact while the ball flies freely from `from` at time t_from to t_to
  // within the current step; returns it with the state after it.
  std::optional<physics::ContactEvent> FindRacketContact(const physics::BallState& from,
                                                         double t_from, double t_to);
  // Joint positions and velocities at time t within the current step: the cubic Hermite
  // between the step's end states.
  void InterpolateRobot(double t, robot::JointVector& q, robot::JointVector& qd) const;

  physics::BallPredictor predictor_;
  physics::RacketContactModel racket_model_;
  robot::RobotKinematics kinematics_;
  robot::CollisionModel collision_;
  robot::JointDynamicsConfig dynamics_config_;
  robot::RobotJointDynamics dynamics_;
  robot::JointLimits limits_;
  WorldRobotConfig robot_config_;
  TablePerturbation perturbation_;
  double period_ = 0.001;

  double t0_ = 0.0;
  std::int64_t step_index_ = 0;
  double step_start_time_ = 0.0;  // of the current step [s]
  double step_end_time_ = 0.0;
  physics::BallState ball_;
  std::optional<physics::TrajectoryEnd> ball_end_;
  bool racket_enabled_ = true;
  RobotState robot_;
  RobotState robot_before_;  // at the start of the current step
  std::vector<robot::JointState> joint_states_;
  mutable robot::JointVector checked_q_;  // the last pose Collides() checked, and its answer
  mutable bool checked_result_ = false;
  mutable bool checked_valid_ = false;
  robot::JointVector q_work_, qd_work_;
  WorldStep step_;
};

}  // namespace ace::sim
