#include "ace/io/cia402_master.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

namespace ace::io {
namespace {

using canopen::MappingEntry;
using canopen::SdoAddress;

// Payload bytes of the PDOs of one drive (docs/can.md, "PDO layout").
constexpr std::uint8_t kRpdo1Classic = 6;  // controlword, target position
constexpr std::uint8_t kRpdo2Classic = 4;  // velocity offset
constexpr std::uint8_t kTpdo1Classic = 6;  // statusword, position actual
constexpr std::uint8_t kTpdo2Classic = 4;  // velocity actual
constexpr std::uint8_t kTpdoFd = 10;       // statusword, position actual, velocity actual

CanFrame Sized(std::uint32_t id, std::uint8_t bytes, bool fd) {
  CanFrame f;
  f.id = id;
  f.fd = fd;
  f.brs = fd;
  f.len = fd ? CanFdLength(bytes) : bytes;
  return f;
}

std::int32_t ToCounts(double value, double counts_per_unit) {
  const double counts = std::round(value * counts_per_unit);
  if (std::isnan(counts)) return 0;  // callers hold the feedback instead (SendCycle)
  // Saturate rather than wrap: a position outside the int32 range is a wiring error upstream,
  // and a wrapped target would send the drive the other way.
  if (!(counts > -2147483648.0)) return INT32_MIN;
  if (!(counts < 2147483647.0)) return INT32_MAX;
  return static_cast<std::int32_t>(counts);
}

}  // namespace

double Cia402CycleLoad(const Cia402MasterOptions& options) {
  std::int64_t busy_ns = WorstCaseFrameTimeNs(canopen::SyncFrame(), options.rates);
  for (const Cia402DriveConfig& d : options.drives) {
    const std::uint8_t rpdo1 = options.fd && d.velocity_offset ? 10 : kRpdo1Classic;
    busy_ns += WorstCaseFrameTimeNs(Sized(0x200, rpdo1, options.fd), options.rates);
    if (!options.fd && d.velocity_offset) {
      busy_ns += WorstCaseFrameTimeNs(Sized(0x300, kRpdo2Classic, false), options.rates);
    }
    if (options.fd) {
      busy_ns += WorstCaseFrameTimeNs(Sized(0x180, kTpdoFd, true), options.rates);
    } else {
      busy_ns += WorstCaseFrameTimeNs(Sized(0x180, kTpdo1Classic, false), options.rates) +
                 WorstCaseFrameTimeNs(Sized(0x280, kTpdo2Classic, false), options.rates);
    }
  }
  return static_cast<double>(busy_ns) / static_cast<double>(options.cycle_ns);
}

std::string Cia402LoadProblem(const Cia402MasterOptions& options) {
  const double load = Cia402CycleLoad(options);
  if (load <= options.max_bus_load) return {};
  return std::to_string(options.drives.size()) + " drives need " +
         std::to_string(static_cast<int>(std::lround(load * 100))) + " % of each " +
         std::to_string(options.cycle_ns / 1000) + " us cycle at " +
         std::to_string(static_cast<int>(options.rates.nominal_bps / 1000)) +
         " kbit/s (worst case, docs/can.md); at most " +
         std::to_string(static_cast<int>(std::lround(options.max_bus_load * 100))) +
         " % is allowed: spread the drives over more buses, use CAN FD or a longer cycle";
}

bool Cia402UsesIdentifier(const Cia402MasterOptions& options, std::uint32_t id) {
  if (id == canopen::kNmtId || id == canopen::kSyncId) return true;
  const std::uint32_t node = id & 0x7F;
  const bool ours = (options.master_node != 0 && node == options.master_node) ||
                    std::any_of(options.drives.begin(), options.drives.end(),
                                [&](const Cia402DriveConfig& d) { return d.node == node; });
  if (!ours) return false;
  const std::uint32_t function = id - node;
  for (const std::uint32_t base :
       {canopen::kEmcyBase, canopen::kTpdoBase[0], canopen::kTpdoBase[1], canopen::kRpdoBase[0],
        canopen::kRpdoBase[1], canopen::kSdoTxBase, canopen::kSdoRxBase, canopen::kHeartbeatBase}) {
    if (function == base) return true;
  }
  return false;
}

const char* ToString(Cia402Phase phase) {
  switch (phase) {
    case Cia402Phase::kBooting:
      return "booting";
    case Cia402Phase::kConfiguring:
      return "configuring";
    case Cia402Phase::kRunning:
      return "running";
    case Cia402Phase::kFault:
      return "fault";
  }
  return "?";
}

const char* ToString(Cia402FaultKind kind) {
  switch (kind) {
    case Cia402FaultKind::kNone:
      return "none";
    case Cia402FaultKind::kBootTimeout:
      return "boot-up timeout";
    case Cia402FaultKind::kSdoTimeout:
      return "SDO timeout";
    case Cia402FaultKind::kSdoAbort:
      return "SDO abort";
    case Cia402FaultKind::kHeartbeatLost:
      return "heartbeat lost";
    case Cia402FaultKind::kEmergency:
      return "emergency";
    case Cia402FaultKind::kDriveFault:
      return "drive fault";
    case Cia402FaultKind::kFeedbackLost:
      return "feedback lost";
    case Cia402FaultKind::kDriveDisabled:
      return "drive disabled itself";
    case Cia402FaultKind::kNmtState:
      return "drive not operational";
    case Cia402FaultKind::kBusOff:
      return "bus-off";
    case Cia402FaultKind::kBusError:
      return "bus error";
  }
  return "?";
}

Cia402Master::Cia402Master(CanBus& bus, core::Clock& clock, Cia402MasterOptions options)
    : bus_(&bus), clock_(&clock), options_(std::move(options)) {
  const std::string where = "CiA 402 master on " + options_.bus_name + ": ";
  if (options_.drives.empty()) throw std::invalid_argument(where + "no drives configured");
  if (options_.cycle_ns <= 0 || options_.sdo_timeout_ns <= 0 || options_.boot_timeout_ns <= 0 ||
      options_.heartbeat_timeout_ns <= 0 || options_.max_missed_feedback <= 0) {
    throw std::invalid_argument(where + "cycle, timeouts and miss count must be positive");
  }
  if (options_.cycle_ns % 1'000'000 != 0 || options_.cycle_ns / 1'000'000 > 255) {
    throw std::invalid_argument(where + "the cycle must be a whole number of ms, 1 to 255 " +
                                "(the interpolation period 60C2h is set in ms)");
  }
  if (options_.heartbeat_ms == 0 ||
      options_.heartbeat_timeout_ns <= std::int64_t{options_.heartbeat_ms} * 1'000'000) {
    throw std::invalid_argument(where + "the heartbeat timeout must exceed the producer time");
  }
  std::set<int> nodes;
  if (options_.master_node > canopen::kMaxNodeId) {
    throw std::invalid_argument(where + "master node id " + std::to_string(options_.master_node) +
                                " is outside 1..127 (0: no master heartbeat)");
  }
  if (options_.master_node != 0) {
    nodes.insert(options_.master_node);
    if (options_.master_heartbeat_ms == 0 ||
        std::int64_t{options_.master_heartbeat_ms} * 1'000'000 >= options_.heartbeat_timeout_ns) {
      throw std::invalid_argument(
          where + "the master's heartbeat period must be positive and below the drives' " +
          "consumer time (the heartbeat timeout)");
    }
  }
  for (const Cia402DriveConfig& d : options_.drives) {
    if (d.node < 1 || d.node > canopen::kMaxNodeId) {
      throw std::invalid_argument(where + "drive " + d.name + ": node id " +
                                  std::to_string(d.node) + " is outside 1..127");
    }
    if (!nodes.insert(d.node).second) {
      throw std::invalid_argument(where + "drive " + d.name + ": node id " +
                                  std::to_string(d.node) + " is used twice" +
                                  (d.node == options_.master_node ? " (by the master)" : ""));
    }
    if (!(d.counts_per_unit > 0.0) || !std::isfinite(d.counts_per_unit)) {
      throw std::invalid_argument(where + "drive " + d.name + ": counts_per_unit must be > 0");
    }
  }
  const std::string overload = Cia402LoadProblem(options_);
  if (!overload.empty()) throw std::invalid_argument(where + overload);
  drives_.resize(options_.drives.size());
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    drives_[i].config = options_.drives[i];
    BuildScript(drives_[i]);
  }
}

