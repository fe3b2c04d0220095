#include "ace/io/canopen.hpp"

namespace ace::io::canopen {
namespace {

constexpr std::uint8_t kSdoAbort = 0x80;
constexpr std::uint8_t kSdoDownloadResponse = 0x60;
constexpr std::uint8_t kSdoUploadRequest = 0x40;

CanFrame Frame(std::uint32_t id, std::uint8_t len) {
  CanFrame f;
  f.id = id;
  f.len = len;
  return f;
}

bool IsClassic(const CanFrame& f, std::uint32_t id, std::uint8_t len) {
  return !f.extended && f.id == id && f.len == len;
}

}  // namespace

void PutLe(std::uint8_t* out, std::uint32_t value, int bytes) {
  for (int i = 0; i < bytes; ++i)
    out[i] = static_cast<std::uint8_t>(value >> (8 * i));
}

std::uint32_t GetLe(const std::uint8_t* in, int bytes) {
  std::uint32_t value = 0;
  for (int i = 0; i < bytes; ++i)
    value |= static_cast<std::uint32_t>(in[i]) << (8 * i);
  return value;
}

CanFrame NmtFrame(NmtCommand command, std::uint8_t node) {
  CanFrame f = Frame(kNmtId, 2);
  f.data[0] = static_cast<std::uint8_t>(command);
  f.data[1] = node;
  return f;
}

CanFrame SyncFrame() {
  return Frame(kSyncId, 0);
}

CanFrame HeartbeatFrame(std::uint8_t node, NmtState state) {
  CanFrame f = Frame(kHeartbeatBase + node, 1);
  f.data[0] = static_cast<std::uint8_t>(state);
  return f;
}

std::optional<NmtRequest> DecodeNmt(const CanFrame& frame) {
  if (!IsClassic(frame, kNmtId, 2)) return std::nullopt;
  const std::uint8_t c = frame.data[0];
  if (c != 0x01 && c != 0x02 && c != 0x80 && c != 0x81 && c != 0x82) return std::nullopt;
  if (frame.data[1] > kMaxNodeId) return std::nullopt;
  return NmtRequest{static_cast<NmtCommand>(c), frame.data[1]};
}

std::optional<NmtState> DecodeHeartbeat(const CanFrame& frame, std::uint8_t node) {
  if (!IsClassic(frame, kHeartbeatBase + node, 1)) return std::nullopt;
  const std::uint8_t s = frame.data[0] & 0x7F;  // bit 7 is the toggle bit of node guarding
  if (s != 0x00 && s != 0x04 && s != 0x05 && s != 0x7F) return std::nullopt;
  return static_cast<NmtState>(s);
}

CanFrame EmergencyFrame(std::uint8_t node, const Emergency& emergency) {
  CanFrame f = Frame(kEmcyBase + node, 8);
  PutLe(f.data.data(), emergency.error_code, 2);
  f.data[2] = emergency.error_register;
  return f;
}

std::optional<Emergency> DecodeEmergency(const CanFrame& frame, std::uint8_t node) {
  if (!IsClassic(frame, kEmcyBase + node, 8)) return std::nullopt;
  Emergency e;
  e.error_code = static_cast<std::uint16_t>(GetLe(frame.data.data(), 2));
  e.error_register = frame.data[2];
  return e;
}

CanFrame SdoFrame(std::uint8_t node, bool to_server, const SdoMessage& message) {
  CanFrame f = Frame((to_server ? kSdoRxBase : kSdoTxBase) + node, 8);
  const auto unused = static_cast<std::uint8_t>((4 - message.size) << 2);
  switch (message.kind) {
    case SdoKind::kDownloadRequest:
      f.data[0] = static_cast<std::uint8_t>(0x23 | unused);
      break;
    case SdoKind::kDownloadResponse:
      f.data[0] = kSdoDownloadResponse;
      break;
    case SdoKind::kUploadRequest:
      f.data[0] = kSdoUploadRequest;
      break;
    case SdoKind::kUploadResponse:
      f.data[0] = static_cast<std::uint8_t>(0x43 | unused);
      break;
    case SdoKind::kAbort:
      f.data[0] = kSdoAbort;
      break;
  }
  PutLe(&f.data[1], message.address.index, 2);
  f.data[3] = message.address.subindex;
  const bool carries_value = message.kind == SdoKind::kDownloadRequest ||
                             message.kind == SdoKind::kUploadResponse ||
                             message.kind == SdoKind::kAbort;
  if (carries_value) {
    PutLe(&f.data[4], message.value,
          message.kind == SdoKind::kAbort ? 4 : static_cast<int>(message.size));
  }
  return f;
}

std::optional<SdoMessage> DecodeSdo(const CanFrame& frame, std::uint8_t node, bool to_server) {
  if (!IsClassic(frame, (to_server ? kSdoRxBase : kSdoTxBase) + node, 8)) return std::nullopt;
  SdoMessage m;
  m.address.index = static_cast<std::uint16_t>(GetLe(&frame.data[1], 2));
  m.address.subindex = frame.data[3];
  const std::uint8_t c = frame.data[0];
  const auto size = static_cast<std::uint8_t>(4 - ((c >> 2) & 0x3));
  if (c == kSdoAbort) {
    m.kind = SdoKind::kAbort;
    m.value = GetLe(&frame.data[4], 4);
    return m;
  }
  if (to_server && (c & 0xF3) == 0x23) {
    m.kind = SdoKind::kDownloadRequest;
  } else if (to_server && c == kSdoUploadRequest) {
    m.kind = SdoKind::kUploadRequest;
    return m;
  } else if (!to_server && c == kSdoDownloadResponse) {
    m.kind = SdoKind::kDownloadResponse;
    return m;
  } else if (!to_server && (c & 0xF3) == 0x43) {
    m.kind = SdoKind::kUploadResponse;
  } else {
    return std::nullopt;  // segmented or block transfers, or not an SDO command at all
  }
  m.size = size;
  m.value = GetLe(&frame.data[4], size);
  return m;
}

}  // namespace ace::io::canopen
