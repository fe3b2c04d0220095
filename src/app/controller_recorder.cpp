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
                                       const std::vector<std::string>& gcs_units)
    : writer_(path, options), bus_names_(bus_names), perception_(writer_), gcs_units_(gcs_units) {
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

void ControllerRecorder::Record(const GcsCommandSample& sample) {
  msgs::EncodeCdr(ToGazeStateMessage(sample, gcs_units_.at(sample.unit)), buffer_);
  writer_.Write(gcs_channels_.at(sample.unit), LogTime(sample.stamp_ns), LogTime(sample.stamp_ns),
                buffer_);
  ++written_;
}

}  // namespace ace::app
