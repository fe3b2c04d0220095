// Table-driven CRC-32 (zlib polynomial), eight bytes per step ("slicing-by-8"): the writer runs it
// over every byte of a log twice (chunk CRC and data section CRC), so the byte-at-a-time loop
// would be a visible share of the write cost. The tables are computed at compile time.
#include "ace/core/crc32.hpp"

#include <array>

namespace ace::core {
namespace {

constexpr std::uint32_t kReflectedPolynomial = 0xEDB88320u;

using Tables = std::array<std::array<std::uint32_t, 256>, 8>;

// tables[0][b] is the CRC register update for byte b; tables[k][b] the update for byte b followed
// by k zero bytes, which lets one step fold eight input bytes with eight lookups.
constexpr Tables MakeTables() {
  Tables tables{};
  for (std::uint32_t b = 0; b < 256; ++b) {
    std::uint32_t c = b;
    for (int bit = 0; bit < 8; ++bit) {
      c = (c & 1u) != 0 ? (c >> 1) ^ kReflectedPolynomial : c >> 1;
    }
    tables[0][b] = c;
  }
  for (std::size_t k = 1; k < tables.size(); ++k) {
    for (std::size_t b = 0; b < 256; ++b) {
      const std::uint32_t previous = tables[k - 1][b];
      tables[k][b] = (previous >> 8) ^ tables[0][previous & 0xFFu];
    }
  }
  return tables;
}

constexpr Tables kTables = MakeTables();

inline std::uint32_t LoadLittleEndian32(const std::byte* p) {
  return std::to_integer<std::uint32_t>(p[0]) | std::to_integer<std::uint32_t>(p[1]) << 8 |
         std::to_integer<std::uint32_t>(p[2]) << 16 | std::to_integer<std::uint32_t>(p[3]) << 24;
}

}  // namespace

std::uint32_t Crc32(std::span<const std::byte> data, std::uint32_t crc) {
  std::uint32_t c = ~crc;
  const std::byte* p = data.data();
  std::size_t n = data.size();
  while (n >= 8) {
    const std::uint32_t low = LoadLittleEndian32(p) ^ c;
    const std::uint32_t high = LoadLittleEndian32(p + 4);
    c = kTables[7][low & 0xFFu] ^ kTables[6][(low >> 8) & 0xFFu] ^ kTables[5][(low >> 16) & 0xFFu] ^
        kTables[4][low >> 24] ^ kTables[3][high & 0xFFu] ^ kTables[2][(high >> 8) & 0xFFu] ^
        kTables[1][(high >> 16) & 0xFFu] ^ kTables[0][high >> 24];
    p += 8;
    n -= 8;
  }
  for (; n > 0; --n, ++p) {
    c = (c >> 8) ^ kTables[0][(c ^ std::to_integer<std::uint32_t>(*p)) & 0xFFu];
  }
  return ~c;
}

}  // namespace ace::core
