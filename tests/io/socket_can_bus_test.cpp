// SocketCanBus on a real kernel CAN stack: a vcan interface (vcan0, or $ACE_VCAN). Where the
// kernel has no CAN at all (these development machines: socket(PF_CAN) fails with EAFNOSUPPORT)
// the only test that can run is the clear error; the others say why and skip. ctest's
// CanVm.SocketCanOnAKernelWithVcan runs them all in a QEMU VM with Debian's own kernel
// (tools/can_vm.sh).
#include "ace/io/socket_can_bus.hpp"

#include <cstdlib>
#include <ctime>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "ace/core/clock.hpp"
#include "vcan.hpp"

namespace ace::io {
namespace {

std::int64_t MonotonicNs() {
  return core::MonotonicClock().NowNs();
}

SocketCanOptions Options(bool fd = false, std::vector<CanFilter> filters = {}) {
  SocketCanOptions options;
  options.interface = test::VcanName();
  options.fd = fd;
  options.filters = std::move(filters);
  return options;
}

// Classic frames on another of the VM's interfaces.
SocketCanOptions On(const std::string& interface) {
  SocketCanOptions options = Options();
  options.interface = interface;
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
  ACE_REQUIRE_VCAN();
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
  ACE_REQUIRE_VCAN();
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
  ACE_REQUIRE_VCAN();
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

TEST(SocketCanBus, AReceiverThatFallsBehindCountsTheKernelsDrops) {
  ACE_REQUIRE_VCAN();
  SocketCanBus tx(Options());
  SocketCanOptions small = Options();
  small.receive_buffer_bytes = 4096;  // the kernel doubles it and keeps a minimum: a few frames
  SocketCanBus rx(small);
  int refused = 0;
  for (int i = 0; i < 2000; ++i) {
    if (tx.Write(Frame(0x300, 8)) != CanStatus::kOk) ++refused;
  }
  CanFrame got;
  int read = 0;
  while (rx.Read(got) == CanStatus::kOk)
    ++read;
  EXPECT_GT(read, 0);
  EXPECT_LT(read, 2000);
  // The kernel stamps a frame with the socket's drop count when it queues it (SO_RXQ_OVFL), so
  // the drops after the last queued frame show on the next one.
  ASSERT_EQ(tx.Write(Frame(0x301, 8)), CanStatus::kOk);
  ASSERT_EQ(ReadWithin(rx, got), CanStatus::kOk);
  EXPECT_EQ(got.id, 0x301u);
  ++read;
  // What the socket dropped is counted, not lost silently.
  EXPECT_EQ(rx.counters().rx_overflows + static_cast<std::uint64_t>(read) +
                static_cast<std::uint64_t>(refused),
            2001u);
  EXPECT_EQ(tx.counters().tx_frames + tx.counters().tx_queue_full, 2001u);
}

// vcan2 of tools/can_vm.sh sits behind a token bucket of 64 kbit/s with 1600 bytes of burst and
// 320 bytes of queue: about 100 frames pass at once and 20 more wait, as on a controller whose
// transmit queue is full. The write that finds it full must say so at once, not wait.
TEST(SocketCanBus, AFullTransmitQueueIsRefusedAtOnceAndCounted) {
  ACE_REQUIRE_CAN_INTERFACE(test::SlowVcanName());
  SocketCanBus tx(On(test::SlowVcanName()));
  SocketCanBus rx(On(test::SlowVcanName()));
  constexpr int kWrites = 400;
  int refused = 0;
  const std::int64_t start = MonotonicNs();
  for (int i = 0; i < kWrites; ++i) {
    CanFrame f = Frame(0x100, 8);
    f.data[0] = static_cast<std::uint8_t>(i);
    f.data[1] = static_cast<std::uint8_t>(i >> 8);
    const CanStatus s = tx.Write(f);
    if (s == CanStatus::kQueueFull) {
      ++refused;
    } else {
      ASSERT_EQ(s, CanStatus::kOk) << ToString(s);
    }
  }
  const std::int64_t took = MonotonicNs() - start;
  // The bucket passes one frame per 2 ms: writes that waited for room would take 0.5 s here.
  EXPECT_LT(took, 200'000'000) << "writes waited for the queue";
  EXPECT_GT(refused, 0);
  EXPECT_EQ(tx.counters().tx_queue_full, static_cast<std::uint64_t>(refused));
  EXPECT_EQ(tx.counters().tx_frames + static_cast<std::uint64_t>(refused),
            static_cast<std::uint64_t>(kWrites));
  // Every accepted frame arrives, in order; the refused ones are gone, not sent late.
  CanFrame got;
  std::uint64_t received = 0;
  int last = -1;
  while (received < tx.counters().tx_frames && ReadWithin(rx, got) == CanStatus::kOk) {
    const int index = got.data[0] | (got.data[1] << 8);
    EXPECT_GT(index, last);
    last = index;
    ++received;
  }
  EXPECT_EQ(received, tx.counters().tx_frames);
  EXPECT_EQ(ReadWithin(rx, got, 1000), CanStatus::kEmpty);
  EXPECT_EQ(rx.counters().rx_overflows, 0u);
  // Once the queue has drained, writes pass again on the same socket.
  core::MonotonicClock().SleepUntil(MonotonicNs() + 100'000'000);
  EXPECT_EQ(tx.Write(Frame(0x101, 8)), CanStatus::kOk);
  ASSERT_EQ(ReadWithin(rx, got), CanStatus::kOk);
  EXPECT_EQ(got.id, 0x101u);
}

// `ip link set vcan1 down` under a running bus, then up again: the kernel reports ENETDOWN once
// to every socket bound to it (and refuses writes while it is down); after up the same sockets
// carry frames again, without being reopened.
TEST(SocketCanBus, AnInterfaceThatGoesDownAndUpIsReportedAndResumed) {
  ACE_REQUIRE_CAN_INTERFACE(test::ClassicVcanName());
  SocketCanBus tx(On(test::ClassicVcanName()));
  SocketCanBus rx(On(test::ClassicVcanName()));
  CanFrame got;
  ASSERT_EQ(tx.Write(Frame(0x123, 4)), CanStatus::kOk);
  ASSERT_EQ(ReadWithin(rx, got), CanStatus::kOk);

  ASSERT_EQ(test::SetInterfaceUp(test::ClassicVcanName(), false), "");
  struct BringUp {
    ~BringUp() { test::SetInterfaceUp(test::ClassicVcanName(), true); }
  } bring_up;
  EXPECT_EQ(tx.Write(Frame(0x124, 4)), CanStatus::kDown);
  EXPECT_EQ(tx.Write(Frame(0x125, 4)), CanStatus::kDown);
  EXPECT_EQ(rx.Read(got), CanStatus::kDown);
  EXPECT_EQ(rx.Read(got), CanStatus::kEmpty);

  ASSERT_EQ(test::SetInterfaceUp(test::ClassicVcanName(), true), "");
  ASSERT_EQ(tx.Write(Frame(0x126, 4)), CanStatus::kOk);
  ASSERT_EQ(ReadWithin(rx, got), CanStatus::kOk);
  EXPECT_EQ(got.id, 0x126u);  // nothing of what was refused while down comes late
  EXPECT_EQ(tx.counters().tx_frames, 2u);
  EXPECT_EQ(tx.counters().tx_errors, 2u);
  EXPECT_EQ(rx.counters().rx_errors, 1u);
}

// The controller's error reports (here injected as a driver would send them): warning and
// passive set the state, an RX overflow is counted, bus-off refuses writes until the restart.
// None of them comes out of Read as a frame.
TEST(SocketCanBus, ControllerErrorReportsSetTheBusStateAndAreCounted) {
  const std::string name = test::ClassicVcanName();
  ACE_REQUIRE_CAN_INTERFACE(name);
  SocketCanBus bus(On(name));
  std::uint64_t seen = 0;
  auto report = [&](std::uint32_t error_class, std::uint8_t status) {
    ASSERT_EQ(test::InjectErrorFrame(name, error_class, status), "");
    CanFrame got;
    for (int i = 0; i < 100000 && bus.counters().error_frames == seen; ++i)
      ASSERT_EQ(bus.Read(got), CanStatus::kEmpty);
    ASSERT_EQ(bus.counters().error_frames, ++seen) << "the error report never arrived";
  };
  report(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_WARNING);
  EXPECT_EQ(bus.state(), CanBusState::kErrorWarning);
  report(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE);
  EXPECT_EQ(bus.state(), CanBusState::kErrorPassive);
  report(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_OVERFLOW);
  EXPECT_EQ(bus.counters().controller_overflows, 1u);
  EXPECT_EQ(bus.state(), CanBusState::kErrorPassive);
  report(CAN_ERR_BUSOFF, 0);
  EXPECT_EQ(bus.state(), CanBusState::kBusOff);
  EXPECT_EQ(bus.counters().bus_off_events, 1u);
  EXPECT_EQ(bus.Write(Frame(0x123, 2)), CanStatus::kBusOff);
  report(CAN_ERR_RESTARTED, 0);
  EXPECT_EQ(bus.state(), CanBusState::kErrorActive);
  EXPECT_EQ(bus.counters().restarts, 1u);
  EXPECT_EQ(bus.Write(Frame(0x123, 2)), CanStatus::kOk);
  EXPECT_EQ(bus.counters().rx_frames, 0u);
  EXPECT_EQ(bus.counters().rx_errors, 0u);
}

}  // namespace
}  // namespace ace::io