void Cia402Master::BuildScript(Drive& drive) const {
  const std::uint32_t n = drive.config.node;
  auto& s = drive.script;
  auto add = [&s](std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size) {
    s.push_back({SdoAddress{index, sub}, value, size});
  };
  // A PDO is disabled while its mapping changes (CiA 301 7.4.8.3), then enabled on its COB-ID.
  auto map_pdo = [&add](std::uint16_t comm, std::uint16_t mapping, std::uint32_t cob_id,
                        std::initializer_list<std::uint32_t> entries) {
    add(comm, 1, cob_id | canopen::kPdoCobIdInvalid, 4);
    add(comm, 2, 1, 1);  // synchronous: RPDOs act, TPDOs are sampled, at every SYNC
    add(mapping, 0, 0, 1);
    std::uint8_t sub = 1;
    for (const std::uint32_t e : entries)
      add(mapping, sub++, e, 4);
    add(mapping, 0, static_cast<std::uint32_t>(entries.size()), 1);
    add(comm, 1, cob_id, 4);
  };
  using namespace cia402;
  add(canopen::kHeartbeatProducerTime, 0, options_.heartbeat_ms, 2);
  if (options_.master_node != 0) {
    const auto consumer_ms = static_cast<std::uint32_t>(
        std::min<std::int64_t>(options_.heartbeat_timeout_ns / 1'000'000, 0xFFFF));
    add(canopen::kHeartbeatConsumerTime, 1,
        (static_cast<std::uint32_t>(options_.master_node) << 16) | consumer_ms, 4);
    add(kAbortConnectionOption, 0, static_cast<std::uint16_t>(kAbortConnectionQuickStop), 2);
  }
  add(kModesOfOperation, 0, static_cast<std::uint8_t>(kCyclicSynchronousPosition), 1);
  add(kInterpolationTimePeriod, 1, static_cast<std::uint32_t>(options_.cycle_ns / 1'000'000), 1);
  add(kInterpolationTimePeriod, 2, static_cast<std::uint8_t>(-3), 1);  // 10^-3 s
  const std::uint32_t cw = MappingEntry(kControlword, 0, 16);
  const std::uint32_t target = MappingEntry(kTargetPosition, 0, 32);
  const std::uint32_t offset = MappingEntry(kVelocityOffset, 0, 32);
  const std::uint32_t sw = MappingEntry(kStatusword, 0, 16);
  const std::uint32_t position = MappingEntry(kPositionActual, 0, 32);
  const std::uint32_t velocity = MappingEntry(kVelocityActual, 0, 32);
  if (options_.fd) {
    if (drive.config.velocity_offset) {
      map_pdo(canopen::kRpdoCommunication, canopen::kRpdoMapping, canopen::kRpdoBase[0] + n,
              {cw, target, offset});
    } else {
      map_pdo(canopen::kRpdoCommunication, canopen::kRpdoMapping, canopen::kRpdoBase[0] + n,
              {cw, target});
    }
    map_pdo(canopen::kTpdoCommunication, canopen::kTpdoMapping, canopen::kTpdoBase[0] + n,
            {sw, position, velocity});
  } else {
    map_pdo(canopen::kRpdoCommunication, canopen::kRpdoMapping, canopen::kRpdoBase[0] + n,
            {cw, target});
    if (drive.config.velocity_offset) {
      map_pdo(canopen::kRpdoCommunication + 1, canopen::kRpdoMapping + 1, canopen::kRpdoBase[1] + n,
              {offset});
    }
    map_pdo(canopen::kTpdoCommunication, canopen::kTpdoMapping, canopen::kTpdoBase[0] + n,
            {sw, position});
    map_pdo(canopen::kTpdoCommunication + 1, canopen::kTpdoMapping + 1, canopen::kTpdoBase[1] + n,
            {velocity});
  }
}

