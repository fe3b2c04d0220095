#include "ace/sim/cia402_drive.hpp"

#include <cmath>

namespace ace::sim {
namespace {

namespace canopen = io::canopen;
namespace cia402 = io::cia402;
using canopen::MappingEntry;

constexpr std::uint16_t kStatuswordRemote = 0x0200;  // bit 9: controlled over the bus
constexpr std::uint16_t kEmcyPdoLength = 0x8210;     // PDO not processed: length error
constexpr std::uint32_t kSdoAbortNotMappable = 0x06040041;

bool IsRpdoObject(std::uint32_t entry) {
  return entry == MappingEntry(cia402::kControlword, 0, 16) ||
         entry == MappingEntry(cia402::kTargetPosition, 0, 32) ||
         entry == MappingEntry(cia402::kVelocityOffset, 0, 32);
}

bool IsTpdoObject(std::uint32_t entry) {
  return entry == MappingEntry(cia402::kStatusword, 0, 16) ||
         entry == MappingEntry(cia402::kPositionActual, 0, 32) ||
         entry == MappingEntry(cia402::kVelocityActual, 0, 32);
}

int MappedBytes(const std::array<std::uint32_t, 8>& entries, std::uint8_t count) {
  int bits = 0;
  for (std::uint8_t i = 0; i < count; ++i)
    bits += static_cast<int>(entries[i] & 0xFF);
  return bits / 8;
}

}  // namespace

SimulatedCia402Drive::SimulatedCia402Drive(io::CanBus& bus, core::Clock& clock,
                                           Cia402DriveOptions options)
    : bus_(&bus),
      clock_(&clock),
      options_(std::move(options)),
      dynamics_(options_.dynamics, options_.command_period, options_.initial) {}

void SimulatedCia402Drive::Send(const io::CanFrame& frame) {
  if (!silent_) bus_->Write(frame);
}

void SimulatedCia402Drive::BootUp() {
  nmt_ = canopen::NmtState::kPreOperational;
  rpdo_ = {};
  tpdo_ = {};
  heartbeat_ms_ = 0;
  consumer_ = 0;
  consuming_ = false;
  Send(canopen::HeartbeatFrame(options_.node, canopen::NmtState::kBootUp));
}

void SimulatedCia402Drive::Poll() {
  if (!powered_) {
    powered_ = true;
    BootUp();
  }
  io::CanFrame frame;
  while (bus_->Read(frame) == io::CanStatus::kOk) {
    if (!silent_) Handle(frame);
  }
  if (!silent_) CheckConsumedHeartbeat();
  const std::int64_t now = clock_->NowNs();
  if (heartbeat_ms_ > 0 && now >= next_heartbeat_ns_) {
    Send(canopen::HeartbeatFrame(options_.node, nmt_));
    next_heartbeat_ns_ = now + std::int64_t{heartbeat_ms_} * 1'000'000;
  }
}

void SimulatedCia402Drive::InjectFault(std::uint16_t error_code) {
  state_ = cia402::State::kFaultReactionActive;
  error_code_ = error_code;
  Send(canopen::EmergencyFrame(options_.node, {error_code, 0x01}));
}

void SimulatedCia402Drive::CheckConsumedHeartbeat() {
  const std::int64_t timeout_ns = std::int64_t{consumer_ & 0xFFFF} * 1'000'000;
  if (!consuming_ || timeout_ns == 0 ||
      clock_->NowNs() - consumed_heartbeat_ns_ <= timeout_ns) {
    return;
  }
  // CiA 301: the error is signalled once, and monitoring resumes with the next heartbeat.
  consuming_ = false;
  ++counters_.heartbeat_timeouts;
  Send(canopen::EmergencyFrame(options_.node, {canopen::kEmcyHeartbeat, 0x11}));
  const bool enabled = state_ == cia402::State::kOperationEnabled;
  switch (abort_connection_) {
    case 1:
      InjectFault(canopen::kEmcyHeartbeat);
      break;
    case 2:
      state_ = cia402::State::kSwitchOnDisabled;
      break;
    case cia402::kAbortConnectionQuickStop:
      if (enabled) state_ = cia402::State::kQuickStopActive;
      break;
    default:
      break;
  }
}

void SimulatedCia402Drive::Handle(const io::CanFrame& frame) {
  if (const auto nmt = canopen::DecodeNmt(frame)) {
    if (nmt->node == 0 || nmt->node == options_.node) HandleNmt(*nmt);
    return;
  }
  if (frame.id == canopen::kSyncId && !frame.extended) {
    if (nmt_ == canopen::NmtState::kOperational) OnSync();
    return;
  }
  const std::uint32_t consumed = (consumer_ >> 16) & 0x7F;
  if (consumed != 0 && frame.id == canopen::kHeartbeatBase + consumed && !frame.extended) {
    consuming_ = true;
    consumed_heartbeat_ns_ = clock_->NowNs();
    return;
  }
  if (frame.id == canopen::kSdoRxBase + options_.node) {
    const auto sdo = canopen::DecodeSdo(frame, options_.node, true);
    if (sdo && nmt_ != canopen::NmtState::kStopped) {
      HandleSdo(*sdo);
    } else {
      ++counters_.ignored_frames;
    }
    return;
  }
  for (const Pdo& pdo : rpdo_) {
    if ((pdo.cob_id & canopen::kPdoCobIdInvalid) != 0 || frame.id != pdo.cob_id) continue;
    if (nmt_ != canopen::NmtState::kOperational) return;
    if (frame.len < MappedBytes(pdo.entries, pdo.count)) {
      ++counters_.ignored_frames;
      Send(canopen::EmergencyFrame(options_.node, {kEmcyPdoLength, 0x10}));
      return;
    }
    int offset = 0;
    for (std::uint8_t i = 0; i < pdo.count; ++i) {
      const int bytes = static_cast<int>(pdo.entries[i] & 0xFF) / 8;
      WriteMapped(pdo.entries[i], canopen::GetLe(&frame.data[offset], bytes));
      offset += bytes;
    }
    ++counters_.rpdos;
    return;
  }
  ++counters_.ignored_frames;  // other nodes' traffic, as on a real bus
}

void SimulatedCia402Drive::HandleNmt(const canopen::NmtRequest& request) {
  switch (request.command) {
    case canopen::NmtCommand::kStart:
      nmt_ = canopen::NmtState::kOperational;
      break;
    case canopen::NmtCommand::kStop:
      nmt_ = canopen::NmtState::kStopped;
      break;
    case canopen::NmtCommand::kEnterPreOperational:
      nmt_ = canopen::NmtState::kPreOperational;
      break;
    case canopen::NmtCommand::kResetNode:
    case canopen::NmtCommand::kResetCommunication:
      BootUp();
      break;
  }
}

void SimulatedCia402Drive::HandleSdo(const canopen::SdoMessage& request) {
  ++counters_.sdo_requests;
  canopen::SdoMessage response;
  response.address = request.address;
  std::uint32_t abort = canopen::kSdoAbortUnknownCommand;
  if (request.kind == canopen::SdoKind::kDownloadRequest) {
    std::uint32_t value = request.value;
    abort = Sdo(true, request.address, value);
    response.kind = canopen::SdoKind::kDownloadResponse;
  } else if (request.kind == canopen::SdoKind::kUploadRequest) {
    abort = Sdo(false, request.address, response.value);
    response.kind = canopen::SdoKind::kUploadResponse;
  }
  if (abort != 0) {
    ++counters_.sdo_aborts;
    response.kind = canopen::SdoKind::kAbort;
    response.value = abort;
  }
  Send(canopen::SdoFrame(options_.node, false, response));
}

std::uint32_t SimulatedCia402Drive::Sdo(bool write, const canopen::SdoAddress& a,
                                        std::uint32_t& value) {
  const std::uint16_t index = a.index;
  const std::uint8_t sub = a.subindex;
  auto pdo_of = [this](std::uint16_t i, std::uint16_t base, bool tx) -> Pdo* {
    const int k = i - base;
    if (k < 0 || k >= 2) return nullptr;
    return tx ? &tpdo_[static_cast<std::size_t>(k)] : &rpdo_[static_cast<std::size_t>(k)];
  };
  if (index == canopen::kHeartbeatConsumerTime) {
    if (sub == 0) {
      if (write) return canopen::kSdoAbortReadOnly;
      value = 1;
      return 0;
    }
    if (sub != 1) return canopen::kSdoAbortNoObject;
    if (write) {
      consumer_ = value;
      consuming_ = false;
    } else {
      value = consumer_;
    }
    return 0;
  }
  if (index == cia402::kAbortConnectionOption && sub == 0) {
    if (write) {
      const auto option = static_cast<std::int16_t>(value);
      if (option < 0 || option > 3) return canopen::kSdoAbortValueRange;
      abort_connection_ = option;
    } else {
      value = static_cast<std::uint16_t>(abort_connection_);
    }
    return 0;
  }
  if (index == canopen::kHeartbeatProducerTime && sub == 0) {
    if (write) {
      heartbeat_ms_ = static_cast<std::uint16_t>(value);
      next_heartbeat_ns_ = clock_->NowNs();
    } else {
      value = heartbeat_ms_;
    }
    return 0;
  }
  for (const bool tx : {false, true}) {
    const std::uint16_t comm = tx ? canopen::kTpdoCommunication : canopen::kRpdoCommunication;
    const std::uint16_t map = tx ? canopen::kTpdoMapping : canopen::kRpdoMapping;
    if (Pdo* pdo = pdo_of(index, comm, tx)) {
      if (sub == 1) {
        if (write)
          pdo->cob_id = value;
        else
          value = pdo->cob_id;
        return 0;
      }
      if (sub == 2) {
        if (write)
          pdo->transmission = static_cast<std::uint8_t>(value);
        else
          value = pdo->transmission;
        return 0;
      }
      return canopen::kSdoAbortNoObject;
    }
    if (Pdo* pdo = pdo_of(index, map, tx)) {
      if (!write) {
        if (sub > 8) return canopen::kSdoAbortNoObject;
        value = sub == 0 ? pdo->count : pdo->entries[sub - 1u];
        return 0;
      }
      // The mapping may change only while the PDO is off, entries only while the count is 0.
      if ((pdo->cob_id & canopen::kPdoCobIdInvalid) == 0) return canopen::kSdoAbortStateConflict;
      if (sub == 0) {
        if (value > 8) return canopen::kSdoAbortValueRange;
        const int bytes = MappedBytes(pdo->entries, static_cast<std::uint8_t>(value));
        if (bytes > (options_.fd ? 64 : 8)) return canopen::kSdoAbortMappingTooLong;
        pdo->count = static_cast<std::uint8_t>(value);
        return 0;
      }
      if (sub > 8) return canopen::kSdoAbortNoObject;
      if (pdo->count != 0) return canopen::kSdoAbortStateConflict;
      if (!(tx ? IsTpdoObject(value) : IsRpdoObject(value))) return kSdoAbortNotMappable;
      pdo->entries[sub - 1u] = value;
      return 0;
    }
  }
  if (index == cia402::kModesOfOperation && sub == 0) {
    if (!write) {
      value = static_cast<std::uint8_t>(mode_);
      return 0;
    }
    // This drive does cyclic synchronous position only.
    if (static_cast<std::int8_t>(value) != cia402::kCyclicSynchronousPosition) {
      return canopen::kSdoAbortValueRange;
    }
    mode_ = cia402::kCyclicSynchronousPosition;
    return 0;
  }
  if (index == cia402::kInterpolationTimePeriod && (sub == 1 || sub == 2)) {
    if (!write) {
      value = sub == 1 ? interpolation_period_ : static_cast<std::uint8_t>(interpolation_exponent_);
      return 0;
    }
    if (sub == 1) interpolation_period_ = static_cast<std::uint8_t>(value);
    if (sub == 2) interpolation_exponent_ = static_cast<std::int8_t>(value);
    // The dynamics are discretised at one period: refuse any other.
    const double period = interpolation_period_ * std::pow(10.0, interpolation_exponent_);
    if (sub == 2 && std::abs(period - options_.command_period) > 1e-9) {
      return canopen::kSdoAbortValueRange;
    }
    return 0;
  }
  const std::uint32_t mapped = MappingEntry(index, sub, 0);
  for (const std::uint32_t bits : {16u, 32u}) {
    const std::uint32_t entry = mapped | bits;
    if (IsRpdoObject(entry)) {
      if (write)
        WriteMapped(entry, value);
      else
        value = ReadMapped(entry);
      return 0;
    }
    if (IsTpdoObject(entry)) {
      if (write) return canopen::kSdoAbortReadOnly;
      value = ReadMapped(entry);
      return 0;
    }
  }
  if (index == cia402::kModesOfOperationDisplay && sub == 0 && !write) {
    value = static_cast<std::uint8_t>(mode_);
    return 0;
  }
  return canopen::kSdoAbortNoObject;
}

std::uint32_t SimulatedCia402Drive::ReadMapped(std::uint32_t entry) const {
  const std::uint16_t index = static_cast<std::uint16_t>(entry >> 16);
  const double scale = options_.counts_per_unit;
  const robot::JointState joint = dynamics_.state();
  switch (index) {
    case cia402::kStatusword:
      return cia402::StatuswordBits(state_) | kStatuswordRemote;
    case cia402::kPositionActual:
      return static_cast<std::uint32_t>(static_cast<std::int32_t>(std::lround(joint.q * scale)));
    case cia402::kVelocityActual:
      return static_cast<std::uint32_t>(static_cast<std::int32_t>(std::lround(joint.qd * scale)));
    case cia402::kControlword:
      return controlword_;
    case cia402::kTargetPosition:
      return static_cast<std::uint32_t>(target_counts_);
    case cia402::kVelocityOffset:
      return static_cast<std::uint32_t>(velocity_offset_counts_);
    default:
      return 0;
  }
}

void SimulatedCia402Drive::WriteMapped(std::uint32_t entry, std::uint32_t value) {
  switch (static_cast<std::uint16_t>(entry >> 16)) {
    case cia402::kControlword:
      controlword_ = static_cast<std::uint16_t>(value);
      break;
    case cia402::kTargetPosition:
      target_counts_ = static_cast<std::int32_t>(value);
      break;
    case cia402::kVelocityOffset:
      velocity_offset_counts_ = static_cast<std::int32_t>(value);
      break;
    default:
      break;
  }
}

void SimulatedCia402Drive::OnSync() {
  ++counters_.syncs;
  // The controlword received since the last SYNC takes effect now (synchronous RPDO).
  const bool reset_edge = (controlword_ & cia402::kCwFaultReset) != 0 &&
                          (applied_controlword_ & cia402::kCwFaultReset) == 0;
  applied_controlword_ = controlword_;
  const bool was_enabled = state_ == cia402::State::kOperationEnabled;
  if (state_ == cia402::State::kFaultReactionActive) {
    state_ = cia402::State::kFault;  // transition 14: the fault reaction is a braking step
  } else {
    const cia402::State next =
        cia402::NextState(state_, applied_controlword_, reset_edge && !persistent_fault_);
    if (state_ == cia402::State::kFault && next != cia402::State::kFault) {
      error_code_ = 0;
      Send(canopen::EmergencyFrame(options_.node, {0, 0}));  // error reset
    }
    state_ = next;
  }
  const double scale = options_.counts_per_unit;
  const robot::JointState joint = dynamics_.state();
  robot::JointCommand command{joint.q, 0.0};  // not enabled: the brake holds the joint
  const bool velocity_mapped = [&] {
    for (const Pdo& p : rpdo_) {
      for (std::uint8_t i = 0; i < p.count; ++i) {
        if ((p.entries[i] >> 16) == cia402::kVelocityOffset) return true;
      }
    }
    return false;
  }();
  if (state_ == cia402::State::kOperationEnabled && mode_ == cia402::kCyclicSynchronousPosition) {
    const double target = target_counts_ / scale;
    if (!was_enabled) last_target_ = target;
    command.q = target;
    command.qd = velocity_mapped ? velocity_offset_counts_ / scale
                                 : (target - last_target_) / options_.command_period;
    last_target_ = target;
  }
  dynamics_.Step(command);
  for (const Pdo& pdo : tpdo_) {
    if ((pdo.cob_id & canopen::kPdoCobIdInvalid) != 0 || pdo.transmission == 0 ||
        pdo.transmission > 240) {
      continue;
    }
    io::CanFrame f;
    f.id = pdo.cob_id & 0x7FF;
    f.fd = options_.fd;
    f.brs = options_.fd;
    const int bytes = MappedBytes(pdo.entries, pdo.count);
    f.len = options_.fd ? io::CanFdLength(bytes) : static_cast<std::uint8_t>(bytes);
    int offset = 0;
    for (std::uint8_t i = 0; i < pdo.count; ++i) {
      const int n = static_cast<int>(pdo.entries[i] & 0xFF) / 8;
      canopen::PutLe(&f.data[offset], ReadMapped(pdo.entries[i]), n);
      offset += n;
    }
    Send(f);
  }
}

}  // namespace ace::sim
