// The CAN thread's cycle in sim mode on the simulated clock, so every run is the same: the
// default robot (8 joints on two CAN FD buses) arms and holds, follows a setpoint segment through
// the drives' dynamics, stops under control within its acceleration and jerk limits and disables
// the drives, refuses impossible setpoints, and handles a drive fault and a bus-off; the running
// cycles do not allocate.
#include "ace/app/can_cycle.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "ace/core/clock.hpp"
#include "ace/core/periodic_timer.hpp"
#include "allocation_counter.hpp"

namespace ace::app {
namespace {

using io::cia402::State;
constexpr std::int64_t kMs = 1'000'000;

struct Sim {
  explicit Sim(std::vector<std::string> overrides = {})
      : config(LoadAceConfig({}, overrides)), cycle(config, clock), timer(clock, kMs, 0) {}

  // Runs n cycles; keeps the robot samples (the recorder's queue would fill otherwise).
  void Run(int n) {
    for (int k = 0; k < n; ++k) {
      last_tick = timer.WaitNext();
      cycle.Run(last_tick);
      RobotSample r;
      while (cycle.robot_samples().TryPop(r))
        samples.push_back(r);
      DiagnosticsSample* d = &diagnostics;
      while (cycle.diagnostics().TryPop(*d))
        ++diagnostics_count;
    }
  }
  template <typename Done>
  bool RunUntil(Done done, int limit) {
    for (int k = 0; k < limit && !done(); ++k)
      Run(1);
    return done();
  }

