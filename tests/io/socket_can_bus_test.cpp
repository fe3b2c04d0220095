// SocketCanBus on a real kernel CAN stack: a vcan interface (vcan0, or $ACE_VCAN). Where the
// kernel has no CAN at all (these development machines: socket(PF_CAN) fails with EAFNOSUPPORT)
// the only test that can run is the clear error; the others say why and skip. They run in the
// VM with vcan0 of issue 8.
#include "ace/io/socket_can_bus.hpp"

#include <net/if.h>

#include <cstdlib>
#include <ctime>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

namespace ace::io {
namespace {

std::string VcanName() {
  const char* name = std::getenv("ACE_VCAN");
  return name != nullptr ? name : "vcan0";
}

// Skips the calling test unless SocketCAN and the vcan interface are there.
#define REQUIRE_VCAN()                                                                     \
  do {                                                                                     \
    if (!SocketCanAvailable()) {                                                           \
      GTEST_SKIP() << "this kernel has no CAN (socket(PF_CAN) fails); run in the vcan VM"; \
    }                                                                                      \
    if (if_nametoindex(VcanName().c_str()) == 0) {                                         \
      GTEST_SKIP() << "no interface " << VcanName()                                        \
                   << " (ip link add dev vcan0 type vcan && ip link set up vcan0)";        \
    }                                                                                      \
  } while (false)

std::int64_t MonotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

SocketCanOptions Options(bool fd = false, std::vector<CanFilter> filters = {}) {
  SocketCanOptions options;
  options.interface = VcanName();
  options.fd = fd;
  options.filters = std::move(filters);
  return options;
}

CanFrame Frame(std::uint32_t id, std::uint8_t len) {
  CanFrame f;
  f.id = id;
  f.len = len;
  for (std::uint8_t i = 0; i < len; ++i)
    f.data[i] = static_cast<std::uint8_t>(0xA0 + i);
  return f;
}

// Reads with a bounded number of polls, so that a lost frame fails rather than hangs.
CanStatus ReadWithin(CanBus& bus, CanFrame& out, int polls = 100000) {
  for (int i = 0; i < polls; ++i) {
    const CanStatus s = bus.Read(out);
    if (s != CanStatus::kEmpty) return s;
  }
  return CanStatus::kEmpty;
}

TEST(SocketCanBus, OpeningFailsWithTheCauseNamed) {
  SocketCanOptions options;
  options.interface = "acecan-none";
  try {
    SocketCanBus bus(options);
    FAIL() << "opened an interface that does not exist";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("acecan-none"), std::string::npos) << message;
    if (SocketCanAvailable()) {
      EXPECT_NE(message.find("no such network interface"), std::string::npos) << message;
    } else {
      EXPECT_NE(message.find("this kernel has no CAN"), std::string::npos) << message;
    }
  }
  options.interface = std::string(20, 'x');
  EXPECT_THROW(SocketCanBus{options}, std::runtime_error);
}

TEST(SocketCanBus, ClassicFramesPassBetweenTwoSocketsWithKernelStamps) {
  REQUIRE_VCAN();
  SocketCanBus tx(Options());
  SocketCanBus rx(Options());
  const std::int64_t before = MonotonicNs();
  for (std::uint32_t i = 0; i < 100; ++i) {
    CanFrame f = Frame(0x200 + i, static_cast<std::uint8_t>(i % 9));
    f.extended = i % 2 == 1;
    ASSERT_EQ(tx.Write(f), CanStatus::kOk);
  }
  for (std::uint32_t i = 0; i < 100; ++i) {
    CanFrame got;
    ASSERT_EQ(ReadWithin(rx, got), CanStatus::kOk) << "frame " << i;
    EXPECT_EQ(got.id, 0x200 + i);
    EXPECT_EQ(got.extended, i % 2 == 1);
    EXPECT_EQ(got.len, i % 9);
    if (got.len > 0) {
      EXPECT_EQ(got.data[got.len - 1], 0xA0 + got.len - 1);
    }
    // The kernel's stamp, moved to CLOCK_MONOTONIC: between the first write and now.
    EXPECT_GE(got.timestamp_ns, before - 1'000'000);
    EXPECT_LE(got.timestamp_ns, MonotonicNs() + 1'000'000);
  }
  EXPECT_EQ(tx.counters().tx_frames, 100u);
  EXPECT_EQ(rx.counters().rx_frames, 100u);
}

TEST(SocketCanBus, FdFramesNeedAnFdSocket) {
  REQUIRE_VCAN();
  SocketCanBus classic(Options());
  CanFrame f = Frame(0x123, 64);
  f.fd = true;
  f.brs = true;
  EXPECT_EQ(classic.Write(f), CanStatus::kInvalidFrame);
  SocketCanBus tx(Options(true));
  SocketCanBus rx(Options(true));
  ASSERT_EQ(tx.Write(f), CanStatus::kOk);
  CanFrame got;
  ASSERT_EQ(ReadWithin(rx, got), CanStatus::kOk);
  EXPECT_TRUE(got.fd);
  EXPECT_TRUE(got.brs);
  EXPECT_EQ(got.len, 64);
  EXPECT_EQ(got.data[63], 0xA0 + 63);
}

TEST(SocketCanBus, FiltersPassOnlyTheMatchingIdentifiers) {
  REQUIRE_VCAN();
  SocketCanBus tx(Options());
  // TPDO1 of nodes 1..127 (0x181..0x1FF): id 0x180 under mask 0x780.
  SocketCanBus rx(Options(false, {{0x180, 0x780, false}}));
  for (const std::uint32_t id : {0x181u, 0x281u, 0x1FFu, 0x080u}) {
    ASSERT_EQ(tx.Write(Frame(id, 8)), CanStatus::kOk);
  }
  CanFrame got;
  ASSERT_EQ(ReadWithin(rx, got), CanStatus::kOk);
  EXPECT_EQ(got.id, 0x181u);
  ASSERT_EQ(ReadWithin(rx, got), CanStatus::kOk);
  EXPECT_EQ(got.id, 0x1FFu);
  EXPECT_EQ(ReadWithin(rx, got, 1000), CanStatus::kEmpty);
}

}  // namespace
}  // namespace ace::io
