// The CiA 402 master against simulated drives over the in-process CAN bus, with the bus's
// timing: start-up from reset to operation enabled, a trajectory followed through the joint
// dynamics, and each fault of the daemon issue's list (drive fault with EMCY, a silent drive,
// bus-off, unexpected and malformed frames, a refused SDO, no boot-up, an overloaded bus),
// each ending in a counted fault and, where drives were running, a quick stop.
#include "ace/sim/cia402_drive.hpp"

#include <cmath>
#include <memory>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "ace/core/clock.hpp"
#include "ace/io/cia402_master.hpp"
#include "ace/io/in_process_can_bus.hpp"
#include "allocation_counter.hpp"

namespace ace::sim {
namespace {

using io::Cia402FaultKind;
using io::Cia402Phase;
using io::cia402::State;

constexpr std::int64_t kMs = 1'000'000;

io::Cia402MasterOptions MasterOptions(int drives, bool fd, bool velocity_offset) {
  io::Cia402MasterOptions o;
  o.bus_name = "sim-can0";
  o.fd = fd;
  o.rates = fd ? io::CanBitRates{1e6, 5e6} : io::CanBitRates{1e6, 0.0};
  for (int i = 0; i < drives; ++i) {
    o.drives.push_back(
        {"joint" + std::to_string(i), static_cast<std::uint8_t>(i + 1), 1e5, velocity_offset});
  }
  return o;
}

// One bus: the master on one node, each drive on its own, stepped as sim mode steps them: the
// master's cycle at the start of each millisecond, the drives half a millisecond later.
struct Bus {
  Bus(const io::Cia402MasterOptions& options, double drive_period = 1e-3)
      : network(clock, {.name = "sim-can0",
                        .rates = options.rates,
                        .fd = options.fd,
                        .tx_queue_frames = 32,
                        .rx_queue_frames = 256}),
        master_node(network.AddNode()) {
    for (const auto& d : options.drives) {
      Cia402DriveOptions o;
      o.node = d.node;
      o.counts_per_unit = d.counts_per_unit;
      o.fd = options.fd;
      o.dynamics = {d.name, 60.0, 0.9, 0.003};
      o.command_period = drive_period;
      o.initial = {0.1 * d.node, 0.0};
      drives.push_back(std::make_unique<SimulatedCia402Drive>(network.AddNode(), clock, o));
    }
    master = std::make_unique<io::Cia402Master>(master_node, clock, options);
  }

  void Cycle(std::span<const io::DriveSetpoint> setpoints = {}) {
    master->Cycle(setpoints);
    clock.Advance(kMs / 2);
    for (auto& d : drives)
      d->Poll();
    clock.Advance(kMs / 2);
  }

  // Cycles until `done` or `limit` cycles; returns the cycles taken (limit + 1 if not done).
  template <typename Done>
  int RunUntil(Done done, int limit) {
    for (int k = 0; k < limit; ++k) {
      if (done()) return k;
      Cycle();
    }
    return done() ? limit : limit + 1;
  }