  AceConfig config;
  core::SimulatedClock clock;
  CanCycle cycle;
  core::PeriodicTimer timer;
  core::PeriodicTick last_tick;
  std::vector<RobotSample> samples;
  DiagnosticsSample diagnostics;
  int diagnostics_count = 0;
};

void Arm(Sim& sim) {
  // Arming is refused until every bus is configured.
  ASSERT_TRUE(sim.RunUntil(
      [&] {
        for (std::size_t b = 0; b < sim.cycle.buses(); ++b) {
          if (sim.cycle.master(b).phase() != io::Cia402Phase::kRunning) return false;
        }
        return true;
      },
      1000));
  sim.cycle.Command(MotionCommand::kArm);
  ASSERT_TRUE(sim.RunUntil([&] { return sim.cycle.motion() == Motion::kArmed; }, 1000))
      << ToString(sim.cycle.motion());
}

TEST(CanCycle, ArmsTheDefaultRobotAndHoldsItWhereItWas) {
  Sim sim;
  ASSERT_EQ(sim.cycle.buses(), 2u);
  ASSERT_EQ(sim.cycle.joints(), 8u);
  sim.samples.reserve(2000);
  Arm(sim);
  const std::uint64_t allocations = test::AllocationCount();
  sim.Run(500);
  if (test::kCountsEveryAllocation) {
    EXPECT_EQ(test::AllocationCount(), allocations) << "the running cycles allocated";
  }
  const RobotSample& last = sim.samples.back();
  for (std::size_t j = 0; j < 8; ++j) {
    EXPECT_EQ(last.drive_state[j], static_cast<std::uint8_t>(State::kOperationEnabled));
    EXPECT_NEAR(last.q[j], sim.config.world.robot.ready[j], 1e-4) << j;
    EXPECT_EQ(last.qd_cmd[j], 0.0);
  }
  EXPECT_EQ(last.motion, Motion::kArmed);
  EXPECT_EQ(sim.cycle.dropped(), 0u);
  // Diagnostics every 100 cycles, with the buses' loads and no missed feedback.
  EXPECT_GE(sim.diagnostics_count, 5);
  EXPECT_EQ(sim.diagnostics.buses, 2);
  EXPECT_NEAR(sim.diagnostics.bus[0].load, 0.565, 0.001);
  EXPECT_EQ(sim.diagnostics.bus[0].master.missed_feedback, 0u);
  EXPECT_EQ(sim.diagnostics.missed_cycles, 0u);
  // On the simulated clock every cycle wakes exactly at its deadline.
  EXPECT_EQ(sim.diagnostics.wake_max_ns, 0);
}

// A segment of `samples` from the next cycle on that holds every joint at `held`'s setpoints,
// written in the mailbox's back slot: change samples, then Publish().
SetpointSegment& HoldingSegment(Sim& sim, const RobotSample& held, int samples) {
  SetpointSegment& s = sim.cycle.setpoints().Back();
  s.start_ns = sim.last_tick.deadline_ns + kMs;
  s.period_ns = kMs;
  s.samples = samples;
  for (std::size_t i = 0; i < static_cast<std::size_t>(samples); ++i) {
    for (std::size_t j = 0; j < kMaxJoints; ++j) {
      s.q[i][j] = held.q_cmd[j];
      s.qd[i][j] = 0.0;
    }
  }
  return s;
}

// A smooth move of the elbow (joint 4) by 0.3 rad in 0.4 s (a cosine blend), the other joints
// held where they are; samples [from, from + samples) of it as one segment.
void WriteMove(CanCycle& cycle, std::int64_t start_ns, const RobotSample& held, int from,
               int samples) {
  SetpointSegment& s = cycle.setpoints().Back();
  s.start_ns = start_ns + from * kMs;
  s.period_ns = kMs;
  s.samples = samples;
  for (int i = 0; i < samples; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double t = (from + i) * 1e-3;
    const double phase = std::min(t / 0.4, 1.0) * M_PI;
    for (std::size_t j = 0; j < kMaxJoints; ++j) {
      s.q[k][j] = held.q_cmd[j];
      s.qd[k][j] = 0.0;
    }
    s.q[k][4] = held.q_cmd[4] + 0.15 * (1 - std::cos(phase));
    s.qd[k][4] = t < 0.4 ? 0.15 * M_PI / 0.4 * std::sin(phase) : 0.0;
  }
  cycle.setpoints().Publish();
}

TEST(CanCycle, FollowsSegmentsAndBrakesWhenTheyRunOut) {
  Sim sim;
  Arm(sim);
  const RobotSample held = sim.samples.back();
  const double q0 = held.q_cmd[4];
  const std::int64_t start = sim.last_tick.deadline_ns + kMs;
  for (int from = 0; from < 200; from += 32) {
    WriteMove(sim.cycle, start, held, from, 32);
    sim.Run(32);
  }
  EXPECT_EQ(sim.diagnostics.rejected_setpoints, 0u);
  // 224 ms into a 400 ms move, moving at about 1 rad/s, the segments stop coming: the joint
  // brakes within its limits and comes to rest.
  const double v_at_end = sim.samples.back().qd_cmd[4];
  EXPECT_GT(v_at_end, 0.5);
  const std::size_t braking_from = sim.samples.size();
  sim.Run(300);
  const robot::JointLimit& limits = sim.config.joint_limits.joints[4];
  double max_a = 0.0;
  double max_j = 0.0;
  for (std::size_t k = braking_from + 1; k + 1 < sim.samples.size(); ++k) {
    const double a0 = (sim.samples[k].qd_cmd[4] - sim.samples[k - 1].qd_cmd[4]) / 1e-3;
    const double a1 = (sim.samples[k + 1].qd_cmd[4] - sim.samples[k].qd_cmd[4]) / 1e-3;
    max_a = std::max(max_a, std::abs(a1));
    if (sim.samples[k + 1].qd_cmd[4] != 0.0) max_j = std::max(max_j, std::abs(a1 - a0) / 1e-3);
  }
  // The velocity differences are the brake's mean accelerations: within the limits up to the
  // trapezoid's averaging.
  EXPECT_LE(max_a, limits.acceleration * 1.001);
  EXPECT_LE(max_j, limits.jerk * 1.001);
  EXPECT_EQ(sim.samples.back().qd_cmd[4], 0.0);
  EXPECT_EQ(sim.samples.back().motion, Motion::kArmed);  // stopped, still armed, holding
  // The joint followed through the dynamics: it is near the stopping point.
  EXPECT_NEAR(sim.samples.back().q[4], sim.samples.back().q_cmd[4], 1e-3);
  EXPECT_GT(sim.samples.back().q[4], q0 + 0.15);
}

TEST(CanCycle, RefusesASetpointBeyondTheLimitsAndBrakes) {
  Sim sim;
  Arm(sim);
  const RobotSample held = sim.samples.back();
  SetpointSegment& s = HoldingSegment(sim, held, 10);
  s.q[5][2] = 99.0;  // far outside shoulder_pan's range
  sim.cycle.setpoints().Publish();
  sim.Run(150);
  EXPECT_EQ(sim.diagnostics.rejected_setpoints, 1u);
  for (std::size_t j = 0; j < 8; ++j)
    EXPECT_LT(std::abs(sim.samples.back().q_cmd[j]), 10.0);
  EXPECT_EQ(sim.cycle.motion(), Motion::kArmed);
}

TEST(CanCycle, StopBrakesThenDisablesEveryDriveAndReportsShutdownDone) {
  Sim sim;
  Arm(sim);
  sim.cycle.Command(MotionCommand::kStop);
  ASSERT_TRUE(sim.RunUntil([&] { return sim.cycle.shutdown_done(); }, 200));
  EXPECT_EQ(sim.cycle.motion(), Motion::kDisarmed);
  for (std::size_t j = 0; j < 8; ++j) {
    EXPECT_EQ(sim.cycle.simulated_drive(j)->state(), State::kSwitchOnDisabled) << j;
  }
  // Once stopping for shutdown, arming is refused.
  sim.cycle.Command(MotionCommand::kArm);
  sim.Run(100);
  EXPECT_EQ(sim.cycle.motion(), Motion::kDisarmed);
  EXPECT_EQ(sim.diagnostics.rejected_commands, 1u);
}

TEST(CanCycle, ADriveFaultStopsEveryJointAndArmingResetsIt) {
  Sim sim;
  Arm(sim);
  sim.cycle.simulated_drive(6)->InjectFault(0x4310);  // CiA 402: drive temperature
  sim.Run(50);
  EXPECT_EQ(sim.cycle.motion(), Motion::kFault);
  for (std::size_t j = 0; j < 8; ++j) {
    if (j == 6) continue;
    EXPECT_EQ(sim.cycle.simulated_drive(j)->state(), State::kSwitchOnDisabled) << j;
  }
  EXPECT_EQ(sim.cycle.simulated_drive(6)->state(), State::kFault);
  Arm(sim);  // a drive-level fault is reset by arming again
  EXPECT_EQ(sim.cycle.simulated_drive(6)->state(), State::kOperationEnabled);
}

TEST(CanCycle, BusOffIsAFaultThatArmingCannotClear) {
  Sim sim;
  Arm(sim);
  sim.cycle.sim_network(1)->SetBusOff(true);
  sim.Run(150);  // to the next diagnostics after the faults
  EXPECT_EQ(sim.cycle.motion(), Motion::kFault);
  EXPECT_EQ(sim.diagnostics.bus[1].phase, io::Cia402Phase::kFault);
  EXPECT_EQ(sim.diagnostics.bus[1].fault.kind, io::Cia402FaultKind::kBusOff);
  // The healthy bus's joints braked and were disabled.
  for (std::size_t j = 0; j < 8; ++j) {
    if (sim.cycle.bus_of_joint(j) == 0) {
      EXPECT_EQ(sim.cycle.simulated_drive(j)->state(), State::kSwitchOnDisabled) << j;
    }
  }
  sim.cycle.Command(MotionCommand::kArm);
  sim.Run(150);
  EXPECT_EQ(sim.cycle.motion(), Motion::kFault);
  EXPECT_EQ(sim.diagnostics.rejected_commands, 1u);
}

// The emergency-stop input on can0, its safety controller simulated: a stop frame brakes the
// armed robot under control and disables the drives; arming is refused while it says stop and
// obeyed once it permits again; its silence (a broken wire) is a stop too.
TEST(CanCycle, TheEmergencyStopInputStopsUnderControlAndBlocksArming) {
  Sim sim({"daemon.estop.bus=can0"});
  sim::SimulatedSafetyController* safety = sim.cycle.simulated_safety();
  ASSERT_NE(safety, nullptr);
  EXPECT_FALSE(sim.cycle.estop_permitted());  // until its first permit
  Arm(sim);
  EXPECT_TRUE(sim.cycle.estop_permitted());

  safety->PressStop(true);
  ASSERT_TRUE(sim.RunUntil([&] { return sim.cycle.motion() == Motion::kStopping; }, 5));
  ASSERT_TRUE(sim.RunUntil([&] { return sim.cycle.motion() == Motion::kDisarmed; }, 3000));
  for (int j = 0; j < 8; ++j)
    EXPECT_EQ(sim.samples.back().drive_state[static_cast<std::size_t>(j)], 1) << "joint " << j;
  sim.cycle.Command(MotionCommand::kArm);
  sim.Run(50);
  EXPECT_EQ(sim.cycle.motion(), Motion::kDisarmed) << "armed while the stop is pressed";

  safety->PressStop(false);
  sim.Run(5);
  Arm(sim);
  safety->SetSilent(true);
  // No permit for the 50 ms timeout: a stop, as for the button.
  ASSERT_TRUE(sim.RunUntil([&] { return sim.cycle.motion() == Motion::kStopping; }, 60));
  ASSERT_TRUE(sim.RunUntil([&] { return sim.cycle.motion() == Motion::kDisarmed; }, 3000));
  sim.Run(200);
  EXPECT_TRUE(sim.diagnostics.estop_configured);
  EXPECT_FALSE(sim.diagnostics.estop_permitted);
  EXPECT_EQ(sim.diagnostics.estop_stops, 2u);
}

// Releasing an emergency stop never starts the robot by itself: arm_on_start with the stop
// pressed when the buses come up is dropped, and stays dropped after the release.
TEST(CanCycle, ArmOnStartIsDroppedWhileTheEmergencyStopIsPressed) {
  Sim sim({"daemon.estop.bus=can0", "daemon.arm_on_start=true"});
  sim.cycle.simulated_safety()->PressStop(true);
  sim.Run(1500);  // the buses configured long since
  ASSERT_EQ(sim.cycle.master(0).phase(), io::Cia402Phase::kRunning);
  EXPECT_EQ(sim.cycle.motion(), Motion::kDisarmed);
  sim.cycle.simulated_safety()->PressStop(false);
  sim.Run(500);
  EXPECT_TRUE(sim.cycle.estop_permitted());
  EXPECT_EQ(sim.cycle.motion(), Motion::kDisarmed);
  Arm(sim);  // a command does
}

TEST(CanCycle, ArmingIsRefusedUntilEveryBusIsConfigured) {
  Sim sim;
  sim.cycle.Command(MotionCommand::kArm);
  sim.Run(150);
  EXPECT_EQ(sim.cycle.motion(), Motion::kDisarmed);
  EXPECT_EQ(sim.diagnostics.rejected_commands, 1u);
  Arm(sim);  // once configured it is obeyed
}

TEST(CanCycle, ArmOnStartWaitsForTheBuses) {
  Sim sim({"daemon.arm_on_start=true"});
  EXPECT_TRUE(sim.RunUntil([&] { return sim.cycle.motion() == Motion::kArmed; }, 1000));
  sim.Run(100);
  EXPECT_EQ(sim.diagnostics.rejected_commands, 0u);
}

TEST(CanCycle, ADriveThatCannotBeResetEndsArmingInAFaultAfterASecond) {
  Sim sim;
  Arm(sim);
  sim.cycle.simulated_drive(3)->InjectPersistentFault(0x5114);
  sim.Run(50);
  ASSERT_EQ(sim.cycle.motion(), Motion::kFault);
  sim.cycle.Command(MotionCommand::kArm);
  sim.Run(200);
  EXPECT_EQ(sim.cycle.motion(), Motion::kArming);
  sim.Run(1000);
  EXPECT_EQ(sim.cycle.motion(), Motion::kFault);
  sim.Run(100);
  EXPECT_EQ(sim.diagnostics.arming_timeouts, 1u);
  for (std::size_t j = 0; j < 8; ++j) {
    if (j == 3) continue;
    EXPECT_EQ(sim.cycle.simulated_drive(j)->state(), State::kSwitchOnDisabled) << j;
  }
}

TEST(CanCycle, ASetpointNoVelocityCouldReachIsRefused) {
  Sim sim;
  Arm(sim);
  const RobotSample held = sim.samples.back();
  SetpointSegment& s = HoldingSegment(sim, held, 10);
  // 0.1 rad in one millisecond: within the elbow's range, but 100 rad/s.
  s.q[3][4] += 0.1;
  sim.cycle.setpoints().Publish();
  sim.Run(150);
  EXPECT_EQ(sim.diagnostics.rejected_setpoints, 1u);
  EXPECT_NEAR(sim.samples.back().q_cmd[4], held.q_cmd[4], 1e-9);
}

}  // namespace
}  // namespace ace::app
