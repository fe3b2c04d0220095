// The CiA 402 master of one CAN bus: brings its drives up (NMT reset, boot-up, SDO
// configuration of cyclic synchronous position mode and of the PDO mapping, NMT start) and then,
// once per cycle, reads the drives' TPDOs (statusword, actual position and velocity), their
// heartbeats and EMCYs, sends SYNC and each drive's RPDO (controlword, target position, optional
// velocity offset), and walks every drive's state machine to operation enabled when asked.
//
// Everything happens in Cycle(), which never blocks, allocates or throws: start-up is a state
// machine advanced one cycle at a time, so the same code runs in the 1 kHz CAN thread and in
// sim mode's stepped loop. Faults are values (fault(), the counters), not exceptions.
// docs/can.md has the frame layouts, the start-up sequence and the fault policy.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "ace/core/clock.hpp"
#include "ace/io/can_bus.hpp"
#include "ace/io/canopen.hpp"
#include "ace/io/cia402.hpp"

namespace ace::io {

struct Cia402DriveConfig {
  std::string name;              // the joint's name, for messages
  std::uint8_t node = 1;         // CANopen node id, 1..127
  double counts_per_unit = 1e5;  // drive position units per rad (or m)
  bool velocity_offset = false;  // map 60B1h (velocity feed-forward) into the RPDOs
};

struct Cia402MasterOptions {
  std::string bus_name = "can0";
  std::vector<Cia402DriveConfig> drives;
  CanBitRates rates;
  bool fd = false;  // PDOs as CAN FD frames (one RPDO and one TPDO per drive)
  std::int64_t cycle_ns = 1'000'000;
  std::int64_t boot_timeout_ns = 2'000'000'000;
  std::int64_t sdo_timeout_ns = 50'000'000;
  std::uint16_t heartbeat_ms = 100;                 // producer time set on every drive (1017h)
  std::int64_t heartbeat_timeout_ns = 350'000'000;  // silence after which a drive is lost
  // The master's own heartbeat, which every drive consumes (1016h) with heartbeat_timeout_ns as
  // its consumer time: a master that stops (crashed, hung, unplugged) is noticed by the drives,
  // which then quick-stop (6007h = 3). 0 = none.
  std::uint8_t master_node = 127;
  std::uint16_t master_heartbeat_ms = 50;
  // A drive in quick stop gets quick stop until it is this slow (drive units are converted);
  // only then disable voltage, so that the drive's own ramp is never cut short.
  double standstill_velocity = 1e-3;
  int max_missed_feedback = 10;  // consecutive cycles without a drive's TPDO before a fault
  double max_bus_load = 0.70;
};

// What each cycle's frames cost on the bus, worst case, as a fraction of the cycle.
double Cia402CycleLoad(const Cia402MasterOptions& options);

// Empty when the cycle load is at most options.max_bus_load; otherwise what is wrong, with the
// figures (the one message of the configuration check and of the master's constructor).
std::string Cia402LoadProblem(const Cia402MasterOptions& options);

// Whether the master or one of its drives uses the 11-bit identifier `id` (NMT, SYNC, and per
// node EMCY, TPDO1-2, RPDO1-2, SDO both ways, heartbeat; the master's node id included): another
// user of the bus must keep off them.
bool Cia402UsesIdentifier(const Cia402MasterOptions& options, std::uint32_t id);

struct DriveSetpoint {
  double position = 0.0;  // rad or m
  double velocity = 0.0;  // feed-forward, used where velocity_offset is mapped
};

struct DriveFeedback {
  double position = 0.0;
  double velocity = 0.0;
  std::uint16_t statusword = 0;
  cia402::State state = cia402::State::kNotReadyToSwitchOn;
  std::int64_t stamp_ns = 0;  // receive time of the last TPDO with the position
  int missed_cycles = 0;      // consecutive cycles without it
  std::uint16_t last_emergency = 0;
};

enum class Cia402Phase { kBooting, kConfiguring, kRunning, kFault };
const char* ToString(Cia402Phase phase);

enum class Cia402FaultKind {
  kNone,
  kBootTimeout,    // a drive sent no boot-up message in time
  kSdoTimeout,     // a configuration SDO got no answer
  kSdoAbort,       // a drive refused a configuration SDO (code: the abort code)
  kHeartbeatLost,  // a running drive's heartbeat went silent
  kEmergency,      // a drive sent an EMCY (code: its error code)
  kDriveFault,     // a drive's statusword reports fault
  kFeedbackLost,   // a drive's TPDO missed max_missed_feedback cycles in a row
  kDriveDisabled,  // a drive left operation enabled without being asked (STO, its own stop)
  kNmtState,       // a running drive's heartbeat reports it not operational (code: the state)
  kBusOff,         // the bus went bus-off
  kBusError,       // a write failed for another reason (queue full, interface down)
};
const char* ToString(Cia402FaultKind kind);

struct Cia402Fault {
  Cia402FaultKind kind = Cia402FaultKind::kNone;
  int drive = -1;               // index into options.drives, -1 = the bus
  std::uint32_t code = 0;       // abort code, EMCY error code or CanStatus
  canopen::SdoAddress address;  // for SDO faults
};

struct Cia402MasterCounters {
  std::uint64_t cycles = 0;             // since start-up, and again from 0 once running
  std::uint64_t unexpected_frames = 0;  // identifiers no drive of this bus uses
  std::uint64_t malformed_frames = 0;   // a known identifier with a wrong length or content
  std::uint64_t emergencies = 0;
  std::uint64_t missed_feedback = 0;  // drive-cycles without a TPDO
  std::uint64_t write_failures = 0;
};

class Cia402Master {
 public:
  // Checks the options (node ids 1..127 and distinct, positive scales and times) and the bus
  // load; throws std::invalid_argument naming the bus and the problem. Allocates everything.
  Cia402Master(CanBus& bus, core::Clock& clock, Cia402MasterOptions options);

