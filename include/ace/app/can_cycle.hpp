// The job of the daemon's `can` thread, one call per 1 kHz cycle: the setpoints of this cycle
// (the policy's segment, a hold, or the controlled stop), every bus's CiA 402 master, in sim
// mode the simulated drives half a cycle later, and the robot state and diagnostics handed to
// the recorder. It owns the buses: SocketCAN in live mode, in-process buses with simulated
// drives in sim mode. After construction nothing here allocates, locks or blocks (tested with
// the allocation counter); the only sleep is sim mode's wait for the drives' half cycle.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

#include "ace/app/config.hpp"
#include "ace/control/joint_brake.hpp"
#include "ace/core/clock.hpp"
#include "ace/core/histogram.hpp"
#include "ace/core/mailbox.hpp"
#include "ace/core/periodic_timer.hpp"
#include "ace/core/spsc_queue.hpp"
#include "ace/io/can_bus.hpp"
#include "ace/io/cia402_master.hpp"
#include "ace/io/estop_input.hpp"
#include "ace/io/in_process_can_bus.hpp"
#include "ace/sim/cia402_drive.hpp"
#include "ace/sim/safety_controller.hpp"

namespace ace::app {

inline constexpr std::size_t kMaxJoints = 16;
inline constexpr std::size_t kMaxBuses = 8;
inline constexpr std::size_t kMaxSegmentSamples = 64;
inline constexpr std::size_t kHistogramBins = 2048;  // 1 us bins

// 1 kHz setpoints from the policy thread (issue 9), handed over through a mailbox: sample i is
// for the cycle whose deadline is start_ns + i period_ns.
struct SetpointSegment {
  std::int64_t start_ns = 0;
  std::int64_t period_ns = 1'000'000;
  int samples = 0;
  std::array<std::array<double, kMaxJoints>, kMaxSegmentSamples> q{};
  std::array<std::array<double, kMaxJoints>, kMaxSegmentSamples> qd{};
};

enum class Motion : std::uint8_t { kDisarmed, kArming, kArmed, kStopping, kFault };
const char* ToString(Motion motion);

enum class MotionCommand : std::uint32_t {
  kNone,
  kArm,     // enable every drive and hold, then follow the segments
  kDisarm,  // controlled stop, then disable the drives
  kStop,    // the same, for shutdown: shutdown_done() once the drives are disabled
};

// One cycle's robot state for the recorder (`/robot/state`).
struct RobotSample {
  std::int64_t stamp_ns = 0;
  std::int64_t cycle = 0;
  int joints = 0;
  std::array<double, kMaxJoints> q{}, qd{}, q_cmd{}, qd_cmd{};
  std::array<std::uint8_t, kMaxJoints> drive_state{};
  Motion motion = Motion::kDisarmed;
};

struct BusSample {
  io::Cia402Phase phase = io::Cia402Phase::kBooting;
  io::CanBusState bus_state = io::CanBusState::kErrorActive;
  io::Cia402Fault fault;
  double load = 0.0;
  io::CanBusCounters bus;
  io::Cia402MasterCounters master;
};

// The timing and bus summary (`/diagnostics/can`).
struct DiagnosticsSample {
  std::int64_t stamp_ns = 0;
  std::uint64_t cycles = 0;
  std::uint64_t missed_cycles = 0;
  std::int64_t wake_p50_ns = 0, wake_p99_ns = 0, wake_max_ns = 0;
  std::int64_t period_min_ns = 0, period_p50_ns = 0, period_p99_ns = 0, period_max_ns = 0;
  std::uint64_t recorder_drops = 0;
  std::uint64_t rejected_setpoints = 0;  // segment samples refused (not finite, beyond a limit)
  std::uint64_t rejected_commands = 0;   // commands not allowed in the state they came in
  std::uint64_t arming_timeouts = 0;     // arming attempts that did not enable every drive in time
  bool estop_configured = false;         // daemon.estop.bus is set
  bool estop_permitted = true;           // the emergency-stop input permits motion now
  std::uint64_t estop_stops = 0;         // controlled stops the emergency-stop input caused
  // The window's histograms, 1 us bins from 0, up to the last non-empty bin.
  int wake_bins = 0;
  std::array<std::uint32_t, kHistogramBins> wake_histogram{};
  int period_bins = 0;
  std::array<std::uint32_t, kHistogramBins> period_histogram{};
  int buses = 0;
  std::array<BusSample, kMaxBuses> bus{};
};

class CanCycle {
 public:
  // Builds the buses and masters (and in sim mode the simulated drives, at the ready pose).
  // Throws std::runtime_error (SocketCAN) or std::invalid_argument (options) naming the bus.
  CanCycle(const AceConfig& config, core::Clock& clock);

  // The cycle of `tick`. Never allocates, locks or throws.
  void Run(const core::PeriodicTick& tick);

  // From any thread; taken at the start of the next cycle (a newer command replaces an older
  // one not yet taken).
  void Command(MotionCommand command) {
    command_.store(static_cast<std::uint32_t>(command), std::memory_order_release);
  }
  // Shutdown: a controlled stop, then shutdown_done(). A flag of its own, so that no later
  // command can overwrite it.
  void RequestShutdown() { shutdown_flag_.store(true, std::memory_order_release); }
  Motion motion() const { return motion_.load(std::memory_order_acquire); }
  // Bus b's first fault, readable from any thread (the masters themselves belong to the CAN
  // thread).
  io::Cia402Fault bus_fault(std::size_t bus) const;
  bool shutdown_done() const { return shutdown_done_.load(std::memory_order_acquire); }

