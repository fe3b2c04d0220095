// A simulated CiA 402 servo drive: a CANopen slave on a CAN bus node that answers the daemon's
// master as a real drive would (boot-up, NMT, expedited SDO on a small object dictionary, PDO
// mapping, synchronous PDOs, heartbeat, EMCY, the power drive system's state machine) and moves
// its joint with the simulator's joint dynamics (robot::JointDynamics), one step per SYNC in
// cyclic synchronous position mode. It consumes the master's heartbeat (1016h) and, when that
// falls silent for the consumer time, sends EMCY 8130h and acts on 6007h (quick stop, disable
// voltage or fault), as a real drive protects itself from a dead master. Fault injection for
// tests: a drive fault with an EMCY, a silent drive (no heartbeat, no PDOs).
#pragma once

#include <array>
#include <cstdint>

#include "ace/core/clock.hpp"
#include "ace/io/can_bus.hpp"
#include "ace/io/canopen.hpp"
#include "ace/io/cia402.hpp"
#include "ace/robot/joint_dynamics.hpp"

namespace ace::sim {

struct Cia402DriveOptions {
  std::uint8_t node = 1;
  double counts_per_unit = 1e5;
  bool fd = false;  // send TPDOs as CAN FD frames
  robot::JointDynamicsParams dynamics;
  double command_period = 1e-3;  // the SYNC period the dynamics are discretised at [s]
  robot::JointState initial;
};

struct Cia402DriveCounters {
  std::uint64_t syncs = 0;
  std::uint64_t sdo_requests = 0;
  std::uint64_t sdo_aborts = 0;
  std::uint64_t rpdos = 0;
  std::uint64_t ignored_frames = 0;
  std::uint64_t heartbeat_timeouts = 0;  // the consumed heartbeat fell silent
};

class SimulatedCia402Drive {
 public:
  // The drive is powered off until the first Poll(), which sends its boot-up message.
  SimulatedCia402Drive(io::CanBus& bus, core::Clock& clock, Cia402DriveOptions options);

  // Handles every frame received (a SYNC steps the joint and sends the TPDOs) and sends the
  // heartbeat when due. Call at least once per SYNC period.
  void Poll();

  // A fault as the drive's own protection would raise it: fault reaction, an EMCY with
  // `error_code`, fault in the statusword until a fault reset.
  void InjectFault(std::uint16_t error_code);
  // A fault whose cause stays: fault resets are refused until ClearPersistentFault().
  void InjectPersistentFault(std::uint16_t error_code) {
    persistent_fault_ = true;
    InjectFault(error_code);
  }
  void ClearPersistentFault() { persistent_fault_ = false; }
  // Leaves operation enabled without a fault, as safe torque off or the drive's own stop input
  // would: switch on disabled.
  void InjectDisable() { state_ = io::cia402::State::kSwitchOnDisabled; }
  // Stops answering altogether (a drive whose power or cable failed), or resumes.
  void SetSilent(bool silent) { silent_ = silent; }

  io::cia402::State state() const { return state_; }
  io::canopen::NmtState nmt_state() const { return nmt_; }
  robot::JointState joint() const { return dynamics_.state(); }
  std::int8_t mode_of_operation() const { return mode_; }
  const Cia402DriveCounters& counters() const { return counters_; }

 private:
  struct Pdo {
    std::uint32_t cob_id = io::canopen::kPdoCobIdInvalid;
    std::uint8_t transmission = 0;
    std::array<std::uint32_t, 8> entries{};
    std::uint8_t count = 0;
  };

  void Handle(const io::CanFrame& frame);
  void HandleNmt(const io::canopen::NmtRequest& request);
  void HandleSdo(const io::canopen::SdoMessage& request);
  void OnSync();
  void BootUp();
  void CheckConsumedHeartbeat();
  // Reads or writes an object the PDOs may map, by its mapping entry.
  std::uint32_t ReadMapped(std::uint32_t entry) const;
  void WriteMapped(std::uint32_t entry, std::uint32_t value);
  std::uint32_t Sdo(bool write, const io::canopen::SdoAddress& a, std::uint32_t& value);
  void Send(const io::CanFrame& frame);

  io::CanBus* bus_;
  core::Clock* clock_;
  Cia402DriveOptions options_;
  robot::JointDynamics dynamics_;
  bool powered_ = false;
  bool silent_ = false;
  bool persistent_fault_ = false;
  io::canopen::NmtState nmt_ = io::canopen::NmtState::kBootUp;
  io::cia402::State state_ = io::cia402::State::kSwitchOnDisabled;
  std::int8_t mode_ = 0;
  std::uint16_t heartbeat_ms_ = 0;
  std::uint32_t consumer_ = 0;         // 1016h:01, node << 16 | time [ms]
  std::int16_t abort_connection_ = 1;  // 6007h (the profile's default: fault)
  bool consuming_ = false;             // from the first consumed heartbeat until a timeout
  std::int64_t consumed_heartbeat_ns_ = 0;
  std::int64_t next_heartbeat_ns_ = 0;
  std::uint8_t interpolation_period_ = 1;
  std::int8_t interpolation_exponent_ = -3;
  std::array<Pdo, 2> rpdo_{};
  std::array<Pdo, 2> tpdo_{};
  // Received RPDO objects, applied at the next SYNC.
  std::uint16_t controlword_ = 0;
  std::uint16_t applied_controlword_ = 0;
  std::int32_t target_counts_ = 0;
  std::int32_t velocity_offset_counts_ = 0;
  double last_target_ = 0.0;
  std::uint16_t error_code_ = 0;
  Cia402DriveCounters counters_;
};

}  // namespace ace::sim
