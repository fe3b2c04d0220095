// The daemon's recorder: drains the CAN thread's queues (robot state every cycle, timing and bus
// diagnostics) into an MCAP log, on its own non-real-time thread, and records the perception's
// points and tracked states and the gaze-control units' commands (replay mode: from the replay's
// one thread). The log's chunks are
// closed and flushed as they fill, so a killed daemon leaves a log readable to its last full chunk.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ace/app/can_cycle.hpp"
#include "ace/app/gcs_stage.hpp"
#include "ace/app/perception_stage.hpp"
#include "ace/app/sim_court.hpp"
#include "ace/io/mcap_writer.hpp"

namespace ace::app {

inline constexpr std::string_view kRobotStateTopic = "/robot/state";
inline constexpr std::string_view kCanDiagnosticsTopic = "/diagnostics/can";

class ControllerRecorder {
 public:
  // Opens the log and records the resolved configuration as metadata. Throws
  // std::runtime_error naming the path. `gcs_units`: the names of the units whose commands are
  // recorded (none without a gcs stage). `wall_timing`: /perception/timing too (the daemon;
  // replay mode leaves out what it cannot reproduce).
  ControllerRecorder(const std::filesystem::path& path, const io::McapWriterOptions& options,
                     const std::string& resolved_yaml, const std::vector<std::string>& bus_names,
                     const std::vector<std::string>& gcs_units, bool wall_timing);

  // Writes everything the queues hold now; returns the messages written.
  std::size_t Drain(CanCycle& cycle);
  // /perception/ball_3d (a triangulated frame) and /perception/ball_state (while tracking),
  // logged at the time the frame was finished.
  void Record(const PerceptionOutput& output);
  // /camera/<id>/mask (the id from the datagram's header; /camera/other/mask for a datagram too
  // short for one, or beyond the first kMaxCameraTopics ids), logged at its arrival, published
  // at its exposure time: the input of a replay.
  void Record(const ReceivedDatagram& datagram);
  // /truth/ball (sim mode's court), logged at its time.
  void Record(const CourtTruth& truth);
  // /gcs/<k>/state, logged at the command's time.
  void Record(const GcsCommandSample& sample);
  void Close() { writer_.Close(); }
  std::uint64_t written() const { return written_; }

 private:
  io::McapWriter writer_;
  std::vector<std::string> bus_names_;
  std::uint16_t robot_channel_ = 0;
  std::uint16_t diagnostics_channel_ = 0;
  PerceptionChannels perception_;
  static constexpr std::size_t kMaxCameraTopics = 64;
  std::map<int, std::uint16_t> camera_channels_;  // by id; -1: other
  std::optional<std::uint16_t> truth_channel_;    // once the court's first truth comes
  std::vector<std::string> gcs_units_;
  std::vector<std::uint16_t> gcs_channels_;
  std::vector<std::byte> buffer_;
  std::uint64_t written_ = 0;
};

}  // namespace ace::app