bool Cia402Master::AllOperationEnabled() const {
  if (phase_ != Cia402Phase::kRunning) return false;
  for (const Drive& d : drives_) {
    if (d.feedback.state != cia402::State::kOperationEnabled) return false;
  }
  return true;
}

void Cia402Master::RequestEnable(bool enable) {
  enable_requested_ = enable;
  if (enable && drive_fault_latched_ && phase_ == Cia402Phase::kRunning) {
    drive_fault_latched_ = false;
    fault_ = {};
  }
}

void Cia402Master::Fail(Cia402FaultKind kind, int drive, std::uint32_t code, SdoAddress address) {
  // The first fault is kept: later ones are usually its consequences.
  if (fault_.kind == Cia402FaultKind::kNone) fault_ = {kind, drive, code, address};
  const bool drive_level = kind == Cia402FaultKind::kEmergency ||
                           kind == Cia402FaultKind::kDriveFault ||
                           kind == Cia402FaultKind::kDriveDisabled;
  if (drive_level && phase_ == Cia402Phase::kRunning) {
    drive_fault_latched_ = true;  // drives are disabled until RequestEnable(true) again
    enable_requested_ = false;
    return;
  }
  phase_ = Cia402Phase::kFault;
}

bool Cia402Master::Send(const CanFrame& frame) {
  const CanStatus status = bus_->Write(frame);
  if (status == CanStatus::kOk) return true;
  ++counters_.write_failures;
  Fail(status == CanStatus::kBusOff ? Cia402FaultKind::kBusOff : Cia402FaultKind::kBusError, -1,
       static_cast<std::uint32_t>(status));
  return false;
}

