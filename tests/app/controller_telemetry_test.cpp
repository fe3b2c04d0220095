// Which commands the daemon obeys in which motion state: arming only from rest, disarming only
// what moves, stopping always, and nothing that needs a policy runtime it does not have.
#include "ace/app/controller_telemetry.hpp"

#include <gtest/gtest.h>

namespace ace::app {
namespace {

msgs::Command Make(std::uint8_t kind) {
  msgs::Command c;
  c.kind(kind);
  return c;
}

TEST(DecideCommand, EachCommandIsObeyedOnlyWhereItIsSafe) {
  const Motion all[] = {Motion::kDisarmed, Motion::kArming, Motion::kArmed, Motion::kStopping,
                        Motion::kFault};
  for (const Motion m : all) {
    const CommandDecision arm = DecideCommand(Make(msgs::COMMAND_ARM), m);
    EXPECT_EQ(arm.accepted, m == Motion::kDisarmed || m == Motion::kFault) << ToString(m);
    if (arm.accepted) {
      EXPECT_EQ(arm.command, MotionCommand::kArm);
    } else {
      EXPECT_NE(arm.reason.find(ToString(m)), std::string::npos) << arm.reason;
    }
    const CommandDecision disarm = DecideCommand(Make(msgs::COMMAND_DISARM), m);
    EXPECT_EQ(disarm.accepted, m == Motion::kArmed || m == Motion::kArming) << ToString(m);
    const CommandDecision stop = DecideCommand(Make(msgs::COMMAND_STOP), m);
    EXPECT_TRUE(stop.accepted);
    EXPECT_EQ(stop.command, MotionCommand::kDisarm);
    EXPECT_FALSE(DecideCommand(Make(msgs::COMMAND_SERVE), m).accepted);
    EXPECT_FALSE(DecideCommand(Make(msgs::COMMAND_SELECT_POLICY), m).accepted);
    EXPECT_FALSE(DecideCommand(Make(77), m).accepted);
  }
  EXPECT_NE(DecideCommand(Make(msgs::COMMAND_SERVE), Motion::kArmed).reason.find("issue 9"),
            std::string::npos);
}

}  // namespace
}  // namespace ace::app
