// ace-controller's process: builds the CAN cycle (buses, masters, simulated drives in sim mode),
// starts one thread per job with the priorities, CPUs and memory locking of the configuration,
// tells systemd READY=1 once every bus is configured and WATCHDOG=1 while every thread's
// heartbeat is fresh, and on a stop request brings the robot to a controlled stop, disables the
// drives and flushes the log before the threads end. docs/operations.md.
//
// Threads: `can` (the 1 kHz CanCycle on absolute deadlines), `supervisor` (heartbeats,
// watchdog, status lines), `recorder` (MCAP, when recording), `telemetry` (Fast DDS, when
// enabled), `perception` (the cameras' mask datagrams over UDP through the PerceptionStage,
// when daemon.perception.ports is set), `gcs` (the gaze-control units' commands at gcs.rate_hz
// from the perception's newest track, over UDP, when daemon.gcs.ports is set), `court` (sim
// mode's simulated shots and cameras, when daemon.court.enabled). The caller's thread
// waits for signals (tools/controller/main.cpp) and calls RequestStop(). Replay mode does not use
// this class: it runs the same stages in one thread (controller_replay.hpp).
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "ace/app/can_cycle.hpp"
#include "ace/app/config.hpp"
#include "ace/app/controller_recorder.hpp"
#include "ace/app/controller_telemetry.hpp"
#include "ace/app/gcs_stage.hpp"
#include "ace/app/perception_stage.hpp"
#include "ace/app/sim_court.hpp"
#include "ace/app/supervisor.hpp"
#include "ace/core/clock.hpp"
#include "ace/core/mailbox.hpp"
#include "ace/core/spsc_queue.hpp"
#include "ace/perception/mask_receiver.hpp"
#include "ace/spin/gcs_link.hpp"

namespace ace::app {

struct DaemonOptions {
  std::optional<std::filesystem::path> record;  // --record
};

// What a run did, for the summary line and for tests.
struct DaemonSummary {
  std::uint64_t cycles = 0;
  std::uint64_t missed_cycles = 0;
  std::int64_t wake_p50_ns = 0, wake_p99_ns = 0, wake_max_ns = 0;
  std::int64_t period_p50_ns = 0, period_p99_ns = 0, period_min_ns = 0, period_max_ns = 0;
  std::uint64_t recorded = 0;
  std::uint64_t dropped = 0;
  std::uint64_t datagrams = 0;        // mask datagrams received
  std::uint64_t frames = 0;           // frames the perception finished
  std::uint64_t points = 0;           // of them, triangulated
  std::uint64_t gcs_commands = 0;     // commands computed, all units
  std::uint64_t gcs_tracking = 0;     // of them, following a tracked ball
  std::uint64_t gcs_send_failed = 0;  // not sent (the socket refused them)
  std::uint64_t court_episodes = 0;   // sim mode's court: shots played
  std::uint64_t court_datagrams = 0;  // and the cameras' datagrams it sent
  bool startup_failed = false;
  std::string fault;  // the first fault of any bus, "" if none
};

class Daemon {
 public:
  Daemon(const AceConfig& config, DaemonOptions options, core::Clock& clock);
  ~Daemon();

  // Locks memory and starts the threads. Returns the real-time set-up steps that failed, one
  // line each (empty when all succeeded): the caller prints them as one warning.
  std::vector<std::string> Start();

  // From any thread (the signal-waiting one): controlled stop, then the threads end.
  void RequestStop();
  // True once the threads have ended (stop completed, or start-up failed).
  bool Finished() const { return finished_.load(std::memory_order_acquire); }
  // Joins the threads; then the summary is final.
  DaemonSummary Join();

  CanCycle& can_cycle() { return *cycle_; }
  // The perception's bound UDP ports (the kernel's choice where 0 was configured); empty
  // without a perception thread.
  std::vector<std::uint16_t> perception_ports() const;

 private:
  void CanThread();
  void SupervisorThread();
  void RecorderThread();
  void TelemetryThread();
  void PerceptionThread();
  void GcsThread();
  void CourtThread();

  AceConfig config_;
  DaemonOptions options_;
  core::Clock* clock_;
  std::unique_ptr<CanCycle> cycle_;
  std::unique_ptr<ControllerRecorder> recorder_;
  std::unique_ptr<ControllerTelemetry> telemetry_;
  Supervisor supervisor_;
  Heartbeat* can_heartbeat_ = nullptr;
  Heartbeat* recorder_heartbeat_ = nullptr;
  Heartbeat* telemetry_heartbeat_ = nullptr;
  Heartbeat* perception_heartbeat_ = nullptr;
  Heartbeat* gcs_heartbeat_ = nullptr;
  Heartbeat* court_heartbeat_ = nullptr;
  std::unique_ptr<perception::MaskReceiver> receiver_;
  std::unique_ptr<PerceptionStage> perception_;
  core::SpscQueue<PerceptionOutput> perception_samples_;  // to the recorder
  core::SpscQueue<ReceivedDatagram> datagram_samples_;    // to the recorder
  core::Mailbox<PerceptionOutput> latest_ball_;           // to telemetry
  // What the queues to the recorder refused, but the CAN thread's (the perception's datagrams and
  // outputs, the gcs commands, the court's truth).
  std::atomic<std::uint64_t> queue_drops_{0};
  std::uint64_t frames_ = 0, points_ = 0;  // the perception thread's
  ReceivedDatagram received_;              // the perception thread's, for the tap
  std::unique_ptr<SimCourt> court_;
  std::unique_ptr<GcsStage> gcs_;
  std::vector<std::unique_ptr<spin::GcsCommandSender>> gcs_senders_;  // one per unit
  core::Mailbox<perception::TrackSnapshot> gcs_track_;                // perception -> gcs
  core::SpscQueue<GcsCommandSample> gcs_samples_;                     // to the recorder
  core::SpscQueue<CourtTruth> court_truth_;                           // to the recorder
  std::atomic<bool> stop_requested_{false};
  std::atomic<bool> ready_{false};  // every bus configured once
  std::atomic<bool> can_done_{false};
  std::atomic<bool> recorder_done_{false};
  std::atomic<bool> telemetry_done_{false};
  std::atomic<bool> perception_done_{false};
  std::atomic<bool> gcs_done_{false};
  std::atomic<bool> court_done_{false};
  std::atomic<bool> finished_{false};
  std::vector<std::thread> threads_;
  std::vector<std::string> warnings_;
  std::atomic<int> threads_set_up_{0};
  DaemonSummary summary_;
  std::string summary_fault_;  // written by the supervisor thread
};

}  // namespace ace::app
