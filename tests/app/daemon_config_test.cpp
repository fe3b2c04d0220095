// The daemon section: the defaults (8 joints on two CAN FD buses, within the load limit), and
// the errors a user can make in it, each naming the key and what was expected.
#include "ace/app/daemon_config.hpp"

#include <functional>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "ace/app/config.hpp"

namespace ace::app {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

std::string ErrorOf(const std::vector<std::string>& overrides) {
  try {
    LoadAceConfig({}, overrides);
  } catch (const core::ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(DaemonConfig, TheDefaultPutsEightJointsOnTwoFdBusesWithinTheLoadLimit) {
  const DaemonConfig c = LoadAceConfig({}, {}).daemon;
  EXPECT_EQ(c.mode, DaemonMode::kSim);
  ASSERT_EQ(c.buses.size(), 2u);
  ASSERT_EQ(c.drives.size(), 8u);
  EXPECT_EQ(c.drives[0].joint, "rail_y");
  EXPECT_EQ(c.can_thread.priority, 80);
  for (std::size_t b = 0; b < 2; ++b) {
    const io::Cia402MasterOptions o = MasterOptions(c, b);
    EXPECT_EQ(o.drives.size(), 4u);
    EXPECT_EQ(o.cycle_ns, 1'000'000);
    EXPECT_LT(io::Cia402CycleLoad(o), 0.7);
  }
}

TEST(DaemonConfig, AnOverloadedBusIsRefusedWithItsLoad) {
  // All eight drives on can0: 8 x 128 us + SYNC of every 1 ms.
  std::vector<std::string> overrides;
  for (const char* joint : {"elbow", "wrist_1", "wrist_2", "wrist_3"}) {
    overrides.push_back(std::string("daemon.can.drives.") + joint + ".bus=can0");
  }
  int node = 11;
  for (const char* joint : {"elbow", "wrist_1", "wrist_2", "wrist_3"}) {
    overrides.push_back(std::string("daemon.can.drives.") + joint +
                        ".node=" + std::to_string(node++));
  }
  EXPECT_THAT(ErrorOf(overrides),
              AllOf(HasSubstr("daemon.can.buses.can0"), HasSubstr("8 drives need 108 %"),
                    HasSubstr("at most 70 %")));
}

TEST(DaemonConfig, MistakesNameTheKey) {
  EXPECT_THAT(ErrorOf({"daemon.can.drives.elbow.bus=can7"}),
              AllOf(HasSubstr("daemon.can.drives.elbow.bus"), HasSubstr("can7")));
  EXPECT_THAT(ErrorOf({"daemon.can.drives.elbow.node=1", "daemon.can.drives.elbow.bus=can0"}),
              AllOf(HasSubstr("daemon.can.drives.elbow.node"), HasSubstr("rail_y")));
  EXPECT_THAT(ErrorOf({"daemon.can.cycle=0.0015"}), HasSubstr("whole number of milliseconds"));
  EXPECT_THAT(ErrorOf({"daemon.can.cycle=0.002"}),
              AllOf(HasSubstr("daemon.can.cycle"), HasSubstr("command_period")));
  EXPECT_THAT(ErrorOf({"daemon.can.drives.elbow.node=127"}),
              AllOf(HasSubstr("daemon.can.drives.elbow.node"), HasSubstr("master")));
  EXPECT_THAT(ErrorOf({"daemon.can.master_heartbeat_ms=400"}),
              AllOf(HasSubstr("daemon.can.master_heartbeat_ms"), HasSubstr("heartbeat_timeout")));
  EXPECT_THAT(ErrorOf({"daemon.perception.address=localhost"}),
              AllOf(HasSubstr("daemon.perception.address"), HasSubstr("IPv4")));
  EXPECT_THAT(ErrorOf({"daemon.estop.bus=can7"}),
              AllOf(HasSubstr("daemon.estop.bus"), HasSubstr("can0")));
  EXPECT_THAT(ErrorOf({"daemon.estop.bus=can0", "daemon.estop.id=385"}),  // 0x181: a TPDO
              AllOf(HasSubstr("daemon.estop.id"), HasSubstr("CANopen"), HasSubstr("node 1")));
  EXPECT_THAT(ErrorOf({"daemon.threads.can.priority=120"}),
              AllOf(HasSubstr("daemon.threads.can.priority"), HasSubstr("[0, 99]")));
  EXPECT_THAT(ErrorOf({"daemon.threads.can.cpus=[-1]"}), HasSubstr("daemon.threads.can.cpus"));
  EXPECT_THAT(ErrorOf({"daemon.can.heartbeat_timeout=0.05"}), HasSubstr("heartbeat_ms"));
  EXPECT_THAT(ErrorOf({"daemon.supervisor.stale_after=0.01"}), HasSubstr("period"));
  EXPECT_THAT(ErrorOf({"daemon.gcs.ports=[5000,5001]"}),
              AllOf(HasSubstr("daemon.gcs.ports"), HasSubstr("one port per unit of gcs.units (3)"),
                    HasSubstr("got 2")));
  EXPECT_THAT(ErrorOf({"daemon.gcs.ports=[0,1,2]"}), HasSubstr("daemon.gcs.ports"));
  EXPECT_THAT(ErrorOf({"daemon.court.enabled=true"}),
              AllOf(HasSubstr("daemon.court.enabled"), HasSubstr("daemon.perception.ports")));
  EXPECT_THAT(ErrorOf({"daemon.court.enabled=true", "daemon.perception.ports=[0]",
                       "daemon.mode=live"}),
              AllOf(HasSubstr("daemon.court.enabled"), HasSubstr("sim mode"), HasSubstr("live")));
  EXPECT_THAT(ErrorOf({"daemon.gcs.address=gcs-box"}),
              AllOf(HasSubstr("daemon.gcs.address"), HasSubstr("IPv4")));
}

}  // namespace
}  // namespace ace::app
