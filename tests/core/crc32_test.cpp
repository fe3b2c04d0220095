// Tests of the CRC-32 that MCAP files carry: the standard check values of the zlib CRC, and the
// eight-bytes-at-a-time path against a bit-by-bit reference on every length and alignment.
#include "ace/core/crc32.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <string_view>
#include <vector>

namespace ace::core {
namespace {

std::span<const std::byte> Bytes(std::string_view text) {
  return std::as_bytes(std::span(text.data(), text.size()));
}

// The definition, one bit at a time, independent of the tables under test.
std::uint32_t BitwiseCrc32(std::span<const std::byte> data) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (const std::byte b : data) {
    crc ^= std::to_integer<std::uint32_t>(b);
    for (int bit = 0; bit < 8; ++bit) {
      crc = (crc & 1u) != 0 ? (crc >> 1) ^ 0xEDB88320u : crc >> 1;
    }
  }
  return ~crc;
}

std::vector<std::byte> RandomBytes(std::size_t size, std::uint32_t seed) {
  std::mt19937 random(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  std::vector<std::byte> bytes(size);
  for (std::byte& b : bytes) {
    b = static_cast<std::byte>(byte(random));
  }
  return bytes;
}

TEST(Crc32, MatchesStandardCheckValue) {
  EXPECT_EQ(Crc32(Bytes("123456789")), 0xCBF43926u);
}

TEST(Crc32, MatchesKnownValuesOfZlib) {
  EXPECT_EQ(Crc32({}), 0u);
  EXPECT_EQ(Crc32(Bytes("a")), 0xE8B7BE43u);
  EXPECT_EQ(Crc32(Bytes("The quick brown fox jumps over the lazy dog")), 0x414FA339u);
}

TEST(Crc32, EqualsBitwiseReferenceForEveryLengthAndAlignment) {
  const std::vector<std::byte> bytes = RandomBytes(300, 7);
  for (std::size_t offset = 0; offset < 9; ++offset) {
    for (std::size_t length = 0; offset + length <= bytes.size(); ++length) {
      const auto slice = std::span(bytes).subspan(offset, length);
      ASSERT_EQ(Crc32(slice), BitwiseCrc32(slice)) << "offset " << offset << " length " << length;
    }
  }
}

TEST(Crc32, ContinuingFromPreviousResultEqualsOneCall) {
  const std::vector<std::byte> bytes = RandomBytes(10000, 11);
  const std::uint32_t whole = Crc32(bytes);
  std::mt19937 random(13);
  for (int trial = 0; trial < 50; ++trial) {
    std::uniform_int_distribution<std::size_t> cut(0, bytes.size());
    std::size_t a = cut(random);
    std::size_t b = cut(random);
    if (a > b) {
      std::swap(a, b);
    }
    const auto all = std::span(bytes);
    std::uint32_t crc = Crc32(all.first(a));
    crc = Crc32(all.subspan(a, b - a), crc);
    crc = Crc32(all.subspan(b), crc);
    ASSERT_EQ(crc, whole) << "cuts at " << a << " and " << b;
  }
}

}  // namespace
}  // namespace ace::core
