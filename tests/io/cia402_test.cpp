// CANopen frames and the CiA 402 state machine: encodings against the byte layouts of CiA 301
// written out by hand, decoders that refuse what is not theirs, the statusword patterns of
// every state, and the controlword sequence that enables a drive.
#include <gtest/gtest.h>

#include "ace/io/canopen.hpp"
#include "ace/io/cia402.hpp"

namespace ace::io {
namespace {

using namespace canopen;

TEST(Canopen, SdoDownloadMatchesTheSpecifiedBytes) {
  // Write 6060h:00 = 8 (one byte) to node 5: 0x605, 2F 60 60 00 08 00 00 00.
  SdoMessage m;
  m.kind = SdoKind::kDownloadRequest;
  m.address = {0x6060, 0};
  m.value = 8;
  m.size = 1;
  const CanFrame f = SdoFrame(5, true, m);
  EXPECT_EQ(f.id, 0x605u);
  ASSERT_EQ(f.len, 8);
  const std::uint8_t expected[8] = {0x2F, 0x60, 0x60, 0x00, 0x08, 0, 0, 0};
  for (int i = 0; i < 8; ++i)
    EXPECT_EQ(f.data[i], expected[i]) << i;
  const auto back = DecodeSdo(f, 5, true);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->kind, SdoKind::kDownloadRequest);
  EXPECT_EQ(back->address, (SdoAddress{0x6060, 0}));
  EXPECT_EQ(back->value, 8u);
  EXPECT_EQ(back->size, 1);
  // The same frame is not a message from the server, nor on another node's channel.
  EXPECT_FALSE(DecodeSdo(f, 5, false));
  EXPECT_FALSE(DecodeSdo(f, 6, true));
}

TEST(Canopen, SdoResponsesAndAbortsRoundTrip) {
  SdoMessage abort;
  abort.kind = SdoKind::kAbort;
  abort.address = {0x1600, 3};
  abort.value = kSdoAbortMappingTooLong;
  const CanFrame f = SdoFrame(9, false, abort);
  EXPECT_EQ(f.id, 0x589u);
  EXPECT_EQ(f.data[0], 0x80);
  EXPECT_EQ(f.data[4], 0x42);
  EXPECT_EQ(f.data[7], 0x06);
  const auto back = DecodeSdo(f, 9, false);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->kind, SdoKind::kAbort);
  EXPECT_EQ(back->value, kSdoAbortMappingTooLong);
  SdoMessage upload;
  upload.kind = SdoKind::kUploadResponse;
  upload.address = {0x6041, 0};
  upload.value = 0x0237;
  upload.size = 2;
  const CanFrame u = SdoFrame(9, false, upload);
  EXPECT_EQ(u.data[0], 0x4B);
  const auto ub = DecodeSdo(u, 9, false);
  ASSERT_TRUE(ub);
  EXPECT_EQ(ub->value, 0x0237u);
  // A segmented upload response (0x41) is not expedited: refused.
  CanFrame segmented = u;
  segmented.data[0] = 0x41;
  EXPECT_FALSE(DecodeSdo(segmented, 9, false));
  CanFrame short_frame = u;
  short_frame.len = 7;
  EXPECT_FALSE(DecodeSdo(short_frame, 9, false));
}

TEST(Canopen, NmtHeartbeatAndEmergency) {
  const CanFrame start = NmtFrame(NmtCommand::kStart, 0);
  EXPECT_EQ(start.id, 0u);
  EXPECT_EQ(start.data[0], 0x01);
  ASSERT_TRUE(DecodeNmt(start));
  CanFrame bad = start;
  bad.data[0] = 0x33;
  EXPECT_FALSE(DecodeNmt(bad));
  const CanFrame hb = HeartbeatFrame(3, NmtState::kOperational);
  EXPECT_EQ(hb.id, 0x703u);
  EXPECT_EQ(DecodeHeartbeat(hb, 3), NmtState::kOperational);
  EXPECT_FALSE(DecodeHeartbeat(hb, 4));
  const CanFrame emcy = EmergencyFrame(3, {0x2310, 0x03});
  EXPECT_EQ(emcy.id, 0x083u);
  EXPECT_EQ(emcy.data[0], 0x10);
  EXPECT_EQ(emcy.data[1], 0x23);
  EXPECT_EQ(DecodeEmergency(emcy, 3)->error_code, 0x2310);
  EXPECT_EQ(MappingEntry(0x607A, 0, 32), 0x607A0020u);
}

TEST(Cia402, StatuswordPatternsDecodeToTheirStates) {
  using cia402::State;
  for (const State s : {State::kNotReadyToSwitchOn, State::kSwitchOnDisabled,
                        State::kReadyToSwitchOn, State::kSwitchedOn, State::kOperationEnabled,
                        State::kQuickStopActive, State::kFaultReactionActive, State::kFault}) {
    // Bits the state does not decide (voltage enabled, remote, target reached) change nothing.
    EXPECT_EQ(cia402::DecodeStatusword(cia402::StatuswordBits(s) | 0x0610), s)
        << cia402::ToString(s);
  }
  EXPECT_EQ(cia402::DecodeStatusword(0x0237), State::kOperationEnabled);
  EXPECT_EQ(cia402::DecodeStatusword(0x0218), State::kFault);
}

TEST(Cia402, TheControlwordSequenceEnablesADriveAndResetsAFault) {
  using cia402::State;
  State s = State::kSwitchOnDisabled;
  for (int step = 0; step < 3; ++step) {
    s = cia402::NextState(s, cia402::ControlwordToward(s, true), false);
  }
  EXPECT_EQ(s, State::kOperationEnabled);
  EXPECT_EQ(cia402::NextState(s, cia402::kCwQuickStop, false), State::kQuickStopActive);
  EXPECT_EQ(cia402::NextState(State::kQuickStopActive, cia402::kCwDisableVoltage, false),
            State::kSwitchOnDisabled);
  // A fault resets only on the rising edge of bit 7.
  EXPECT_EQ(cia402::ControlwordToward(State::kFault, true), cia402::kCwFaultReset);
  EXPECT_EQ(cia402::NextState(State::kFault, cia402::kCwFaultReset, false), State::kFault);
  EXPECT_EQ(cia402::NextState(State::kFault, cia402::kCwFaultReset, true),
            State::kSwitchOnDisabled);
  // Enable operation straight from switch-on disabled is not a transition.
  EXPECT_EQ(cia402::NextState(State::kSwitchOnDisabled, cia402::kCwEnableOperation, false),
            State::kSwitchOnDisabled);
}

}  // namespace
}  // namespace ace::io
