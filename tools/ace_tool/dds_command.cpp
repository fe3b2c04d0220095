#include "dds_command.hpp"

#include <CanDiagnosticsPubSubTypes.h>
#include <CommandPubSubTypes.h>
#include <RobotStatePubSubTypes.h>
#include <TrackedBallPubSubTypes.h>
#include <unistd.h>

#include <chrono>
#include <map>
#include <ostream>
#include <thread>

#include <nlohmann/json.hpp>

#include "ace/app/controller_recorder.hpp"
#include "ace/app/controller_telemetry.hpp"
#include "ace/io/dds.hpp"
#include "ace/msgs/cdr.hpp"
#include "message_json.hpp"

namespace ace::tool {
namespace {

using Clock = std::chrono::steady_clock;

// The sample as JSON, through its CDR encoding and the log's decoder (one JSON form for both).
template <class Message>
nlohmann::json Json(const Message& m, std::string_view type) {
  std::vector<std::byte> bytes;
  msgs::EncodeCdr(m, bytes);
  return DecodeMessageJson(type, bytes).value_or(nlohmann::json());
}

template <class PubSubType>
int Echo(io::DdsParticipant& participant, const std::string& topic, std::string_view type,
         io::DdsQos qos, int count, double timeout_s, std::ostream& out, std::ostream& log) {
  io::DdsReader<PubSubType> reader(participant, io::DdsTopicName(topic), qos);
  typename PubSubType::type sample;
  int printed = 0;
  bool announced = false;
  const auto timeout = std::chrono::duration<double>(timeout_s);
  auto last_sample = Clock::now();
  while ((count == 0 || printed < count) && Clock::now() - last_sample < timeout) {
    // Best-effort writers keep no history for late joiners: say when one is there, so that a
    // script can start its publisher then.
    if (!announced && reader.matched() > 0) {
      log << "dds echo: " << topic << ": matched " << reader.matched() << " writer(s)\n";
      log.flush();
      announced = true;
    }
    if (!reader.WaitForSample(0.05)) continue;
    while (reader.Take(sample) && (count == 0 || printed < count)) {
      out << nlohmann::json{{"topic", topic}, {"message", Json(sample, type)}}.dump() << '\n';
      out.flush();
      ++printed;
    }
    last_sample = Clock::now();
  }
  return printed > 0 ? 0 : 1;
}

}  // namespace

int RunDdsEcho(int domain, const std::string& topic, int count, double timeout_s, std::ostream& out,
               std::ostream& log) {
  io::DdsParticipant participant(domain, "ace-tool");
  if (topic == app::kRobotStateTopic) {
    return Echo<msgs::RobotStatePubSubType>(participant, topic, "ace::msgs::RobotState",
                                            io::DdsQos::kTelemetry, count, timeout_s, out, log);
  }
  if (topic == app::kCanDiagnosticsTopic) {
    return Echo<msgs::CanDiagnosticsPubSubType>(participant, topic, "ace::msgs::CanDiagnostics",
                                                io::DdsQos::kTelemetry, count, timeout_s, out, log);
  }
  if (topic == app::kPerceptionStateTopic) {
    return Echo<msgs::TrackedBallPubSubType>(participant, topic, "ace::msgs::TrackedBall",
                                             io::DdsQos::kTelemetry, count, timeout_s, out, log);
  }
  if (topic == app::kCommandResultTopic) {
    return Echo<msgs::CommandResultPubSubType>(participant, topic, "ace::msgs::CommandResult",
                                               io::DdsQos::kCommand, count, timeout_s, out, log);
  }
  out << nlohmann::json{{"error", "unknown topic " + topic +
                                      ": expected /robot/state, /diagnostics/can, "
                                      "/perception/ball_state or /command/result"}}
             .dump()
      << '\n';
  return 2;
}

int RunDdsSendCommand(int domain, const std::string& kind, const std::string& policy,
                      double timeout_s, std::ostream& out) {
  static const std::map<std::string, std::uint8_t> kinds = {
      {"arm", msgs::COMMAND_ARM},
      {"disarm", msgs::COMMAND_DISARM},
      {"stop", msgs::COMMAND_STOP},
      {"select-policy", msgs::COMMAND_SELECT_POLICY},
      {"serve", msgs::COMMAND_SERVE}};
  const auto found = kinds.find(kind);
  if (found == kinds.end()) {
    out << nlohmann::json{{"error", "unknown command " + kind +
                                        ": expected arm, disarm, stop, select-policy or serve"}}
               .dump()
        << '\n';
    return 2;
  }
  io::DdsParticipant participant(domain, "ace-tool");
  io::DdsWriter<msgs::CommandPubSubType> writer(participant, io::DdsTopicName(app::kCommandTopic),
                                                io::DdsQos::kCommand);
  io::DdsReader<msgs::CommandResultPubSubType> results(
      participant, io::DdsTopicName(app::kCommandResultTopic), io::DdsQos::kCommand);
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  // A reliable writer delivers to the readers it has matched: wait for the daemon to be there.
  while (writer.matched() == 0 && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (writer.matched() == 0) {
    out << nlohmann::json{{"error", "no ace-controller in DDS domain " + std::to_string(domain)}}
               .dump()
        << '\n';
    return 1;
  }
  // The sequence number only has to tell this sender's commands apart.
  const auto sequence = static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
          .count());
  msgs::Command command;
  command.id(sequence);
  command.kind(found->second);
  command.policy(policy);
  char host[64] = {};
  gethostname(host, sizeof(host) - 1);
  command.sender(std::string("ace-tool@") + host);
  writer.Write(command);
  msgs::CommandResult result;
  while (Clock::now() < deadline) {
    const double left = std::chrono::duration<double>(deadline - Clock::now()).count();
    if (!results.WaitForSample(left)) break;
    while (results.Take(result)) {
      if (result.id() != sequence) continue;  // another sender's
      out << Json(result, "ace::msgs::CommandResult").dump() << '\n';
      return result.accepted() ? 0 : 1;
    }
  }
  out << nlohmann::json{{"error", "no answer within " + std::to_string(timeout_s) + " s"}}.dump()
      << '\n';
  return 1;
}

}  // namespace ace::tool