void Cia402Master::Cycle(std::span<const DriveSetpoint> setpoints) {
  ++counters_.cycles;
  const std::int64_t now = clock_->NowNs();
  if (!started_) {
    started_ = true;
    phase_start_ns_ = now;
    reset_sent_ns_ = now;
    next_master_heartbeat_ns_ = now;
    Send(canopen::NmtFrame(canopen::NmtCommand::kResetCommunication, 0));
    return;
  }
  for (Drive& d : drives_)
    d.position_this_cycle = false;
  Receive();
  if (bus_->state() == CanBusState::kBusOff) Fail(Cia402FaultKind::kBusOff, -1);
  switch (phase_) {
    case Cia402Phase::kBooting:
      AdvanceBoot();
      break;
    case Cia402Phase::kConfiguring:
      AdvanceConfiguration();
      break;
    case Cia402Phase::kRunning:
      for (std::size_t i = 0; i < drives_.size(); ++i) {
        Drive& d = drives_[i];
        if (now - d.last_heartbeat_ns > options_.heartbeat_timeout_ns) {
          Fail(Cia402FaultKind::kHeartbeatLost, static_cast<int>(i));
        }
        // The first running cycle has sent no SYNC yet, so nothing is missing.
        if (!d.position_this_cycle && counters_.cycles > 1) {
          ++counters_.missed_feedback;
          if (++d.feedback.missed_cycles >= options_.max_missed_feedback) {
            Fail(Cia402FaultKind::kFeedbackLost, static_cast<int>(i));
          }
        }
      }
      if (phase_ == Cia402Phase::kRunning) SendCycle(setpoints);
      break;
    case Cia402Phase::kFault:
      // Drives that were running are told to stop on their own quick-stop ramp while the bus
      // still carries frames; SYNC keeps coming so that they act on it.
      if (was_running_ && bus_->state() != CanBusState::kBusOff) SendCycle({});
      break;
  }
  // The master's heartbeat, after the cycle's SYNC and RPDOs (which it must not delay), while
  // the bus carries frames.
  if (options_.master_node != 0 && now >= next_master_heartbeat_ns_ &&
      bus_->state() != CanBusState::kBusOff) {
    Send(canopen::HeartbeatFrame(options_.master_node, canopen::NmtState::kOperational));
    next_master_heartbeat_ns_ = now + std::int64_t{options_.master_heartbeat_ms} * 1'000'000;
  }
}

