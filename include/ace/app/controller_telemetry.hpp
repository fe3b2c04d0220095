// The daemon's Fast DDS side, on its own non-real-time thread: the newest robot state (at most
// every daemon.telemetry.period), every diagnostics summary and, with a perception thread, the
// newest tracked ball go out best effort on `ace/robot/state`, `ace/diagnostics/can` and
// `ace/perception/ball_state`; commands come in reliably on `ace/command`, are
// obeyed only where it is safe (DecideCommand), and each gets an answer on
// `ace/command/result`. Nothing here can make the CAN thread wait: it only reads the CAN cycle's
// mailboxes and sets its atomic command.
#pragma once

#include <CanDiagnosticsPubSubTypes.h>
#include <Command.h>
#include <CommandPubSubTypes.h>
#include <RobotStatePubSubTypes.h>
#include <TrackedBallPubSubTypes.h>

#include <cstdint>
#include <string>
#include <vector>

#include "ace/app/can_cycle.hpp"
#include "ace/app/perception_stage.hpp"
#include "ace/io/dds.hpp"

namespace ace::app {

inline constexpr std::string_view kCommandTopic = "/command";
inline constexpr std::string_view kCommandResultTopic = "/command/result";

struct CommandDecision {
  bool accepted = false;
  MotionCommand command = MotionCommand::kNone;
  std::string reason;
};

// Whether `command` may be obeyed with the robot in `motion`, and what it becomes.
CommandDecision DecideCommand(const msgs::Command& command, Motion motion);

class ControllerTelemetry {
 public:
  // Joins the domain and creates the topics; throws std::runtime_error when DDS refuses.
  ControllerTelemetry(int domain, CanCycle& cycle, std::vector<std::string> bus_names);

  // The perception thread's newest frame, published while its track is tracking (before Step).
  void SetBallSource(core::Mailbox<PerceptionOutput>* ball) { ball_source_ = ball; }

  // Publishes what is new (the robot state only if `publish_robot`), answers the commands
  // waiting. Returns the commands handled.
  int Step(bool publish_robot);

  std::uint64_t published() const { return published_; }

 private:
  CanCycle* cycle_;
  std::vector<std::string> bus_names_;
  io::DdsParticipant participant_;
  io::DdsWriter<msgs::RobotStatePubSubType> robot_;
  io::DdsWriter<msgs::CanDiagnosticsPubSubType> diagnostics_;
  io::DdsWriter<msgs::TrackedBallPubSubType> ball_;
  core::Mailbox<PerceptionOutput>* ball_source_ = nullptr;
  io::DdsReader<msgs::CommandPubSubType> commands_;
  io::DdsWriter<msgs::CommandResultPubSubType> results_;
  std::uint64_t published_ = 0;
};

}  // namespace ace::app