  core::SimulatedClock clock;
  io::InProcessCanNetwork network;
  io::InProcessCanNode& master_node;
  std::vector<std::unique_ptr<SimulatedCia402Drive>> drives;
  std::unique_ptr<io::Cia402Master> master;
};

void BringUp(Bus& bus) {
  bus.master->RequestEnable(true);
  ASSERT_LT(bus.RunUntil([&] { return bus.master->AllOperationEnabled(); }, 500), 500)
      << "phase " << io::ToString(bus.master->phase()) << ", fault "
      << io::ToString(bus.master->fault().kind);
}

TEST(Cia402Master, BringsFdDrivesUpAndTheyFollowTheSetpoints) {
  const auto options = MasterOptions(4, true, true);
  Bus bus(options);
  BringUp(bus);
  for (const auto& d : bus.drives) {
    EXPECT_EQ(d->mode_of_operation(), 8);
    EXPECT_EQ(d->nmt_state(), io::canopen::NmtState::kOperational);
    EXPECT_EQ(d->state(), State::kOperationEnabled);
  }
  // Enabling held every joint where it was: no jump to a stale target.
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(bus.drives[i]->joint().q, 0.1 * static_cast<double>(i + 1), 1e-4);
  }
  // A 1 Hz sine of 0.2 rad about each start, with its velocity as feed-forward.
  std::vector<io::DriveSetpoint> setpoints(4);
  double worst_error = 0.0;
  const std::uint64_t allocations = test::AllocationCount();
  for (int k = 0; k < 2000; ++k) {
    const double t = k * 1e-3;
    for (std::size_t i = 0; i < 4; ++i) {
      setpoints[i].position = 0.1 * static_cast<double>(i + 1) + 0.2 * std::sin(2 * M_PI * t);
      setpoints[i].velocity = 0.2 * 2 * M_PI * std::cos(2 * M_PI * t);
    }
    bus.Cycle(setpoints);
    if (k > 500) {
      // The joint lags the setpoint by the bus (one cycle), the drive's delay (3 ms) and its
      // second-order response: about 5 ms at 1.26 rad/s, so 0.01 rad bounds it with margin.
      worst_error =
          std::max(worst_error, std::abs(bus.drives[0]->joint().q - setpoints[0].position));
    }
  }
  if (test::kCountsEveryAllocation) {
    EXPECT_EQ(test::AllocationCount(), allocations) << "the running cycles allocated";
  }
  EXPECT_LT(worst_error, 0.01);
  EXPECT_GT(worst_error, 1e-4);  // it really moved through the dynamics
  // The feedback is the drive's own state, one cycle old, in the drive's counts.
  EXPECT_NEAR(bus.master->feedback(0).position, bus.drives[0]->joint().q, 0.02);
  EXPECT_EQ(bus.master->phase(), Cia402Phase::kRunning);
  EXPECT_EQ(bus.master->counters().missed_feedback, 0u);
  EXPECT_EQ(bus.master->counters().unexpected_frames, 0u);
  EXPECT_EQ(bus.master->counters().malformed_frames, 0u);
  // The bus was as busy as the worst-case cycle load says, plus start-up and heartbeats.
  EXPECT_NEAR(bus.network.Load(), io::Cia402CycleLoad(options), 0.01);
}

TEST(Cia402Master, ClassicFramesCarryTheVelocityOffsetInASecondRpdo) {
  Bus bus(MasterOptions(1, false, true));
  BringUp(bus);
  std::vector<io::DriveSetpoint> setpoints{{0.3, 0.0}};
  for (int k = 0; k < 300; ++k)
    bus.Cycle(setpoints);
  EXPECT_NEAR(bus.drives[0]->joint().q, 0.3, 1e-3);
  EXPECT_NEAR(bus.master->feedback(0).position, 0.3, 1e-3);
  EXPECT_EQ(bus.drives[0]->counters().rpdos, 2 * bus.drives[0]->counters().syncs);
}

TEST(Cia402Master, ABusOverSeventyPercentIsRefusedWithTheFigures) {
  const auto options = MasterOptions(2, false, false);  // 705 of 1000 bit times
  EXPECT_NEAR(io::Cia402CycleLoad(options), 0.705, 1e-9);
  try {
    Bus bus(options);
    FAIL() << "an overloaded bus was accepted";
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("sim-can0"), std::string::npos) << message;
    EXPECT_NE(message.find("71 %"), std::string::npos) << message;
    EXPECT_NE(message.find("at most 70 %"), std::string::npos) << message;
  }
}

TEST(Cia402Master, ADriveFaultStopsTheOtherDrivesAndEnableResetsIt) {
  Bus bus(MasterOptions(3, true, false));
  BringUp(bus);
  bus.drives[1]->InjectFault(0x2310);  // CiA 402: continuous over-current
  bus.Cycle();
  bus.Cycle();
  EXPECT_EQ(bus.master->fault().kind, Cia402FaultKind::kEmergency);
  EXPECT_EQ(bus.master->fault().drive, 1);
  EXPECT_EQ(bus.master->fault().code, 0x2310u);
  EXPECT_EQ(bus.master->counters().emergencies, 1u);
  for (int k = 0; k < 10; ++k)
    bus.Cycle();
  EXPECT_EQ(bus.drives[1]->state(), State::kFault);
  EXPECT_EQ(bus.drives[0]->state(), State::kSwitchOnDisabled);  // via quick stop
  EXPECT_EQ(bus.drives[2]->state(), State::kSwitchOnDisabled);
  EXPECT_EQ(bus.master->phase(), Cia402Phase::kRunning);  // the bus itself is fine
  bus.master->RequestEnable(true);
  EXPECT_EQ(bus.master->fault().kind, Cia402FaultKind::kNone);
  EXPECT_LT(bus.RunUntil([&] { return bus.master->AllOperationEnabled(); }, 50), 50);
}

TEST(Cia402Master, ASilentDriveIsAFaultAndTheOthersQuickStop) {
  Bus bus(MasterOptions(2, true, false));
  BringUp(bus);
  bus.drives[1]->SetSilent(true);
  for (int k = 0; k < 20; ++k)
    bus.Cycle();
  EXPECT_EQ(bus.master->phase(), Cia402Phase::kFault);
  EXPECT_EQ(bus.master->fault().kind, Cia402FaultKind::kFeedbackLost);
  EXPECT_EQ(bus.master->fault().drive, 1);
  EXPECT_EQ(bus.drives[0]->state(), State::kSwitchOnDisabled);
}