  core::Mailbox<SetpointSegment>& setpoints() { return setpoints_; }
  // Whether the queues for the recorder are filled (off: nothing drains them). Before Run().
  void EnableRecording(bool on) { recording_ = on; }
  core::SpscQueue<RobotSample>& robot_samples() { return robot_samples_; }
  // Empties the recorder's queues without recording (the recorder's thread, after a failure).
  void DiscardRecorded();
  // The newest robot state and diagnostics, for telemetry (which publishes at its own rate).
  core::Mailbox<RobotSample>& latest_robot_sample() { return latest_robot_; }
  core::Mailbox<DiagnosticsSample>& latest_diagnostics() { return latest_diagnostics_; }
  core::SpscQueue<DiagnosticsSample>& diagnostics() { return diagnostics_; }
  // Samples the queues refused because the recorder fell behind.
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

  // Wake-up latency and period over the whole run (the diagnostics' are per window). Read
  // them once the CAN thread has ended.
  const core::DurationHistogram& run_wake_latency() const { return run_wake_latency_; }
  const core::DurationHistogram& run_period() const { return run_period_; }

  std::size_t joints() const { return joints_.size(); }
  const io::Cia402Master& master(std::size_t bus) const { return *buses_[bus].master; }
  std::size_t buses() const { return buses_.size(); }
  // The names of the buses in the order of buses() and of the diagnostics (the configured
  // buses that have drives).
  std::vector<std::string> bus_names() const;
  // Sim mode: the simulated drive of joint j and the in-process bus of bus b, for the
  // simulator's fault injection (nullptr in live mode).
  sim::SimulatedCia402Drive* simulated_drive(std::size_t j);
  io::InProcessCanNetwork* sim_network(std::size_t bus);
  std::size_t bus_of_joint(std::size_t j) const { return joints_[j].bus; }
  // Sim mode with daemon.estop.bus set: the simulated safety controller (else nullptr).
  sim::SimulatedSafetyController* simulated_safety() { return safety_.get(); }
  // Whether the emergency-stop input permitted motion at the last cycle (true without one).
  // The CAN thread's (and tests') view; nothing else reads it.
  bool estop_permitted() const { return !estop_ || estop_->Permitted(last_wake_ns_); }

 private:
  struct Bus {
    std::unique_ptr<io::InProcessCanNetwork> network;  // sim mode
    std::unique_ptr<io::CanBus> socket;                // live mode
    io::CanBus* bus = nullptr;
    std::unique_ptr<io::Cia402Master> master;
    std::vector<std::unique_ptr<sim::SimulatedCia402Drive>> drives;  // sim mode
    std::vector<io::DriveSetpoint> setpoints;
    double load = 0.0;
  };
  struct Joint {
    std::size_t bus = 0;
    std::size_t index = 0;  // within its bus
    robot::JointLimit limits;
    control::JointBrake brake;
    double q_cmd = 0.0, qd_cmd = 0.0, qd_cmd_previous = 0.0;
  };

  void TakeCommand();
  void ComputeSetpoints(const core::PeriodicTick& tick);
  void StartBraking();
  void UpdateMotion();
  void Publish(const core::PeriodicTick& tick);
  bool AnyBusFault() const;
  bool AllBusesRunning() const;
  bool AnyDriveNotDisabled() const;
  const io::DriveFeedback& Feedback(const Joint& joint) const {
    return buses_[joint.bus].master->feedback(joint.index);
  }

  core::Clock* clock_;
  bool sim_;
  double period_s_;
  std::int64_t period_ns_;
  std::int64_t diagnostics_every_;  // cycles
  std::vector<Bus> buses_;
  std::vector<Joint> joints_;
  core::Mailbox<SetpointSegment> setpoints_;
  bool have_segment_ = false;
  bool braking_ = false;  // the controlled stop runs (stopping, fault, or a segment ran out)
  bool shutdown_requested_ = false;
  bool recording_ = true;
  std::atomic<std::uint32_t> command_{0};
  std::atomic<bool> shutdown_flag_{false};
  bool arm_pending_ = false;  // arm once every bus is configured
  std::int64_t arming_since_ns_ = 0;
  // Per bus: fault kind (bits 0-7), drive + 1 (bits 8-15), code (bits 32-63).
  std::array<std::atomic<std::uint64_t>, kMaxBuses> bus_fault_{};
  std::atomic<Motion> motion_{Motion::kDisarmed};
  std::unique_ptr<io::EstopInput> estop_;
  std::unique_ptr<sim::SimulatedSafetyController> safety_;  // sim mode
  std::uint64_t estop_stops_ = 0;
  std::atomic<bool> shutdown_done_{false};
  core::SpscQueue<RobotSample> robot_samples_;
  core::SpscQueue<DiagnosticsSample> diagnostics_;
  core::Mailbox<RobotSample> latest_robot_;
  core::Mailbox<DiagnosticsSample> latest_diagnostics_;
  std::atomic<std::uint64_t> dropped_{0};
  core::DurationHistogram wake_latency_;
  core::DurationHistogram period_;
  core::DurationHistogram run_wake_latency_;
  core::DurationHistogram run_period_;
  std::int64_t last_wake_ns_ = -1;
  std::uint64_t cycles_ = 0;
  std::uint64_t missed_ = 0;
  std::int64_t cycles_since_diagnostics_ = 0;
  std::uint64_t rejected_setpoints_ = 0;
  std::uint64_t rejected_commands_ = 0;
  std::uint64_t arming_timeouts_ = 0;
  DiagnosticsSample diagnostics_sample_;  // built in place: 16 kB, not on the stack
};

}  // namespace ace::app
