// Sim mode's court (daemon.court): the simulator's episodes, one shot after another drawn as
// `ace-tool sim run` draws them, flown in real time on the process clock, and every camera's
// mask datagrams sent over UDP to the perception thread's ports at their arrival times, stamped
// on the process clock as the FPGAs' trigger clock would stamp them. So sim mode runs the same
// perception (and gaze control) as live, from the same packets. The robot in the simulated world
// holds its ready pose: the daemon's drives join it with the policy (issue 9). docs/operations.md,
// "Sim mode's court".
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "ace/app/config.hpp"
#include "ace/core/clock.hpp"
#include "ace/sim/episode.hpp"
#include "ace/sim/rig_masks.hpp"

namespace ace::app {

// The true ball at one simulation step, on the process clock (to the recorder: /truth/ball).
struct CourtTruth {
  std::int64_t stamp_ns = 0;
  std::uint32_t episode = 0;
  bool in_flight = false;
  physics::BallState ball;
};

struct SimCourtCounts {
  std::uint64_t episodes = 0;
  std::uint64_t datagrams = 0;    // sent
  std::uint64_t send_failed = 0;  // the socket refused them (counted, not retried)
};

class SimCourt : public sim::EpisodeObserver {
 public:
  // Sends camera k's datagrams to ports[k % ports.size()] on 127.0.0.1. Throws std::system_error
  // for the socket, and as the simulator and the rig for the configuration and its files.
  SimCourt(const AceConfig& config, const std::vector<std::uint16_t>& ports, core::Clock& clock);
  ~SimCourt() override;
  SimCourt(const SimCourt&) = delete;
  SimCourt& operator=(const SimCourt&) = delete;

  // Episodes until `stop` says so (then the episode under way runs out unpaced and unsent, and
  // the datagrams not yet due are dropped). `beat` is called with the process clock's time at
  // every step and at least every 20 ms while waiting (the pause between episodes is longer
  // than a heartbeat's staleness).
  void Run(std::function<bool()> stop, std::function<void(std::int64_t)> beat);

  // Called with the truth at every paced step (before Run).
  void SetTruthSink(std::function<void(const CourtTruth&)> sink) { truth_sink_ = std::move(sink); }

  const SimCourtCounts& counts() const { return counts_; }

  void OnTruth(std::uint32_t episode, double t, const physics::BallState& ball, bool in_flight,
               const sim::RobotState& robot) override;

 private:
  // Sleeps until `until_ns`, beating and sending the datagrams that fall due on the way.
  void WaitUntil(std::int64_t until_ns);
  void Send(const sim::RigDatagram& d);

  const AceConfig* config_;
  core::Clock* clock_;
  std::int64_t origin_ns_;  // the process clock at simulation time 0
  std::unique_ptr<sim::Simulator> simulator_;
  std::unique_ptr<sim::RigMasks> rig_;
  std::vector<std::uint16_t> ports_;
  int socket_ = -1;
  std::function<bool()> stop_;
  std::function<void(std::int64_t)> beat_;
  std::function<void(const CourtTruth&)> truth_sink_;
  SimCourtCounts counts_;
};

}  // namespace ace::app