void Cia402Master::Receive() {
  CanFrame frame;
  for (;;) {
    const CanStatus status = bus_->Read(frame);
    if (status == CanStatus::kEmpty) return;
    if (status != CanStatus::kOk) {
      if (status == CanStatus::kBusOff) Fail(Cia402FaultKind::kBusOff, -1);
      return;
    }
    Handle(frame);
  }
}

void Cia402Master::Handle(const CanFrame& frame) {
  if (listener_ != nullptr && listener_->Wants(frame)) {
    listener_->OnFrame(frame);
    return;
  }
  if (frame.extended) {
    ++counters_.unexpected_frames;
    return;
  }
  const std::uint32_t function = frame.id & 0x780;
  const auto node = static_cast<std::uint8_t>(frame.id & 0x7F);
  int index = -1;
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    if (drives_[i].config.node == node) index = static_cast<int>(i);
  }
  if (index < 0 || frame.id == canopen::kSyncId) {
    ++counters_.unexpected_frames;
    return;
  }
  Drive& d = drives_[static_cast<std::size_t>(index)];
  const double scale = d.config.counts_per_unit;
  auto signed32 = [](const std::uint8_t* p) {
    return static_cast<std::int32_t>(canopen::GetLe(p, 4));
  };
  if (function == canopen::kHeartbeatBase) {
    const auto state = canopen::DecodeHeartbeat(frame, node);
    if (!state) {
      ++counters_.malformed_frames;
      return;
    }
    d.last_heartbeat_ns = frame.timestamp_ns;
    if (*state == canopen::NmtState::kBootUp) {
      // Only a boot-up after our reset counts: an older one may precede the drive's reset.
      if (frame.timestamp_ns >= reset_sent_ns_) d.booted = true;
      if (phase_ == Cia402Phase::kConfiguring) {
        // It rebooted mid-configuration and lost what was written: start its script again. The
        // answer to a request in flight may still come; it is stale, not malformed.
        if (d.sdo_waiting) d.stale_sdo_answer = d.script[d.next_sdo].address;
        d.next_sdo = 0;
        d.sdo_waiting = false;
      }
      // A drive that reboots while running has lost its configuration: a fault, not a resume.
      if (phase_ == Cia402Phase::kRunning) Fail(Cia402FaultKind::kHeartbeatLost, index);
    } else if (phase_ == Cia402Phase::kRunning && *state != canopen::NmtState::kOperational &&
               counters_.cycles > 1) {
      // Pre-operational or stopped: it processes no PDO any more.
      Fail(Cia402FaultKind::kNmtState, index, static_cast<std::uint32_t>(*state));
    }
    return;
  }
  if (function == canopen::kEmcyBase) {
    const auto emergency = canopen::DecodeEmergency(frame, node);
    if (!emergency) {
      ++counters_.malformed_frames;
      return;
    }
    ++counters_.emergencies;
    d.feedback.last_emergency = emergency->error_code;
    if (emergency->error_code != 0) Fail(Cia402FaultKind::kEmergency, index, emergency->error_code);
    return;
  }
  if (function == canopen::kSdoTxBase) {
    const auto sdo = canopen::DecodeSdo(frame, node, false);
    if (sdo && d.stale_sdo_answer && sdo->address == *d.stale_sdo_answer &&
        !(d.sdo_waiting && sdo->address == d.script[d.next_sdo].address)) {
      d.stale_sdo_answer.reset();  // the answer to a request from before the drive rebooted
      return;
    }
    if (!sdo || !d.sdo_waiting || phase_ != Cia402Phase::kConfiguring) {
      ++counters_.malformed_frames;
      return;
    }
    const SdoStep& step = d.script[d.next_sdo];
    if (sdo->address != step.address) {
      ++counters_.malformed_frames;
      return;
    }
    if (sdo->kind == canopen::SdoKind::kAbort) {
      Fail(Cia402FaultKind::kSdoAbort, index, sdo->value, step.address);
      return;
    }
    if (sdo->kind != canopen::SdoKind::kDownloadResponse) {
      ++counters_.malformed_frames;
      return;
    }
    d.sdo_waiting = false;
    ++d.next_sdo;
    return;
  }
  const bool tpdo1 = frame.id == canopen::kTpdoBase[0] + node;
  const bool tpdo2 = frame.id == canopen::kTpdoBase[1] + node && !options_.fd;
  if (tpdo1 || tpdo2) {
    const std::uint8_t need = options_.fd ? kTpdoFd : (tpdo1 ? kTpdo1Classic : kTpdo2Classic);
    if (frame.len < need || frame.fd != options_.fd) {
      ++counters_.malformed_frames;
      return;
    }
    if (tpdo2) {
      d.feedback.velocity = signed32(&frame.data[0]) / scale;
      return;
    }
    const bool was_fault = d.feedback.state == cia402::State::kFault ||
                           d.feedback.state == cia402::State::kFaultReactionActive;
    d.feedback.statusword = static_cast<std::uint16_t>(canopen::GetLe(&frame.data[0], 2));
    d.feedback.state = cia402::DecodeStatusword(d.feedback.statusword);
    d.feedback.position = signed32(&frame.data[2]) / scale;
    if (options_.fd) d.feedback.velocity = signed32(&frame.data[6]) / scale;
    d.feedback.stamp_ns = frame.timestamp_ns;
    d.feedback.missed_cycles = 0;
    d.position_this_cycle = true;
    // A fault counts when the drive enters it; the statusword goes on showing it for a cycle or
    // two after a fault reset was sent, which must not latch the fault again.
    const bool is_fault = d.feedback.state == cia402::State::kFault ||
                          d.feedback.state == cia402::State::kFaultReactionActive;
    if (is_fault && !was_fault) Fail(Cia402FaultKind::kDriveFault, index, d.feedback.statusword);
    // Leaving operation enabled without a fault and without being asked (safe torque off, the
    // drive's own quick stop input) must not be undone by re-enabling it behind the caller's back.
    const bool enabled = d.feedback.state == cia402::State::kOperationEnabled;
    if (d.was_enabled && !enabled && !is_fault && enable_requested_ && !drive_fault_latched_) {
      Fail(Cia402FaultKind::kDriveDisabled, index, d.feedback.statusword);
    }
    d.was_enabled = enabled;
    return;
  }
  ++counters_.unexpected_frames;
}

