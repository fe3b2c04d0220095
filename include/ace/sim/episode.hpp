// Episodes on the simulated court (issue 3, deliverables 4 and 5): an opening shot in free flight
// toward the robot, the robot commanded at 1 kHz by a controller, the rules that end the play,
// the outcome (miss, hit but not returned, hit and returned) with the landing point and spin, and
// the reward of the paper's equation 10. The Simulator also runs the sensor models at their
// rates and hands truth and measurements to an observer (the recorder of `ace-tool sim run`).
// docs/simulation.md, "Episodes", "Rewards" and "Scripted robot".
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "ace/core/config.hpp"
#include "ace/core/random.hpp"
#include "ace/physics/predictor.hpp"
#include "ace/robot/joint_dynamics.hpp"
#include "ace/sim/hit_planner.hpp"
#include "ace/sim/quintic.hpp"
#include "ace/sim/sensor_models.hpp"
#include "ace/sim/shots.hpp"
#include "ace/sim/strike.hpp"
#include "ace/sim/world.hpp"

namespace ace::sim {

enum class Outcome { kMiss, kHitNotReturned, kHitReturned };
const char* ToString(Outcome outcome);  // "miss", "hit_not_returned", "hit_returned"

// Why an episode ended.
enum class EpisodeEnd {
  kOutOfPlay,  // before a hit, the ball's flight ended: net, floor, rolling on the table
  kIllegal,    // before a hit, a bounce the rules forbid (docs/simulation.md, "Episodes")
  kPassed,     // the ball passed the racket
  kCollision,  // a commanded pose collides with the robot itself, the table, the net or floor
  kTimeLimit,  // the episode lasted max_duration without another end
  kHit,        // the robot hit the ball; the episode ends at the ball's next contact
};
const char* ToString(EpisodeEnd end);

struct EpisodeConfig {
  double max_duration = 3.0;  // [s]
  double pass_margin = 0.1;   // behind the racket face centre along -x [m]
  double gap = 0.1;           // pause between episodes, >= MinimumEpisodeGap [s]
};

// Equation 10 (its form is ours where the paper is truncated; docs/simulation.md, "Rewards").
struct RewardParams {
  double miss = -1.0;                 // R_miss at zero closest distance [-]
  double miss_distance_weight = 1.0;  // subtracted per metre of closest ball-racket distance [1/m]
  double miss_distance_cap = 1.0;     // the distance counted at most this [m]
  double collision = -2.0;            // a commanded pose collides [-]
  double hit_not_returned = 0.0;      // R_hit-not-returned [-]
  double returned = 1.0;              // R_hit-returned before the skill terms [-]
  double placement_scale = 1.525;     // |y - y_desired| at which the placement term is 0 [m]
  double spin_scale = 100.0;          // ball-frame w_y that makes the spin term 1 [rad/s]
};

// The scripted robot: strikes in the window (HitPlanner) after the ball's bounce on its half.
struct ScriptedConfig {
  StrikeWindow window;
  double swing_time = 0.3;    // from the ready pose to the hit [s]
  double follow_time = 0.15;  // from the hit to rest [s]
  double target_depth = 0.9;  // aimed landing |x| on the opponent's half [m]
  double face_tilt = 0.17;    // face normal above the horizontal [rad]
};

// The `sim` section's world, episode, reward and scripted-robot subsections.
struct SimConfig {
  WorldRobotConfig robot;
  EpisodeConfig episode;
  RewardParams reward;
  ScriptedConfig scripted;
};

// Reads `sim.robot`, `sim.episode`, `sim.reward` and `sim.scripted`; throws core::ConfigError.
// `sensors` is checked against episode.gap (gap >= MinimumEpisodeGap).
SimConfig ParseSimConfig(const core::ConfigNode& sim, const SensorModelsConfig& sensors);

// period / command_period when it is a whole number >= 1; otherwise throws core::ConfigError
// naming `key`.
std::int64_t CommandPeriodsIn(double period, double command_period, const std::string& key);

// The shortest pause between episodes: every measurement of an episode arrives, and its racket
// blackout closes, before the next one starts.
double MinimumEpisodeGap(const SensorModelsConfig& sensors);

// The spin component about the ball frame's y axis: x along the horizontal velocity, z up,
// y = z x x. Positive is topspin whichever way the ball flies; 0 for a vertical velocity.
double BallFrameSpinY(const Eigen::Vector3d& v, const Eigen::Vector3d& w);

struct EpisodeResult {
  std::uint32_t index = 0;
  double t_start = 0.0;  // [s]
  double t_end = 0.0;    // [s]
  InitialState initial;
  Outcome outcome = Outcome::kMiss;
  EpisodeEnd end = EpisodeEnd::kTimeLimit;
  std::optional<physics::ContactEvent> hit;      // the racket contact
  std::optional<physics::ContactEvent> landing;  // the first contact after the hit
  double landing_spin_y = 0.0;                   // BallFrameSpinY at the landing [rad/s]
  // Before the hit (or the end), the least distance between the ball's centre and the racket
  // face centre, at step boundaries [m].
  double closest_approach = 0.0;
  double reward = 0.0;
};

// A collision (at any time, also after a hit) gives `collision`. Otherwise
// R_miss = miss - miss_distance_weight min(closest, cap);
// R_hit-not-returned = hit_not_returned;
// R_hit-returned = returned + w_p (1 - |y_landing - y_desired| / placement_scale)
//                  + w_s clamp(landing_spin_y / spin_scale, -1, 1).
double Reward(const EpisodeResult& result, const RewardParams& params);

// Commands the robot at every command period of an episode.
class RobotController {
 public:
  virtual ~RobotController() = default;
  // At the start of an episode, the world already reset to the initial state.
  virtual void BeginEpisode(const World& world, const InitialState& initial) = 0;
  // The commands issued at time t (one per joint).
  virtual void Command(double t, std::span<robot::JointCommand> out) = 0;
};

// Holds the ready pose.
class HoldController : public RobotController {
 public:
  explicit HoldController(const World& world);
  void BeginEpisode(const World& world, const InitialState& initial) override;
  void Command(double t, std::span<robot::JointCommand> out) override;