  // Frames `listener` wants go to it (the emergency-stop input), not to the drives' handling.
  void SetListener(CanFrameListener* listener) { listener_ = listener; }

  // One cycle; setpoints has one entry per drive (a shorter span holds the rest in place).
  void Cycle(std::span<const DriveSetpoint> setpoints);

  // Asks for operation enabled (true) or a stop (false: quick stop, then switch-on disabled) on
  // every drive. In the fault phase drives that were running get quick stop. Enabling
  // after a drive fault resets the fault on the drives (a rising bit 7) and clears fault().
  void RequestEnable(bool enable);

  Cia402Phase phase() const { return phase_; }
  const Cia402Fault& fault() const { return fault_; }
  bool AllOperationEnabled() const;
  const DriveFeedback& feedback(std::size_t drive) const { return drives_[drive].feedback; }
  const Cia402MasterCounters& counters() const { return counters_; }
  const Cia402MasterOptions& options() const { return options_; }

 private:
  struct SdoStep {
    canopen::SdoAddress address;
    std::uint32_t value = 0;
    std::uint8_t size = 4;
  };
  struct Drive {
    Cia402DriveConfig config;
    std::vector<SdoStep> script;  // the configuration SDOs, in order
    std::size_t next_sdo = 0;
    bool sdo_waiting = false;
    std::int64_t sdo_sent_ns = 0;
    bool booted = false;
    std::int64_t last_heartbeat_ns = 0;
    DriveFeedback feedback;
    bool position_this_cycle = false;
    std::uint16_t last_controlword = 0;
    bool was_enabled = false;                             // in operation enabled at the last TPDO
    std::optional<canopen::SdoAddress> stale_sdo_answer;  // in flight when the drive rebooted
  };

  void BuildScript(Drive& drive) const;
  void Receive();
  void Handle(const CanFrame& frame);
  void AdvanceBoot();
  void AdvanceConfiguration();
  void SendCycle(std::span<const DriveSetpoint> setpoints);
  bool Send(const CanFrame& frame);
  void Fail(Cia402FaultKind kind, int drive, std::uint32_t code = 0,
            canopen::SdoAddress address = {});
  CanFrame PdoFrame(std::uint32_t id, std::uint8_t used_bytes) const;

  CanBus* bus_;
  core::Clock* clock_;
  CanFrameListener* listener_ = nullptr;
  Cia402MasterOptions options_;
  std::vector<Drive> drives_;
  Cia402Phase phase_ = Cia402Phase::kBooting;
  Cia402Fault fault_;
  Cia402MasterCounters counters_;
  bool started_ = false;
  std::int64_t reset_sent_ns_ = 0;
  std::int64_t next_master_heartbeat_ns_ = 0;
  bool was_running_ = false;
  std::int64_t phase_start_ns_ = 0;
  bool enable_requested_ = false;
  bool drive_fault_latched_ = false;
};

}  // namespace ace::io
