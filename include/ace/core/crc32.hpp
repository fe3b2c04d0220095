// CRC-32 as zlib, PNG and MCAP define it: reflected polynomial 0xEDB88320, initial value and
// final XOR 0xFFFFFFFF. MCAP files carry it over chunk records, the data section and the summary,
// so the writer computes it on every byte it emits and the reader checks it; the GCS command
// datagram (docs/protocols.md) carries it too. No allocation.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace ace::core {

// Returns the CRC-32 of `data`, continuing from `crc`, the result of an earlier call over the
// preceding bytes (0 to start). Like zlib's crc32(): Crc32(b, Crc32(a)) == Crc32(a followed by b).
std::uint32_t Crc32(std::span<const std::byte> data, std::uint32_t crc = 0);

}  // namespace ace::core
