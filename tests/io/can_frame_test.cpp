// CAN frames: which identifiers and lengths are valid, and the worst-case frame lengths the
// bus timing and the bus-load check rest on, against the figures published for classic CAN.
#include "ace/io/can_frame.hpp"

#include <gtest/gtest.h>

namespace ace::io {
namespace {

CanFrame Frame(std::uint32_t id, std::uint8_t len, bool extended = false, bool fd = false) {
  CanFrame f;
  f.id = id;
  f.len = len;
  f.extended = extended;
  f.fd = fd;
  return f;
}

TEST(CanFrame, ValidIdentifiersAndLengths) {
  EXPECT_TRUE(IsValidCanFrame(Frame(0x7FF, 8)));
  EXPECT_FALSE(IsValidCanFrame(Frame(0x800, 8)));
  EXPECT_TRUE(IsValidCanFrame(Frame(0x800, 8, true)));
  EXPECT_FALSE(IsValidCanFrame(Frame(0x20000000, 8, true)));
  EXPECT_FALSE(IsValidCanFrame(Frame(0x100, 9)));
  EXPECT_TRUE(IsValidCanFrame(Frame(0x100, 12, false, true)));
  EXPECT_FALSE(IsValidCanFrame(Frame(0x100, 13, false, true)));
  EXPECT_TRUE(IsValidCanFrame(Frame(0x100, 64, false, true)));
  CanFrame brs_without_fd = Frame(0x100, 8);
  brs_without_fd.brs = true;
  EXPECT_FALSE(IsValidCanFrame(brs_without_fd));
}

TEST(CanFrame, ClassicWorstCaseLengthsAreThePublishedOnes) {
  // Davis, Burns, Bril and Lukkien (2007), eq. (3): 55 and 135 bits for 0 and 8 data bytes of
  // an 11-bit frame, 80 and 160 of a 29-bit one, the 3-bit interframe space included.
  EXPECT_EQ(WorstCaseFrameBits(Frame(1, 0)).nominal, 55);
  EXPECT_EQ(WorstCaseFrameBits(Frame(1, 8)).nominal, 135);
  EXPECT_EQ(WorstCaseFrameBits(Frame(1, 0, true)).nominal, 80);
  EXPECT_EQ(WorstCaseFrameBits(Frame(1, 8, true)).nominal, 160);
  EXPECT_EQ(WorstCaseFrameTimeNs(Frame(1, 8), {1e6, 0.0}), 135'000);
  EXPECT_EQ(WorstCaseFrameTimeNs(Frame(1, 8), {500e3, 0.0}), 270'000);
}

TEST(CanFrame, FdDataPhaseRunsAtTheDataRateOnlyWithBitRateSwitch) {
  CanFrame f = Frame(1, 64, false, true);
  const CanFrameBits slow = WorstCaseFrameBits(f);
  EXPECT_EQ(slow.data, 0);
  f.brs = true;
  const CanFrameBits fast = WorstCaseFrameBits(f);
  EXPECT_EQ(fast.nominal + fast.data, slow.nominal);
  // 64 bytes: 512 data bits plus ESI and DLC, a quarter of those stuffed, 25 bits of stuff
  // count and CRC-21 with 7 fixed stuff bits, the CRC delimiter.
  EXPECT_EQ(fast.data, 517 + 517 / 4 + 25 + 7 + 1);
  EXPECT_LT(WorstCaseFrameTimeNs(f, {1e6, 5e6}), WorstCaseFrameTimeNs(f, {1e6, 0.0}) / 3);
}

}  // namespace
}  // namespace ace::io
