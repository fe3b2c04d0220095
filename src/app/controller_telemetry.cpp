#include "ace/app/controller_telemetry.hpp"

#include <cstdio>

#include "ace/app/controller_messages.hpp"
#include "ace/app/controller_recorder.hpp"

namespace ace::app {

CommandDecision DecideCommand(const msgs::Command& command, Motion motion) {
  CommandDecision d;
  const std::string now = std::string(" (now ") + ToString(motion) + ")";
  switch (command.kind()) {
    case msgs::COMMAND_ARM:
      if (motion == Motion::kDisarmed || motion == Motion::kFault) {
        d = {true, MotionCommand::kArm, "arming"};
      } else {
        d.reason = "arm: only when disarmed or after a drive fault" + now;
      }
      break;
    case msgs::COMMAND_DISARM:
      if (motion == Motion::kArmed || motion == Motion::kArming) {
        d = {true, MotionCommand::kDisarm, "controlled stop, then the drives disabled"};
      } else {
        d.reason = "disarm: only when arming or armed" + now;
      }
      break;
    case msgs::COMMAND_STOP:
      // Stopping is always safe; when nothing moves it changes nothing.
      d = {true, MotionCommand::kDisarm, "controlled stop, then the drives disabled"};
      break;
    case msgs::COMMAND_SELECT_POLICY:
    case msgs::COMMAND_SERVE:
      d.reason = "no policy runtime yet (issue 9): nothing to select or serve with";
      break;
    default:
      d.reason = "unknown command kind " + std::to_string(command.kind());
      break;
  }
  return d;
}

ControllerTelemetry::ControllerTelemetry(int domain, CanCycle& cycle,
                                         std::vector<std::string> bus_names)
    : cycle_(&cycle),
      bus_names_(std::move(bus_names)),
      participant_(domain, "ace-controller"),
      robot_(participant_, io::DdsTopicName(kRobotStateTopic), io::DdsQos::kTelemetry),
      diagnostics_(participant_, io::DdsTopicName(kCanDiagnosticsTopic), io::DdsQos::kTelemetry),
      ball_(participant_, io::DdsTopicName(kPerceptionStateTopic), io::DdsQos::kTelemetry),
      commands_(participant_, io::DdsTopicName(kCommandTopic), io::DdsQos::kCommand),
      results_(participant_, io::DdsTopicName(kCommandResultTopic), io::DdsQos::kCommand) {}

int ControllerTelemetry::Step(bool publish_robot) {
  if (publish_robot && cycle_->latest_robot_sample().Take()) {
    if (robot_.Write(ToMessage(cycle_->latest_robot_sample().Front()))) ++published_;
  }
  if (cycle_->latest_diagnostics().Take()) {
    if (diagnostics_.Write(ToMessage(cycle_->latest_diagnostics().Front(), bus_names_))) {
      ++published_;
    }
  }
  if (ball_source_ != nullptr && ball_source_->Take() && ball_source_->Front().tracking) {
    if (ball_.Write(ToTrackedBallMessage(ball_source_->Front()))) ++published_;
  }
  int handled = 0;
  msgs::Command command;
  while (commands_.Take(command)) {
    const Motion motion = cycle_->motion();
    const CommandDecision decision = DecideCommand(command, motion);
    if (decision.accepted) cycle_->Command(decision.command);
    msgs::CommandResult result;
    result.id(command.id());
    result.kind(command.kind());
    result.accepted(decision.accepted);
    result.reason(decision.reason);
    result.motion(static_cast<std::uint8_t>(motion));
    results_.Write(result);
    std::fprintf(stderr, "ace-controller: command %u from %s: %s%s\n",
                 static_cast<unsigned>(command.kind()), command.sender().c_str(),
                 decision.accepted ? "accepted: " : "refused: ", decision.reason.c_str());
    ++handled;
  }
  return handled;
}

}  // namespace ace::app