// The master stops (its process died, its thread hangs, its cable is out): no more SYNC and no
// more of its heartbeat. Each drive consumes that heartbeat (1016h, the master's heartbeat
// timeout as consumer time), so after 350 ms it sends EMCY 8130h and quick-stops (6007h = 3)
// by itself; and the heartbeat, not SYNC, is what it watches: while the master lives a drive
// keeps its state however long SYNC pauses.
TEST(Cia402Master, DrivesQuickStopByThemselvesWhenTheMastersHeartbeatStops) {
  Bus bus(MasterOptions(2, true, false));
  BringUp(bus);
  for (int k = 0; k < 500; ++k)
    bus.Cycle();
  for (const auto& d : bus.drives) {
    EXPECT_EQ(d->state(), State::kOperationEnabled);
    EXPECT_EQ(d->counters().heartbeat_timeouts, 0u);
  }
  io::InProcessCanNode& listener = bus.network.AddNode();
  // The master stops: the drives go on polling the bus.
  int stopped_after_ms = -1;
  for (int ms = 1; ms <= 1000 && stopped_after_ms < 0; ++ms) {
    bus.clock.Advance(kMs);
    for (auto& d : bus.drives)
      d->Poll();
    if (bus.drives[0]->state() == State::kQuickStopActive) stopped_after_ms = ms;
  }
  // Its last heartbeat came within 50 ms before it stopped; the consumer time is 350 ms.
  EXPECT_GE(stopped_after_ms, 300);
  EXPECT_LE(stopped_after_ms, 352);
  for (const auto& d : bus.drives) {
    EXPECT_EQ(d->state(), State::kQuickStopActive);
    EXPECT_EQ(d->counters().heartbeat_timeouts, 1u);
  }
  int heartbeat_emergencies = 0;
  io::CanFrame f;
  bus.clock.Advance(kMs);  // the EMCYs' time on the wire
  while (listener.Read(f) == io::CanStatus::kOk) {
    for (std::uint8_t node = 1; node <= 2; ++node) {
      const auto e = io::canopen::DecodeEmergency(f, node);
      if (e && e->error_code == io::canopen::kEmcyHeartbeat) ++heartbeat_emergencies;
    }
  }
  EXPECT_EQ(heartbeat_emergencies, 2);
}

TEST(Cia402Master, TheMasterHeartbeatAndConsumerAreConfiguredAndChecked) {
  Bus bus(MasterOptions(2, true, false));
  BringUp(bus);
  io::InProcessCanNode& listener = bus.network.AddNode();
  int heartbeats = 0;
  for (int k = 0; k < 200; ++k) {
    bus.Cycle();
    io::CanFrame f;
    while (listener.Read(f) == io::CanStatus::kOk) {
      if (f.id == io::canopen::kHeartbeatBase + 127) {
        ASSERT_EQ(f.len, 1);
        EXPECT_EQ(f.data[0], 0x05);  // operational
        ++heartbeats;
      }
    }
  }
  EXPECT_EQ(heartbeats, 4);  // every 50 ms
  auto options = MasterOptions(2, true, false);
  options.drives[1].node = 127;
  EXPECT_THROW(Bus{options}, std::invalid_argument);  // the master's node id
  options = MasterOptions(2, true, false);
  options.master_heartbeat_ms = 400;  // not below the 350 ms consumer time
  EXPECT_THROW(Bus{options}, std::invalid_argument);
}

TEST(Cia402Master, BusOffIsAFault) {
  Bus bus(MasterOptions(1, true, false));
  BringUp(bus);
  bus.network.SetBusOff(true);
  bus.Cycle();
  EXPECT_EQ(bus.master->phase(), Cia402Phase::kFault);
  EXPECT_EQ(bus.master->fault().kind, Cia402FaultKind::kBusOff);
}

TEST(Cia402Master, UnexpectedAndMalformedFramesAreCountedAndSurvived) {
  Bus bus(MasterOptions(1, true, false));
  BringUp(bus);
  io::CanBus& intruder = bus.network.AddNode();
  io::CanFrame unknown;
  unknown.id = 0x7FF;
  unknown.len = 3;
  io::CanFrame short_tpdo;
  short_tpdo.id = 0x181;
  short_tpdo.len = 2;  // the TPDO of node 1 with 2 of its 10 bytes
  io::CanFrame extended;
  extended.id = 0x181;
  extended.extended = true;
  for (const auto& f : {unknown, short_tpdo, extended}) {
    ASSERT_EQ(intruder.Write(f), io::CanStatus::kOk);
  }
  std::vector<io::DriveSetpoint> setpoints{{0.2, 0.0}};
  for (int k = 0; k < 200; ++k)
    bus.Cycle(setpoints);
  EXPECT_EQ(bus.master->counters().unexpected_frames, 2u);
  EXPECT_EQ(bus.master->counters().malformed_frames, 1u);
  EXPECT_EQ(bus.master->phase(), Cia402Phase::kRunning);
  EXPECT_NEAR(bus.drives[0]->joint().q, 0.2, 1e-3);
}