 private:
  std::vector<double> ready_;
};

// A model-based swing planned once per episode from the true initial state (it sees the truth,
// not the sensors): the hitting point in the strike window after its bounce,
// the stroke from StrikeSolver aimed at (target_depth, y_desired), the racket pose there by
// inverse kinematics from the ready pose, the joint velocities for the racket's velocity by the
// Jacobian's pseudo-inverse, and per joint a quintic from rest to that state and one back to
// rest. The commands invert the joint model (delay and second-order lag) so the joints follow
// the plan. It does not respect the operating limits: the control module's planner does that.
// Without a reachable, collision-free plan it holds the ready pose.
class ScriptedStriker : public RobotController {
 public:
  ScriptedStriker(World& world, const ScriptedConfig& config);
  void BeginEpisode(const World& world, const InitialState& initial) override;
  void Command(double t, std::span<robot::JointCommand> out) override;

  bool planned() const { return planned_; }
  // "planned", or why the last episode has no plan.
  const char* plan_status() const { return status_; }
  // The planned hit time; NaN without a plan.
  double planned_hit_time() const {
    return planned_ ? t_hit_ : std::numeric_limits<double>::quiet_NaN();
  }

 private:
  // Position, velocity and acceleration of joint j's plan at time t.
  void Reference(std::size_t j, double t, double& q, double& qd, double& qdd) const;

