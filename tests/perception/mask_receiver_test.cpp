// Mask reception over real UDP sockets on the loopback interface: datagrams sent to two ports
// come out of the frame assembler as their frames; oversized and malformed ones are counted;
// binding errors name the address and port.
#include "ace/perception/mask_receiver.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <system_error>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace ace::perception {
namespace {

using ::testing::HasSubstr;

// A UDP socket sending to 127.0.0.1.
class Sender {
 public:
  Sender() : fd_(::socket(AF_INET, SOCK_DGRAM, 0)) {}
  ~Sender() { ::close(fd_); }
  void Send(std::uint16_t port, const std::vector<std::uint8_t>& bytes) {
    ::sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(port);
    to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(
        ::sendto(fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<::sockaddr*>(&to), sizeof to),
        static_cast<ssize_t>(bytes.size()));
  }

 private:
  int fd_;
};

MaskReceiverSettings Loopback(int ports) {
  MaskReceiverSettings s;
  s.address = "127.0.0.1";
  s.ports.assign(static_cast<std::size_t>(ports), 0);
  s.batch = 8;  // smaller than what is sent, so that Receive reads several batches
  return s;
}

std::vector<MaskRun> MaskOf(int camera, std::uint64_t trigger) {
  std::vector<MaskRun> runs;
  for (int r = 0; r < 300; ++r)  // 300 runs: two fragments
    runs.push_back(
        {static_cast<std::uint16_t>(r), static_cast<std::uint16_t>(camera * 40 + trigger), 5});
  return runs;
}

TEST(MaskReceiver, DatagramsOnTwoPortsBecomeFrames) {
  MaskReceiver receiver(Loopback(2));
  ASSERT_EQ(receiver.ports().size(), 2u);
  EXPECT_NE(receiver.ports()[0], 0);
  FrameAssemblerSettings settings;
  for (std::uint16_t id = 0; id < 9; ++id)
    settings.camera_ids.push_back(id);
  FrameAssembler assembler(settings);
  Sender sender;
  std::size_t sent = 0;
  for (std::uint64_t trigger = 1; trigger <= 3; ++trigger) {
    for (int camera = 0; camera < 9; ++camera) {
      MaskHeader h;
      h.camera_id = static_cast<std::uint16_t>(camera);
      h.trigger_index = trigger;
      h.width = 1440;
      h.height = 1080;
      for (const auto& d : EncodeMask(h, MaskOf(camera, trigger))) {
        sender.Send(receiver.ports()[static_cast<std::size_t>(camera % 2)], d);
        ++sent;
      }
    }
  }
  ASSERT_EQ(sent, 54u);
  std::size_t received = 0;
  for (int attempt = 0; attempt < 100 && received < sent; ++attempt) {
    if (receiver.Wait(100)) received += receiver.Receive(0, assembler);
  }
  EXPECT_EQ(received, sent);
  EXPECT_EQ(receiver.counts().datagrams, sent);
  for (std::uint64_t trigger = 1; trigger <= 3; ++trigger) {
    const auto frame = assembler.Pop(0);
    ASSERT_TRUE(frame.has_value());
    EXPECT_EQ(frame->trigger_index, trigger);
    EXPECT_EQ(frame->complete_masks, 9u);
    for (int camera = 0; camera < 9; ++camera) {
      const std::vector<MaskRun> expected = MaskOf(camera, trigger);
      EXPECT_TRUE(std::equal(frame->masks[camera].runs.begin(), frame->masks[camera].runs.end(),
                             expected.begin(), expected.end()));
    }
  }
  // Nothing more waiting: no wait, nothing received.
  EXPECT_FALSE(receiver.Wait(0));
  EXPECT_EQ(receiver.Receive(0, assembler), 0u);
}

TEST(MaskReceiver, OversizedAndMalformedDatagramsAreCountedAndTheTapSeesWhatIsHandedOn) {
  MaskReceiverSettings settings = Loopback(1);
  settings.max_datagram = 1472;
  MaskReceiver receiver(settings);
  FrameAssemblerSettings assembler_settings;
  assembler_settings.camera_ids = {0};
  FrameAssembler assembler(assembler_settings);
  Sender sender;
  sender.Send(receiver.ports()[0], std::vector<std::uint8_t>(1473, 0x41));  // one byte too long
  sender.Send(receiver.ports()[0], std::vector<std::uint8_t>(1472, 0x41));  // fits; not a mask
  sender.Send(receiver.ports()[0], {});                                     // empty
  // The tap (the controller's recording) sees what the assembler gets, malformed or not, at the
  // arrival time given; not the oversized one.
  std::vector<std::size_t> tapped;
  const DatagramTap tap = [&](std::span<const std::uint8_t> d, std::int64_t now) {
    EXPECT_EQ(now, 77);
    tapped.push_back(d.size());
  };
  std::size_t seen = 0;
  for (int attempt = 0;
       attempt < 100 && receiver.counts().datagrams + receiver.counts().oversized < 3; ++attempt) {
    if (receiver.Wait(100)) seen += receiver.Receive(77, assembler, &tap);
  }
  EXPECT_EQ(seen, 2u);
  EXPECT_EQ(tapped, (std::vector<std::size_t>{1472, 0}));
  EXPECT_EQ(receiver.counts().oversized, 1u);
  EXPECT_EQ(receiver.counts().errors, 0u);
  EXPECT_EQ(assembler.counts().decode_errors[static_cast<int>(MaskPacketError::kBadMagic)], 1u);
  EXPECT_EQ(assembler.counts().decode_errors[static_cast<int>(MaskPacketError::kTruncated)], 1u);
}

TEST(MaskReceiver, BindingErrorsNameTheAddressAndPort) {
  MaskReceiver first(Loopback(1));
  MaskReceiverSettings taken = Loopback(1);
  taken.ports = {first.ports()[0]};
  try {
    MaskReceiver second(taken);
    FAIL() << "bound a port already bound";
  } catch (const std::system_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("127.0.0.1:" + std::to_string(first.ports()[0])));
  }
  MaskReceiverSettings bad = Loopback(1);
  bad.address = "not-an-address";
  EXPECT_THROW(MaskReceiver{bad}, std::invalid_argument);
  bad = Loopback(0);
  EXPECT_THROW(MaskReceiver{bad}, std::invalid_argument);
  bad = Loopback(65);  // more than Wait polls
  EXPECT_THROW(MaskReceiver{bad}, std::invalid_argument);
}

TEST(MaskReceiver, AReceiveReadsAtMostItsBatchesPerSocket) {
  MaskReceiverSettings settings = Loopback(1);
  settings.batch = 4;
  settings.max_batches = 2;
  MaskReceiver receiver(settings);
  FrameAssemblerSettings assembler_settings;
  assembler_settings.camera_ids = {0};
  FrameAssembler assembler(assembler_settings);
  Sender sender;
  for (int i = 0; i < 20; ++i)
    sender.Send(receiver.ports()[0], std::vector<std::uint8_t>(10, 0x41));
  ASSERT_TRUE(receiver.Wait(1000));
  // Loopback queues a datagram as it is sent (in the sender's softirq); 50 ms more lets a
  // loaded machine finish all 20 before the count is taken.
  ::usleep(50000);
  EXPECT_EQ(receiver.Receive(0, assembler), 8u);  // 2 batches of 4
  std::size_t rest = 0;
  for (int attempt = 0; attempt < 10 && rest < 12; ++attempt)
    rest += receiver.Receive(0, assembler);
  EXPECT_EQ(rest, 12u);
}

}  // namespace
}  // namespace ace::perception
