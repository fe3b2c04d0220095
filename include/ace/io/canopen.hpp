// The CANopen (CiA 301) services the CiA 402 master and the simulated drives exchange: NMT,
// SYNC, heartbeat, EMCY, expedited SDO and PDO mapping entries, as plain encode and decode
// functions on CanFrame. Predefined connection set COB-IDs for node ids 1..127. Byte layouts
// are in docs/can.md; every decoder checks the identifier and length it is given.
#pragma once

#include <cstdint>
#include <optional>

#include "ace/io/can_frame.hpp"

namespace ace::io::canopen {

// Predefined connection set (CiA 301 7.3.5).
inline constexpr std::uint32_t kNmtId = 0x000;
inline constexpr std::uint32_t kSyncId = 0x080;
inline constexpr std::uint32_t kEmcyBase = 0x080;
inline constexpr std::uint32_t kTpdoBase[4] = {0x180, 0x280, 0x380, 0x480};
inline constexpr std::uint32_t kRpdoBase[4] = {0x200, 0x300, 0x400, 0x500};
inline constexpr std::uint32_t kSdoTxBase = 0x580;  // server (drive) to client (master)
inline constexpr std::uint32_t kSdoRxBase = 0x600;  // client to server
inline constexpr std::uint32_t kHeartbeatBase = 0x700;

inline constexpr int kMaxNodeId = 127;

// Objects of the communication profile used here.
inline constexpr std::uint16_t kHeartbeatProducerTime = 0x1017;  // u16, ms
// Heartbeat consumer times: sub 1.. u32, bits 16-23 the producer's node id, bits 0-15 the time
// [ms] after which its silence is an error (0 = not monitored); sub 0 the entries (CiA 301).
inline constexpr std::uint16_t kHeartbeatConsumerTime = 0x1016;
inline constexpr std::uint16_t kEmcyHeartbeat = 0x8130;  // life guard or heartbeat error
inline constexpr std::uint16_t kRpdoCommunication = 0x1400;      // + PDO number - 1
inline constexpr std::uint16_t kRpdoMapping = 0x1600;
inline constexpr std::uint16_t kTpdoCommunication = 0x1800;
inline constexpr std::uint16_t kTpdoMapping = 0x1A00;
inline constexpr std::uint32_t kPdoCobIdInvalid = 0x80000000;  // bit 31 of sub 1: PDO off

enum class NmtCommand : std::uint8_t {
  kStart = 0x01,
  kStop = 0x02,
  kEnterPreOperational = 0x80,
  kResetNode = 0x81,
  kResetCommunication = 0x82,
};

// NMT states as the heartbeat reports them.
enum class NmtState : std::uint8_t {
  kBootUp = 0x00,
  kStopped = 0x04,
  kOperational = 0x05,
  kPreOperational = 0x7F,
};

CanFrame NmtFrame(NmtCommand command, std::uint8_t node);  // node 0 = all nodes
CanFrame SyncFrame();
CanFrame HeartbeatFrame(std::uint8_t node, NmtState state);

struct NmtRequest {
  NmtCommand command;
  std::uint8_t node;
};
std::optional<NmtRequest> DecodeNmt(const CanFrame& frame);
std::optional<NmtState> DecodeHeartbeat(const CanFrame& frame, std::uint8_t node);

// EMCY (CiA 301 7.2.7): error code, error register, 5 manufacturer bytes. Code 0 = error reset.
struct Emergency {
  std::uint16_t error_code = 0;
  std::uint8_t error_register = 0;
};
CanFrame EmergencyFrame(std::uint8_t node, const Emergency& emergency);
std::optional<Emergency> DecodeEmergency(const CanFrame& frame, std::uint8_t node);

// Expedited SDO transfers (at most 4 bytes of data), the only ones the master needs.
struct SdoAddress {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  bool operator==(const SdoAddress&) const = default;
};

enum class SdoKind {
  kDownloadRequest,   // client writes `value` (size bytes) to the address
  kDownloadResponse,  // server confirms
  kUploadRequest,     // client asks for the value
  kUploadResponse,    // server answers with `value` (size bytes)
  kAbort,             // either side aborts; `value` is the abort code
};

struct SdoMessage {
  SdoKind kind = SdoKind::kDownloadRequest;
  SdoAddress address;
  std::uint32_t value = 0;
  std::uint8_t size = 4;  // data bytes of an expedited transfer, 1..4
};

// Abort codes used (CiA 301 7.2.4.3.17).
inline constexpr std::uint32_t kSdoAbortUnknownCommand = 0x05040001;
inline constexpr std::uint32_t kSdoAbortNoObject = 0x06020000;
inline constexpr std::uint32_t kSdoAbortReadOnly = 0x06010002;
inline constexpr std::uint32_t kSdoAbortMappingTooLong = 0x06040042;
inline constexpr std::uint32_t kSdoAbortValueRange = 0x06090030;
inline constexpr std::uint32_t kSdoAbortStateConflict = 0x08000022;

// Frames on 0x600 + node (to_server) or 0x580 + node.
CanFrame SdoFrame(std::uint8_t node, bool to_server, const SdoMessage& message);
// nullopt if the frame is not an expedited SDO message on that node's channel in that
// direction (a segmented or block transfer, a wrong length).
std::optional<SdoMessage> DecodeSdo(const CanFrame& frame, std::uint8_t node, bool to_server);

// A PDO mapping entry (CiA 301 7.4.8.3): index << 16 | subindex << 8 | length in bits.
constexpr std::uint32_t MappingEntry(std::uint16_t index, std::uint8_t subindex,
                                     std::uint8_t bits) {
  return static_cast<std::uint32_t>(index) << 16 | static_cast<std::uint32_t>(subindex) << 8 | bits;
}

// Little-endian fields of a PDO or SDO payload.
void PutLe(std::uint8_t* out, std::uint32_t value, int bytes);
std::uint32_t GetLe(const std::uint8_t* in, int bytes);

}  // namespace ace::io::canopen