void Cia402Master::AdvanceBoot() {
  const std::int64_t now = clock_->NowNs();
  bool all = true;
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    if (drives_[i].booted) continue;
    all = false;
    if (now - phase_start_ns_ > options_.boot_timeout_ns) {
      Fail(Cia402FaultKind::kBootTimeout, static_cast<int>(i));
      return;
    }
  }
  if (!all) return;
  phase_ = Cia402Phase::kConfiguring;
  phase_start_ns_ = now;
  AdvanceConfiguration();
}

void Cia402Master::AdvanceConfiguration() {
  const std::int64_t now = clock_->NowNs();
  bool all_done = true;
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    Drive& d = drives_[i];
    if (d.sdo_waiting) {
      all_done = false;
      if (now - d.sdo_sent_ns > options_.sdo_timeout_ns) {
        Fail(Cia402FaultKind::kSdoTimeout, static_cast<int>(i), 0, d.script[d.next_sdo].address);
        return;
      }
      continue;
    }
    if (d.next_sdo == d.script.size()) continue;
    all_done = false;
    const SdoStep& step = d.script[d.next_sdo];
    canopen::SdoMessage m;
    m.kind = canopen::SdoKind::kDownloadRequest;
    m.address = step.address;
    m.value = step.value;
    m.size = step.size;
    if (!Send(canopen::SdoFrame(d.config.node, true, m))) return;
    d.sdo_waiting = true;
    d.sdo_sent_ns = now;
  }
  if (!all_done) return;
  if (!Send(canopen::NmtFrame(canopen::NmtCommand::kStart, 0))) return;
  for (Drive& d : drives_) {
    d.last_heartbeat_ns = now;  // the heartbeat timeout runs from the start
    d.feedback.missed_cycles = 0;
  }
  counters_.cycles = 0;  // cycles count from here: the next (cycle 1) sends the first SYNC
  phase_ = Cia402Phase::kRunning;
  was_running_ = true;
  phase_start_ns_ = now;
}

