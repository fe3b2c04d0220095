#include "ace/spin/gcs_link.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "ace/core/crc32.hpp"
#include "ace/core/random.hpp"

namespace ace::spin {
namespace {

using Bytes = std::array<std::uint8_t, kGcsCommandBytes>;

GcsCommandDatagram Example() {
  GcsCommandDatagram d;
  d.unit = 2;
  d.sequence = 0x01020304;
  d.sent_ns = 0x0102030405060708;
  d.tracking = true;
  d.within_limits = true;
  d.state.mirror = {0.25, -0.125};
  d.state.focus = 0.5;
  d.rate.mirror = {2.0, -1.0};
  d.rate.focus = 0.0;
  return d;
}

Bytes Encoded(const GcsCommandDatagram& d) {
  Bytes b{};
  EncodeGcsCommand(d, b);
  return b;
}

// Writes the CRC of bytes 0..43 again, after a test changed one of them.
void Reseal(Bytes& b) {
  const std::uint32_t crc = core::Crc32(std::as_bytes(std::span(b.data(), 44)));
  for (int i = 0; i < 4; ++i)
    b[44 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
}

TEST(GcsCommand, BytesAreTheDocumentedLayout) {
  const Bytes b = Encoded(Example());
  const std::vector<std::uint8_t> head(b.begin(), b.begin() + 32);
  const std::vector<std::uint8_t> expected = {
      'A',  'G',  'C',  'S',  1,    2,    0x03, 0,     // magic, version, unit, flags
      0x04, 0x03, 0x02, 0x01,                          // sequence
      0x08, 0x07, 0x06, 0x05, 0x04, 0x03, 0x02, 0x01,  // sent_ns
      0x00, 0x00, 0x80, 0x3e, 0x00, 0x00, 0x00, 0xbe, 0x00, 0x00, 0x00, 0x3f};  // 0.25, -0.125, 0.5
  EXPECT_EQ(head, expected);
  const std::uint32_t crc = core::Crc32(std::as_bytes(std::span(b.data(), 44)));
  EXPECT_EQ(b[44] | (b[45] << 8) | (b[46] << 16) | (static_cast<std::uint32_t>(b[47]) << 24), crc);
}

TEST(GcsCommand, RoundTripsAtFloatPrecision) {
  GcsCommandDatagram d = Example();
  d.state.mirror = {0.1234567, -0.3};
  d.rate.focus = -3.75;
  d.within_limits = false;
  GcsCommandDatagram out;
  ASSERT_EQ(DecodeGcsCommand(Encoded(d), out), GcsLinkError::kNone);
  EXPECT_EQ(out.unit, d.unit);
  EXPECT_EQ(out.sequence, d.sequence);
  EXPECT_EQ(out.sent_ns, d.sent_ns);
  EXPECT_TRUE(out.tracking);
  EXPECT_FALSE(out.within_limits);
  EXPECT_EQ(out.state.mirror[0], static_cast<double>(static_cast<float>(0.1234567)));
  EXPECT_EQ(out.state.mirror[1], static_cast<double>(static_cast<float>(-0.3)));
  EXPECT_EQ(out.rate.focus, -3.75);
  const GazeCommand command = ToCommand(out);
  EXPECT_DOUBLE_EQ(command.t, static_cast<double>(d.sent_ns) * 1e-9);
}

TEST(GcsCommand, EachDamageIsRefusedWithItsReasonAndLeavesTheOutputAlone) {
  const Bytes good = Encoded(Example());
  GcsCommandDatagram out;
  out.sequence = 77;
  const auto decode = [&out](std::span<const std::uint8_t> bytes) {
    return DecodeGcsCommand(bytes, out);
  };
  EXPECT_EQ(decode(std::span(good).first(47)), GcsLinkError::kBadLength);
  std::vector<std::uint8_t> longer(good.begin(), good.end());
  longer.push_back(0);
  EXPECT_EQ(decode(longer), GcsLinkError::kBadLength);
  Bytes b = good;
  b[0] = 'X';
  EXPECT_EQ(decode(b), GcsLinkError::kBadMagic);
  b = good;
  b[4] = 2;
  EXPECT_EQ(decode(b), GcsLinkError::kUnsupportedVersion);
  for (std::size_t i = 5; i < kGcsCommandBytes; ++i) {  // any other byte changed: the CRC
    b = good;
    b[i] ^= 0x10;
    EXPECT_EQ(decode(b), GcsLinkError::kBadCrc) << i;
  }
  b = good;
  b[6] |= 0x80;  // a reserved flag, with a CRC that matches
  Reseal(b);
  EXPECT_EQ(decode(b), GcsLinkError::kBadValue);
  b = good;
  b[7] = 1;
  Reseal(b);
  EXPECT_EQ(decode(b), GcsLinkError::kBadValue);
  GcsCommandDatagram nan = Example();
  nan.rate.mirror[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(decode(Encoded(nan)), GcsLinkError::kBadValue);
  GcsCommandDatagram huge = Example();
  huge.state.focus = 1e300;  // infinite as a float
  EXPECT_EQ(decode(Encoded(huge)), GcsLinkError::kBadValue);
  EXPECT_EQ(out.sequence, 77u);

  // Random bytes and every truncation are refused; none is read outside its span.
  core::Rng rng(3);
  for (int i = 0; i < 20000; ++i) {
    Bytes r;
    for (auto& byte : r)
      byte = static_cast<std::uint8_t>(rng.Uniform(0.0, 256.0));
    if (i % 2 == 0) std::memcpy(r.data(), good.data(), 5);  // past the magic and version
    EXPECT_NE(decode(r), GcsLinkError::kNone);
  }
  for (std::size_t n = 0; n < kGcsCommandBytes; ++n)
    EXPECT_EQ(decode(std::span(good).first(n)), GcsLinkError::kBadLength);
  EXPECT_EQ(out.sequence, 77u);
}

TEST(GcsSequenceCheck, TakesOnlyNewerCommandsAcrossTheWrapAndCountsTheGaps) {
  GcsSequenceCheck check;
  EXPECT_TRUE(check.Accept(0xfffffffe));  // the first is taken whatever its number
  EXPECT_TRUE(check.Accept(0xffffffff));
  EXPECT_TRUE(check.Accept(1));            // across the wrap, 0 lost
  EXPECT_FALSE(check.Accept(1));           // repeated
  EXPECT_FALSE(check.Accept(0xfffffff0));  // older
  EXPECT_TRUE(check.Accept(5));            // 2, 3, 4 lost
  EXPECT_EQ(check.accepted(), 4u);
  EXPECT_EQ(check.stale(), 2u);
  EXPECT_EQ(check.lost(), 4u);
  EXPECT_EQ(check.resyncs(), 0u);
}

TEST(GcsSequenceCheck, ARestartedSenderIsFollowedAfterTwoDroppedCommands) {
  GcsSequenceCheck check;
  for (std::uint32_t s = 0; s < 100000; ++s)
    ASSERT_TRUE(check.Accept(s));
  // The controller restarts and counts from 0 again.
  EXPECT_FALSE(check.Accept(0));
  EXPECT_FALSE(check.Accept(1));
  EXPECT_TRUE(check.Accept(2));  // the third in a row: a new stream
  EXPECT_TRUE(check.Accept(3));
  EXPECT_FALSE(check.Accept(3));  // and the usual rule from there
  EXPECT_EQ(check.resyncs(), 1u);
  EXPECT_EQ(check.stale(), 3u);
  EXPECT_EQ(check.lost(), 0u);
}

// A raw datagram to the receiver, as a misbehaving sender would send it.
void SendRaw(std::uint16_t port, std::span<const std::uint8_t> bytes) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(port);
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(
      ::sendto(fd, bytes.data(), bytes.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof(to)),
      static_cast<ssize_t>(bytes.size()));
  ::close(fd);
}

TEST(GcsCommandLink, CommandsCrossARealUdpSocketAndBadDatagramsAreCountedAndSkipped) {
  GcsCommandReceiver receiver("127.0.0.1", 0, 1);
  GcsCommandSender sender("127.0.0.1", receiver.port());
  std::vector<GcsCommandDatagram> got;
  const auto take = [&got](const GcsCommandDatagram& d) { got.push_back(d); };

  GazeCommand command;
  for (int i = 0; i < 100; ++i) {
    command.state.mirror = {0.001 * i, -0.002 * i};
    command.rate.focus = i;
    command.tracking = i % 2 == 0;
    ASSERT_TRUE(sender.Send(command, 1, 1'000'000LL * i));
  }
  // A replay of an old command, junk, an oversized datagram, then one more good one.
  Bytes old = Encoded(ToDatagram(command, 1, 10, 0));
  SendRaw(receiver.port(), old);
  const std::vector<std::uint8_t> junk(20, 0xaa);
  SendRaw(receiver.port(), junk);
  const std::vector<std::uint8_t> oversized(1000, 0x55);
  SendRaw(receiver.port(), oversized);
  const Bytes other_unit = Encoded(ToDatagram(command, 2, 1000, 0));  // a swapped port
  SendRaw(receiver.port(), other_unit);
  ASSERT_TRUE(sender.Send(command, 1, 200'000'000));

  for (int tries = 0; tries < 100 && got.size() < 101; ++tries) {
    receiver.Wait(100);
    receiver.Receive(take);
  }
  ASSERT_EQ(got.size(), 101u);
  for (int i = 0; i < 100; ++i) {
    EXPECT_EQ(got[i].sequence, static_cast<std::uint32_t>(i));
    EXPECT_EQ(got[i].unit, 1);
    EXPECT_EQ(got[i].sent_ns, 1'000'000LL * i);
    EXPECT_FLOAT_EQ(static_cast<float>(got[i].state.mirror[1]), static_cast<float>(-0.002 * i));
    EXPECT_EQ(got[i].tracking, i % 2 == 0);
  }
  EXPECT_EQ(got[100].sequence, 100u);
  EXPECT_EQ(receiver.sequence().stale(), 1u);
  EXPECT_EQ(receiver.sequence().lost(), 0u);
  EXPECT_EQ(receiver.errors(GcsLinkError::kBadLength), 2u);
  EXPECT_EQ(receiver.wrong_unit(), 1u);
  EXPECT_EQ(sender.sent(), 101u);
  EXPECT_EQ(sender.dropped(), 0u);
}

TEST(GcsCommandLink, ABadAddressIsAClearError) {
  try {
    GcsCommandSender sender("not-an-address", 5000);
    FAIL() << "no error";
  } catch (const std::system_error& e) {
    EXPECT_NE(std::string(e.what()).find("not-an-address"), std::string::npos);
  }
}

}  // namespace
}  // namespace ace::spin
