// The whole simulated rig's mask datagrams (issue 4, deliverable 3): at each camera trigger on the
// simulator's clock, every camera's mask of the ball, hidden where the robot's links or its
// racket are in front of it, encoded into datagrams as the FPGAs send them, with their exposure
// and arrival times. `ace-tool sim run --render cameras` logs them; sim mode's cameras send them
// to the controller over UDP.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <vector>

#include "ace/perception/camera_model.hpp"
#include "ace/physics/flight.hpp"
#include "ace/robot/collision.hpp"
#include "ace/sim/camera_masks.hpp"
#include "ace/sim/world.hpp"

namespace ace::sim {

struct RigDatagram {
  std::int64_t exposure_ns = 0;  // the exposure's mid-point (clock origin + simulation time)
  std::int64_t arrival_ns = 0;   // exposure + sim.cameras.latency
  std::size_t camera = 0;        // index in the rig
  std::vector<std::uint8_t> bytes;
};

class RigMasks {
 public:
  // `clock_origin_ns`: the time stamps' time at simulation time 0 (0 for the simulator's logs;
  // sim mode's cameras stamp on the process clock). Throws core::ConfigError when
  // sim.cameras.period is not a multiple of `command_period`, and as robot::CollisionModel for
  // the robot's files.
  RigMasks(std::vector<perception::CameraModel> rig, const CameraMasksConfig& config,
           double command_period, double ball_radius, const WorldRobotConfig& robot,
           std::uint64_t seed, std::int64_t clock_origin_ns = 0);

  // At simulation time t: if t is a trigger not rendered yet (the cameras' grid, t = k period
  // from 0), queues every camera's datagrams, camera by camera, until their arrival, and returns
  // true.
  bool Render(double t, const physics::BallState& ball, const RobotState& robot);
  // Hands each queued datagram that has arrived by `t_ns` (every one without it) to `take`, in
  // arrival order, and drops it from the queue.
  template <class Take>
  void TakeArrived(std::optional<std::int64_t> t_ns, Take&& take) {
    while (!pending_.empty() && (!t_ns || pending_.front().arrival_ns <= *t_ns)) {
      take(pending_.front());
      pending_.pop_front();
    }
  }
  // The next queued datagram's arrival, if any.
  std::optional<std::int64_t> next_arrival() const {
    return pending_.empty() ? std::nullopt : std::optional(pending_.front().arrival_ns);
  }
  void DropPending() { pending_.clear(); }

  const std::vector<perception::CameraModel>& cameras() const { return renderer_.cameras(); }
  const CameraMasksConfig& config() const { return config_; }

 private:
  CameraMasksConfig config_;
  std::int64_t periods_per_trigger_ = 0;  // command periods
  double command_period_ = 0.0;
  double racket_radius_ = 0.0;
  double ball_radius_ = 0.0;
  std::int64_t clock_origin_ns_ = 0;
  robot::CollisionModel collision_;
  CameraMaskRenderer renderer_;
  std::vector<robot::CollisionModel::PosedShape> posed_;
  std::vector<robot::Capsule> capsules_;
  std::vector<robot::Box> boxes_;
  std::vector<perception::MaskRun> runs_;
  std::optional<std::uint64_t> last_trigger_;
  std::deque<RigDatagram> pending_;  // by arrival: triggers in order, one arrival each
};

}  // namespace ace::sim
