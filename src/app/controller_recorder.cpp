#include "ace/app/controller_recorder.hpp"

#include "ace/app/ball_log.hpp"
#include "ace/app/controller_messages.hpp"
#include "ace/app/sim_log.hpp"
#include "ace/msgs/cdr.hpp"
#include "log_channels.hpp"

namespace ace::app {

ControllerRecorder::ControllerRecorder(const std::filesystem::path& path,
                                       const io::McapWriterOptions& options,
                                       const std::string& resolved_yaml,
                                       const std::vector<std::string>& bus_names,
                                       const std::vector<std::string>& gcs_units, bool wall_timing)
    : writer_(path, options),
      bus_names_(bus_names),
      perception_(writer_, wall_timing),
      gcs_units_(gcs_units) {
  robot_channel_ = AddTypedChannel(writer_, "ace::msgs::RobotState", kRobotStateTopic);
  diagnostics_channel_ =
      AddTypedChannel(writer_, "ace::msgs::CanDiagnostics", kCanDiagnosticsTopic);
  for (std::size_t k = 0; k < gcs_units_.size(); ++k)
    gcs_channels_.push_back(AddTypedChannel(writer_, "ace::msgs::GazeState", GcsStateTopic(k)));
  writer_.AddMetadata(kConfigMetadataName, {{"yaml", resolved_yaml}});
}

std::size_t ControllerRecorder::Drain(CanCycle& cycle) {
  std::size_t n = 0;
  RobotSample r;
  while (cycle.robot_samples().TryPop(r)) {
    msgs::EncodeCdr(ToMessage(r), buffer_);
    writer_.Write(robot_channel_, LogTime(r.stamp_ns), LogTime(r.stamp_ns), buffer_);
    ++n;
  }
  static thread_local DiagnosticsSample d;  // 16 kB: not on the stack
  while (cycle.diagnostics().TryPop(d)) {
    msgs::EncodeCdr(ToMessage(d, bus_names_), buffer_);
    writer_.Write(diagnostics_channel_, LogTime(d.stamp_ns), LogTime(d.stamp_ns), buffer_);
    ++n;
  }
  written_ += n;
  return n;
}

void ControllerRecorder::Record(const PerceptionOutput& output) {
  written_ += perception_.Write(output);
}

void ControllerRecorder::Record(const ReceivedDatagram& datagram) {
  // The header's little-endian fields (docs/protocols.md): camera id at 6, exposure at 16.
  const std::uint8_t* b = datagram.bytes.data();
  int id = datagram.size >= 8 ? b[6] | (b[7] << 8) : -1;
  if (id >= 0 && !camera_channels_.count(id) && camera_channels_.size() >= kMaxCameraTopics)
    id = -1;
  auto channel = camera_channels_.find(id);
  if (channel == camera_channels_.end()) {
    const std::string topic = id >= 0 ? CameraMaskTopic(id) : std::string("/camera/other/mask");
    channel = camera_channels_.emplace(id, writer_.AddChannel(0, topic, kCameraMaskEncoding)).first;
  }
  std::int64_t exposure = datagram.arrival_ns;
  if (datagram.size >= 24) {
    std::uint64_t e = 0;
    for (int i = 0; i < 8; ++i)
      e |= static_cast<std::uint64_t>(b[16 + i]) << (8 * i);
    exposure = static_cast<std::int64_t>(e);
  }
  writer_.Write(channel->second, LogTime(datagram.arrival_ns), LogTime(exposure),
                std::as_bytes(std::span(datagram.bytes.data(), datagram.size)));
  ++written_;
}

void ControllerRecorder::Record(const CourtTruth& truth) {
  if (!truth_channel_)
    truth_channel_ = AddTypedChannel(writer_, "ace::msgs::TruthBall", kTruthBallTopic);
  msgs::EncodeCdr(ToTruthBallMessage(truth.stamp_ns, truth.episode, truth.in_flight, truth.ball),
                  buffer_);
  writer_.Write(*truth_channel_, LogTime(truth.stamp_ns), LogTime(truth.stamp_ns), buffer_);
  ++written_;
}

void ControllerRecorder::Record(const GcsCommandSample& sample) {
  msgs::EncodeCdr(ToGazeStateMessage(sample, gcs_units_.at(sample.unit)), buffer_);
  writer_.Write(gcs_channels_.at(sample.unit), LogTime(sample.stamp_ns), LogTime(sample.stamp_ns),
                buffer_);
  ++written_;
}

}  // namespace ace::app