  World& world_;
  ScriptedConfig config_;
  HitPlanner planner_;
  std::vector<double> ready_;
  bool planned_ = false;
  const char* status_ = "no episode yet";
  double t_hit_ = 0.0;
  double t_swing_ = 0.0;         // the swing's start
  std::vector<Quintic> swing_;   // per joint, ready to hit
  std::vector<Quintic> follow_;  // per joint, hit to rest
};

// Receives the truth and the measurements as the simulation produces them, in time order:
// measurements at their arrival time, truth and events at theirs (so a recorder writes a log in
// log-time order).
class EpisodeObserver {
 public:
  virtual ~EpisodeObserver() = default;
  virtual void OnEpisodeStart(std::uint32_t /*episode*/, double /*t*/,
                              const InitialState& /*initial*/) {}
  // After every step, and once at the episode's start; `in_flight` is false once the ball's
  // flight has ended (it then stays where it stopped).
  virtual void OnTruth(std::uint32_t /*episode*/, double /*t*/, const physics::BallState& /*ball*/,
                       bool /*in_flight*/, const RobotState& /*robot*/) {}
  virtual void OnContact(std::uint32_t /*episode*/, const physics::ContactEvent& /*contact*/) {}
  virtual void OnEpisodeEnd(const EpisodeResult& /*result*/) {}
  virtual void OnBallPosition(std::uint32_t /*episode*/, const BallPositionMeasurement& /*m*/) {}
  virtual void OnSpin(std::uint32_t /*episode*/, const SpinMeasurement& /*m*/) {}
};

// Hands everything to two observers, `first` before `second` (a controller that listens to the
// sensors, and a recorder).
class ObserverPair : public EpisodeObserver {
 public:
  ObserverPair(EpisodeObserver& first, EpisodeObserver& second) : a_(first), b_(second) {}
  void OnEpisodeStart(std::uint32_t e, double t, const InitialState& initial) override {
    a_.OnEpisodeStart(e, t, initial);
    b_.OnEpisodeStart(e, t, initial);
  }
  void OnTruth(std::uint32_t e, double t, const physics::BallState& ball, bool in_flight,
               const RobotState& robot) override {
    a_.OnTruth(e, t, ball, in_flight, robot);
    b_.OnTruth(e, t, ball, in_flight, robot);
  }
  void OnContact(std::uint32_t e, const physics::ContactEvent& contact) override {
    a_.OnContact(e, contact);
    b_.OnContact(e, contact);
  }
  void OnEpisodeEnd(const EpisodeResult& result) override {
    a_.OnEpisodeEnd(result);
    b_.OnEpisodeEnd(result);
  }
  void OnBallPosition(std::uint32_t e, const BallPositionMeasurement& m) override {
    a_.OnBallPosition(e, m);
    b_.OnBallPosition(e, m);
  }
  void OnSpin(std::uint32_t e, const SpinMeasurement& m) override {
    a_.OnSpin(e, m);
    b_.OnSpin(e, m);
  }

 private:
  EpisodeObserver& a_;
  EpisodeObserver& b_;
};

// Episodes one after the other on one clock: episode i starts on the command-period grid
// `gap` after episode i-1 ended. Sensors sample the true ball at their periods on that grid
// (time k T with k a multiple of period / T) from each episode's start to its end.
class Simulator {
 public:
  // Throws core::ConfigError as World, for a sensor period or episode gap that is not a whole
  // multiple of the command period, and for a gap below MinimumEpisodeGap.
  Simulator(const physics::PhysicsParams& physics, const robot::JointDynamicsConfig& dynamics,
            const robot::JointLimits& limits, const SensorModelsConfig& sensors,
            const SimConfig& sim);

  EpisodeResult RunEpisode(const InitialState& initial, RobotController& controller,
                           EpisodeObserver* observer = nullptr);

  World& world() { return world_; }
  const SimConfig& config() const { return config_; }
  double time() const { return static_cast<double>(step_) * world_.period(); }

 private:
  struct Pending {
    bool spin = false;
    BallPositionMeasurement position;
    SpinMeasurement spin_measurement;
    double arrival() const { return spin ? spin_measurement.arrival_time : position.arrival_time; }
  };
  void Measure(std::uint32_t episode, double t);
  void Deliver(std::uint32_t episode, double until, EpisodeObserver* observer);

  SensorModelsConfig sensors_config_;
  SimConfig config_;
  World world_;
  BallPositionSensor position_sensor_;
  SpinSensor spin_sensor_;
  std::int64_t position_every_ = 1;  // command periods per sample
  std::int64_t spin_every_ = 1;
  std::int64_t gap_steps_ = 1;
  std::int64_t step_ = 0;  // global command period index
  std::uint32_t next_episode_ = 0;
  std::vector<Pending> pending_;  // measurements not yet arrived, in arrival order
  std::vector<robot::JointCommand> commands_;
  robot::JointVector q_command_;
};

}  // namespace ace::sim
