#include "ace/io/can_frame.hpp"

#include <cmath>

namespace ace::io {

bool IsValidCanFrame(const CanFrame& frame) {
  if (frame.id > (frame.extended ? kCanExtendedIdMax : kCanStandardIdMax)) return false;
  if (!frame.fd) return frame.len <= 8 && !frame.brs;
  if (frame.len <= 8) return true;
  switch (frame.len) {
    case 12:
    case 16:
    case 20:
    case 24:
    case 32:
    case 48:
    case 64:
      return true;
    default:
      return false;
  }
}

std::uint8_t CanFdLength(int bytes) {
  if (bytes <= 8) return static_cast<std::uint8_t>(bytes < 0 ? 0 : bytes);
  for (const int len : {12, 16, 20, 24, 32, 48, 64}) {
    if (bytes <= len) return static_cast<std::uint8_t>(len);
  }
  return 64;
}

CanFrameBits WorstCaseFrameBits(const CanFrame& frame) {
  const int n = frame.len;
  CanFrameBits bits;
  if (!frame.fd) {
    const int g = frame.extended ? 54 : 34;  // stuffable bits before the data, with the CRC
    bits.nominal = g + 8 * n + 13 + (g + 8 * n - 1) / 4;
    return bits;
  }
  // CAN FD (ISO 11898-1:2015). Arbitration: SOF, identifier, RRS/SRR, IDE, FDF, res, BRS.
  const int arbitration = frame.extended ? 36 : 17;
  const int arbitration_stuff = (arbitration - 1) / 4;
  // Data phase: ESI, DLC, the data (dynamically stuffed), then the stuff count and CRC with a
  // fixed stuff bit before each 4 bits, and the CRC delimiter.
  const int crc = n <= 16 ? 17 : 21;
  const int dynamic = 1 + 4 + 8 * n;
  const int fixed_field = 4 + crc;  // stuff count (3 + parity) and CRC
  const int data_phase = dynamic + dynamic / 4 + fixed_field + (fixed_field + 3) / 4 + 1;
  // ACK slot, ACK delimiter, EOF and the interframe space, at the nominal rate.
  const int tail = 1 + 1 + 7 + 3;
  bits.nominal = arbitration + arbitration_stuff + tail;
  if (frame.brs) {
    bits.data = data_phase;
  } else {
    bits.nominal += data_phase;
  }
  return bits;
}

std::int64_t WorstCaseFrameTimeNs(const CanFrame& frame, const CanBitRates& rates) {
  const CanFrameBits bits = WorstCaseFrameBits(frame);
  double seconds = bits.nominal / rates.nominal_bps;
  if (bits.data > 0) {
    seconds += bits.data / (rates.data_bps > 0.0 ? rates.data_bps : rates.nominal_bps);
  }
  return static_cast<std::int64_t>(std::ceil(seconds * 1e9));
}

}  // namespace ace::io