CanFrame Cia402Master::PdoFrame(std::uint32_t id, std::uint8_t used_bytes) const {
  return Sized(id, used_bytes, options_.fd);
}

void Cia402Master::SendCycle(std::span<const DriveSetpoint> setpoints) {
  if (!Send(canopen::SyncFrame())) return;
  const bool enable = enable_requested_ && !drive_fault_latched_ && phase_ == Cia402Phase::kRunning;
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    Drive& d = drives_[i];
    const cia402::State state = d.feedback.state;
    // Stopping a drive that is enabled goes through quick stop (its own deceleration ramp),
    // never straight to disable voltage, which would let the joint coast.
    std::uint16_t cw = !enable && state == cia402::State::kOperationEnabled
                           ? cia402::kCwQuickStop
                           : cia402::ControlwordToward(state, enable);
    // In quick stop the drive ramps down on its own: disable voltage (transition 12) only once
    // it stands still, never in the middle of the ramp.
    if (state == cia402::State::kQuickStopActive &&
        std::abs(d.feedback.velocity) > options_.standstill_velocity) {
      cw = cia402::kCwQuickStop;
    }
    // Bit 7 must rise to reset a fault: send the reset only after a cycle with it low.
    if (cw == cia402::kCwFaultReset && (d.last_controlword & cia402::kCwFaultReset) != 0) {
      cw = cia402::kCwDisableVoltage;
    }
    d.last_controlword = cw;
    // Until the drive is enabled it holds where it is: the target follows the actual position,
    // so that enabling never makes it jump to a stale setpoint.
    const bool follow = state == cia402::State::kOperationEnabled && i < setpoints.size() &&
                        std::isfinite(setpoints[i].position) &&
                        std::isfinite(setpoints[i].velocity);
    const double target = follow ? setpoints[i].position : d.feedback.position;
    const double velocity = follow ? setpoints[i].velocity : 0.0;
    const std::uint32_t n = d.config.node;
    const double scale = d.config.counts_per_unit;
    const bool offset_in_rpdo1 = options_.fd && d.config.velocity_offset;
    CanFrame rpdo = PdoFrame(canopen::kRpdoBase[0] + n, offset_in_rpdo1 ? 10 : kRpdo1Classic);
    canopen::PutLe(&rpdo.data[0], cw, 2);
    canopen::PutLe(&rpdo.data[2], static_cast<std::uint32_t>(ToCounts(target, scale)), 4);
    if (offset_in_rpdo1) {
      canopen::PutLe(&rpdo.data[6], static_cast<std::uint32_t>(ToCounts(velocity, scale)), 4);
    }
    if (!Send(rpdo)) return;
    if (!options_.fd && d.config.velocity_offset) {
      CanFrame rpdo2 = PdoFrame(canopen::kRpdoBase[1] + n, kRpdo2Classic);
      canopen::PutLe(&rpdo2.data[0], static_cast<std::uint32_t>(ToCounts(velocity, scale)), 4);
      if (!Send(rpdo2)) return;
    }
  }
}

}  // namespace ace::io