TEST(Cia402Master, ARefusedSdoNamesTheObjectAndTheAbortCode) {
  Bus bus(MasterOptions(1, false, false), /*drive_period=*/2e-3);  // refuses a 1 ms period
  bus.master->RequestEnable(true);
  bus.RunUntil([&] { return bus.master->phase() == Cia402Phase::kFault; }, 500);
  EXPECT_EQ(bus.master->fault().kind, Cia402FaultKind::kSdoAbort);
  EXPECT_EQ(bus.master->fault().address, (io::canopen::SdoAddress{0x60C2, 2}));
  EXPECT_EQ(bus.master->fault().code, io::canopen::kSdoAbortValueRange);
}

TEST(Cia402Master, NoBootUpWithinTheTimeoutIsAFault) {
  Bus bus(MasterOptions(1, false, false));
  bus.drives[0]->SetSilent(true);
  bus.RunUntil([&] { return bus.master->phase() == Cia402Phase::kFault; }, 3000);
  EXPECT_EQ(bus.master->fault().kind, Cia402FaultKind::kBootTimeout);
  EXPECT_GE(bus.clock.NowNs(), 2000 * kMs);
}

TEST(Cia402Master, ADriveThatDisablesItselfIsAFaultAndIsNotReEnabledBehindOurBack) {
  Bus bus(MasterOptions(2, true, false));
  BringUp(bus);
  bus.drives[1]->InjectDisable();  // safe torque off, say
  for (int k = 0; k < 20; ++k)
    bus.Cycle();
  EXPECT_EQ(bus.master->fault().kind, Cia402FaultKind::kDriveDisabled);
  EXPECT_EQ(bus.master->fault().drive, 1);
  EXPECT_EQ(bus.drives[1]->state(), State::kSwitchOnDisabled);
  EXPECT_EQ(bus.drives[0]->state(), State::kSwitchOnDisabled);  // stopped with it
  bus.master->RequestEnable(true);  // only an explicit request enables again
  const int cycles = bus.RunUntil([&] { return bus.master->AllOperationEnabled(); }, 50);
  EXPECT_LT(cycles, 50) << io::cia402::ToString(bus.drives[0]->state()) << ", "
                        << io::cia402::ToString(bus.drives[1]->state()) << ", fault "
                        << io::ToString(bus.master->fault().kind);
}

TEST(Cia402Master, QuickStopRunsUntilTheDriveStandsStill) {
  Bus bus(MasterOptions(1, true, true));
  BringUp(bus);
  // Moving at 1 rad/s, then stopped.
  std::vector<io::DriveSetpoint> setpoints{{0.0, 1.0}};
  for (int k = 0; k < 200; ++k) {
    setpoints[0].position = bus.drives[0]->joint().q + 1e-3;
    bus.Cycle(setpoints);
  }
  ASSERT_GT(bus.drives[0]->joint().qd, 0.5);
  bus.master->RequestEnable(false);
  int quick_stop_cycles = 0;
  for (int k = 0; k < 500 && bus.drives[0]->state() != State::kSwitchOnDisabled; ++k) {
    bus.Cycle();
    if (bus.drives[0]->state() == State::kQuickStopActive) ++quick_stop_cycles;
  }
  EXPECT_EQ(bus.drives[0]->state(), State::kSwitchOnDisabled);
  // Not cut short after a cycle: the drive braked on its own ramp to a standstill first.
  EXPECT_GT(quick_stop_cycles, 5);
  EXPECT_LT(std::abs(bus.drives[0]->joint().qd), 0.01);
}

TEST(Cia402Master, ADriveRebootingWhileConfiguredStartsItsScriptAgain) {
  Bus bus(MasterOptions(2, true, false));
  // Into the configuration, then drive 2 reboots (an NMT reset from elsewhere).
  bus.RunUntil([&] { return bus.master->phase() == Cia402Phase::kConfiguring; }, 100);
  bus.Cycle();
  io::CanBus& other = bus.network.AddNode();
  ASSERT_EQ(other.Write(io::canopen::NmtFrame(io::canopen::NmtCommand::kResetCommunication, 2)),
            io::CanStatus::kOk);
  bus.master->RequestEnable(true);
  ASSERT_LT(bus.RunUntil([&] { return bus.master->AllOperationEnabled(); }, 1000), 1000);
  EXPECT_EQ(bus.drives[1]->mode_of_operation(), 8);
  EXPECT_EQ(bus.master->counters().malformed_frames, 0u);
}

}  // namespace
}  // namespace ace::sim
