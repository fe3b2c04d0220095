// A CAN or CAN FD frame as the project's CAN buses carry it, independent of SocketCAN's structs,
// and the frame's length on the wire (for the transport's timing and the start-up bus-load
// check). ISO 11898-1 frame formats; the bit counts are the worst case with bit stuffing.
#pragma once

#include <array>
#include <cstdint>
#include <span>

namespace ace::io {

inline constexpr std::uint32_t kCanStandardIdMax = 0x7FF;
inline constexpr std::uint32_t kCanExtendedIdMax = 0x1FFFFFFF;

struct CanFrame {
  std::uint32_t id = 0;
  bool extended = false;  // 29-bit identifier
  bool fd = false;        // CAN FD frame (FDF)
  bool brs = false;       // CAN FD: the data phase at the data bit rate
  std::uint8_t len = 0;   // payload bytes: 0..8, CAN FD also 12, 16, 20, 24, 32, 48, 64
  std::array<std::uint8_t, 64> data{};
  // Receive time in ns of the process clock's time base: the kernel's or the controller's
  // stamp where the bus gives one, otherwise the time Read() took the frame.
  std::int64_t timestamp_ns = 0;
  // The controller's own receive stamp (SocketCAN's raw hardware timestamp), in its clock;
  // 0 where the hardware gives none.
  std::int64_t hardware_timestamp_ns = 0;

  std::span<const std::uint8_t> payload() const { return {data.data(), len}; }
};

// The identifier fits the format and the length is one the format has.
bool IsValidCanFrame(const CanFrame& frame);

// The smallest CAN FD payload length that holds `bytes` (0..64), e.g. 12 for 10.
std::uint8_t CanFdLength(int bytes);

// Nominal and data bit rates of one bus.
struct CanBitRates {
  double nominal_bps = 1e6;
  double data_bps = 0.0;  // CAN FD data phase with BRS; 0 = no FD on this bus
};

// Bits on the wire, worst case: every stuffable span maximally stuffed, plus the 3-bit
// interframe space. Classic frames: 47 + 8n bits of an 11-bit frame (67 + 8n extended) plus
// floor((34 + 8n - 1) / 4) (resp. (54 + 8n - 1) / 4) stuff bits (Davis et al., "Controller Area
// Network (CAN) schedulability analysis", 2007). CAN FD: see docs/can.md. Split into the bits
// sent at the nominal rate and those sent at the data rate (only with brs).
struct CanFrameBits {
  int nominal = 0;
  int data = 0;
};
CanFrameBits WorstCaseFrameBits(const CanFrame& frame);

// Time the frame occupies the bus at these bit rates, in ns (worst case, as above).
std::int64_t WorstCaseFrameTimeNs(const CanFrame& frame, const CanBitRates& rates);

}  // namespace ace::io
