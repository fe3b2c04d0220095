// The CiA 402 master and four simulated drives through the kernel's CAN stack: each on its own
// SocketCAN socket on vcan0 (CAN FD), cycling on a 1 kHz grid of CLOCK_MONOTONIC deadlines for
// 3000 cycles, the drives answering 400 us into each cycle as separate devices would. QEMU
// without KVM runs well below 1 kHz: the deadlines it cannot keep are skipped and counted, and
// every cycle that runs must still get every drive's answer. Needs vcan0: it runs in the VM of
// tools/can_vm.sh (ctest CanVm.*) and skips, saying why, where the kernel has no CAN.
#include <cmath>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "ace/core/clock.hpp"
#include "ace/core/periodic_timer.hpp"
#include "ace/io/cia402_master.hpp"
#include "ace/io/socket_can_bus.hpp"
#include "ace/sim/cia402_drive.hpp"
#include "vcan.hpp"

namespace ace::sim {
namespace {

constexpr std::int64_t kMs = 1'000'000;

TEST(Cia402OverSocketCan, FourDrivesFollowTheMasterThroughTheKernel) {
  ACE_REQUIRE_VCAN();
  core::MonotonicClock clock;
  io::SocketCanOptions socket;
  socket.interface = test::VcanName();
  socket.fd = true;
  io::SocketCanBus master_bus(socket);
  io::Cia402MasterOptions options;
  options.bus_name = test::VcanName();
  options.fd = true;
  options.rates = {1e6, 5e6};
  std::vector<std::unique_ptr<io::SocketCanBus>> drive_buses;
  std::vector<std::unique_ptr<SimulatedCia402Drive>> drives;
  for (int i = 0; i < 4; ++i) {
    const auto node = static_cast<std::uint8_t>(i + 1);
    options.drives.push_back({"joint" + std::to_string(i), node, 1e5, true});
    drive_buses.push_back(std::make_unique<io::SocketCanBus>(socket));
    Cia402DriveOptions d;
    d.node = node;
    d.fd = true;
    d.dynamics = {"joint", 60.0, 0.9, 0.003};
    d.initial = {0.1 * node, 0.0};
    drives.push_back(std::make_unique<SimulatedCia402Drive>(*drive_buses.back(), clock, d));
  }
  io::Cia402Master master(master_bus, clock, options);
  master.RequestEnable(true);

  core::PeriodicTimer timer(clock, kMs, clock.NowNs() + kMs);
  std::vector<io::DriveSetpoint> setpoints(4);
  int enabled_at = -1;
  double worst_error = 0.0;
  for (int k = 0; k < 3000; ++k) {
    const core::PeriodicTick tick = timer.WaitNext();
    if (enabled_at >= 0) {
      const double t = (k - enabled_at) * 1e-3;
      for (std::size_t i = 0; i < 4; ++i) {
        setpoints[i].position = 0.1 * static_cast<double>(i + 1) + 0.1 * std::sin(2 * M_PI * t);
        setpoints[i].velocity = 0.1 * 2 * M_PI * std::cos(2 * M_PI * t);
      }
    }
    master.Cycle(enabled_at >= 0 ? std::span<const io::DriveSetpoint>(setpoints)
                                 : std::span<const io::DriveSetpoint>());
    clock.SleepUntil(tick.deadline_ns + 400'000);
    for (auto& d : drives)
      d->Poll();
    if (enabled_at < 0 && master.AllOperationEnabled()) enabled_at = k;
    if (enabled_at >= 0 && k > enabled_at + 500) {
      worst_error =
          std::max(worst_error, std::abs(master.feedback(0).position - setpoints[0].position));
    }
  }
  ASSERT_GE(enabled_at, 0) << io::ToString(master.phase()) << ", "
                           << io::ToString(master.fault().kind);
  EXPECT_LT(enabled_at, 500);
  EXPECT_EQ(master.phase(), io::Cia402Phase::kRunning);
  EXPECT_EQ(master.fault().kind, io::Cia402FaultKind::kNone);
  EXPECT_EQ(master.counters().unexpected_frames, 0u);
  EXPECT_EQ(master.counters().malformed_frames, 0u);
  // Every cycle that ran got every drive's TPDO in time (cycles a slow machine skips send no
  // SYNC, so they expect none).
  EXPECT_EQ(master.counters().missed_feedback, 0u);
  // One cycle of transport, 3 ms of drive delay and the dynamics' lag at 0.63 rad/s.
  EXPECT_LT(worst_error, 0.01);
  for (const auto& d : drives)
    EXPECT_EQ(d->state(), io::cia402::State::kOperationEnabled);
  EXPECT_EQ(master_bus.counters().rx_overflows, 0u);
  std::printf("cycles run %lld, missed %lld, worst tracking error %.4f rad\n",
              static_cast<long long>(timer.cycles_run()),
              static_cast<long long>(timer.missed_total()), worst_error);
}

}  // namespace
}  // namespace ace::sim
