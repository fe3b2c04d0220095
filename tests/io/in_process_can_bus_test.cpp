// The in-process CAN bus: frames arrive when their transmission ends, arbitration by identifier,
// queues that refuse and count rather than grow, bus-off, the measured load, and no allocation
// once the bus is built.
#include "ace/io/in_process_can_bus.hpp"

#include <stdexcept>

#include <gtest/gtest.h>

#include "ace/core/clock.hpp"
#include "allocation_counter.hpp"

namespace ace::io {
namespace {

constexpr std::int64_t kUs = 1000;

CanFrame Frame(std::uint32_t id, std::uint8_t len = 8) {
  CanFrame f;
  f.id = id;
  f.len = len;
  for (std::uint8_t i = 0; i < len; ++i)
    f.data[i] = static_cast<std::uint8_t>(id + i);
  return f;
}

TEST(InProcessCanBus, AFrameArrivesWhenItsTransmissionEnds) {
  core::SimulatedClock clock;
  InProcessCanNetwork bus(clock, {});
  CanBus& a = bus.AddNode();
  CanBus& b = bus.AddNode();
  ASSERT_EQ(a.Write(Frame(0x181)), CanStatus::kOk);
  CanFrame got;
  clock.AdvanceTo(134 * kUs);  // an 8-byte 11-bit frame at 1 Mbit/s: 135 us worst case
  EXPECT_EQ(b.Read(got), CanStatus::kEmpty);
  clock.AdvanceTo(135 * kUs);
  ASSERT_EQ(b.Read(got), CanStatus::kOk);
  EXPECT_EQ(got.id, 0x181u);
  EXPECT_EQ(got.len, 8);
  EXPECT_EQ(got.data[7], (0x181 + 7) & 0xFF);
  EXPECT_EQ(got.timestamp_ns, 135 * kUs);
  EXPECT_EQ(a.Read(got), CanStatus::kEmpty);  // no loopback to the sender
  EXPECT_EQ(a.counters().tx_frames, 1u);
  EXPECT_EQ(b.counters().rx_frames, 1u);
}

TEST(InProcessCanBus, TheLowestIdentifierWinsArbitrationWhenTheBusGoesIdle) {
  core::SimulatedClock clock;
  InProcessCanNetwork bus(clock, {});
  CanBus& a = bus.AddNode();
  CanBus& b = bus.AddNode();
  CanBus& c = bus.AddNode();
  CanBus& monitor = bus.AddNode();
  ASSERT_EQ(a.Write(Frame(0x300)), CanStatus::kOk);
  ASSERT_EQ(b.Write(Frame(0x080)), CanStatus::kOk);
  ASSERT_EQ(b.Write(Frame(0x100)), CanStatus::kOk);
  // Queued while 0x080 is on the bus: waits for the bus, then beats 0x100 and 0x300.
  clock.AdvanceTo(10 * kUs);
  ASSERT_EQ(c.Write(Frame(0x050)), CanStatus::kOk);
  // A node's own frames leave in the order it queued them (SocketCAN's FIFO queue discipline):
  // 0x040 waits behind that node's 0x300.
  ASSERT_EQ(a.Write(Frame(0x040)), CanStatus::kOk);
  clock.AdvanceTo(10'000 * kUs);
  const std::uint32_t expected[] = {0x080, 0x050, 0x100, 0x300, 0x040};
  for (int i = 0; i < 5; ++i) {
    CanFrame got;
    ASSERT_EQ(monitor.Read(got), CanStatus::kOk);
    EXPECT_EQ(got.id, expected[i]);
    EXPECT_EQ(got.timestamp_ns, (i + 1) * 135 * kUs);  // back to back
  }
}

TEST(InProcessCanBus, FullQueuesRefuseAndCount) {
  core::SimulatedClock clock;
  InProcessCanBusOptions options;
  options.tx_queue_frames = 2;
  options.rx_queue_frames = 3;
  InProcessCanNetwork bus(clock, options);
  CanBus& a = bus.AddNode();
  CanBus& b = bus.AddNode();
  EXPECT_EQ(a.Write(Frame(1)), CanStatus::kOk);
  EXPECT_EQ(a.Write(Frame(2)), CanStatus::kOk);
  EXPECT_EQ(a.Write(Frame(3)), CanStatus::kQueueFull);
  EXPECT_EQ(a.counters().tx_queue_full, 1u);
  for (int i = 0; i < 4; ++i) {
    clock.Advance(1000 * kUs);
    EXPECT_EQ(a.Write(Frame(static_cast<std::uint32_t>(10 + i))), CanStatus::kOk);
  }
  clock.Advance(1000 * kUs);
  CanFrame got;
  EXPECT_EQ(b.Read(got), CanStatus::kOk);
  EXPECT_EQ(got.id, 1u);  // the oldest are kept, the newest dropped
  EXPECT_EQ(b.counters().rx_overflows, 3u);
}

TEST(InProcessCanBus, InvalidFramesAreRefused) {
  core::SimulatedClock clock;
  InProcessCanNetwork bus(clock, {});
  CanBus& a = bus.AddNode();
  EXPECT_EQ(a.Write(Frame(0x800)), CanStatus::kInvalidFrame);
  EXPECT_EQ(a.Write(Frame(0x100, 9)), CanStatus::kInvalidFrame);
  CanFrame fd = Frame(0x100, 12);
  fd.fd = true;
  EXPECT_EQ(a.Write(fd), CanStatus::kInvalidFrame);  // this bus has no FD
  EXPECT_EQ(a.counters().tx_errors, 3u);
  EXPECT_THROW(InProcessCanNetwork(clock, {.name = "x", .rates = {0.0, 0.0}}),
               std::invalid_argument);
}

TEST(InProcessCanBus, BusOffRefusesWritesAndDropsPendingFrames) {
  core::SimulatedClock clock;
  InProcessCanNetwork bus(clock, {});
  CanBus& a = bus.AddNode();
  CanBus& b = bus.AddNode();
  ASSERT_EQ(a.Write(Frame(1)), CanStatus::kOk);
  bus.SetBusOff(true);
  EXPECT_EQ(a.state(), CanBusState::kBusOff);
  EXPECT_EQ(a.Write(Frame(2)), CanStatus::kBusOff);
  clock.Advance(1000 * kUs);
  CanFrame got;
  EXPECT_EQ(b.Read(got), CanStatus::kEmpty);
  bus.SetBusOff(false);
  EXPECT_EQ(a.state(), CanBusState::kErrorActive);
  EXPECT_EQ(a.counters().bus_off_events, 1u);
  EXPECT_EQ(a.counters().restarts, 1u);
  EXPECT_EQ(a.Write(Frame(3)), CanStatus::kOk);
}

TEST(InProcessCanBus, LoadIsTheBusyFractionAndNothingAllocatesOnceBuilt) {
  core::SimulatedClock clock;
  InProcessCanNetwork bus(clock, {});
  CanBus& a = bus.AddNode();
  CanBus& b = bus.AddNode();
  CanFrame got;
  const std::uint64_t before = test::AllocationCount();
  for (int cycle = 0; cycle < 1000; ++cycle) {  // two 8-byte frames per 1 ms cycle
    a.Write(Frame(0x080));
    a.Write(Frame(0x201));
    clock.Advance(1000 * kUs);
    while (b.Read(got) == CanStatus::kOk) {
    }
  }
  EXPECT_EQ(test::AllocationCount(), before);
  EXPECT_EQ(b.counters().rx_frames, 2000u);
  EXPECT_NEAR(bus.Load(), 0.270, 1e-9);
}

}  // namespace
}  // namespace ace::io
