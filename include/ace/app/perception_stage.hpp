// The perception pipeline as one stage fed in arrival order: the cameras' mask datagrams go
// through frame assembly (by trigger, with the deadline) and the ball pipeline (blobs, choice,
// triangulation, tracker); spin measurements go to the tracker. Each frame it finishes is handed
// to the sink as a PerceptionOutput. The same stage runs in `ace-tool replay perception` and in
// the controller's replay mode, so both give the same points and states for the same log.
#pragma once

#include <TrackedBall.h>
#include <TriangulatedBall.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <set>
#include <span>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "ace/app/config.hpp"
#include "ace/io/mcap_reader.hpp"
#include "ace/io/mcap_writer.hpp"
#include "ace/perception/ball_pipeline.hpp"
#include "ace/perception/camera_model.hpp"
#include "ace/perception/frame_assembler.hpp"
#include "ace/perception/mask_packet.hpp"
#include "ace/perception/mask_receiver.hpp"

namespace ace::app {

inline constexpr std::string_view kPerceptionPointTopic = "/perception/ball_3d";
inline constexpr std::string_view kPerceptionStateTopic = "/perception/ball_state";
// The pipeline's wall time per frame: what a replay does not reproduce, so replay mode leaves it
// out.
inline constexpr std::string_view kPerceptionTimingTopic = "/perception/timing";

// One recorded perception input.
struct PerceptionInput {
  std::uint64_t log_time = 0;  // arrival
  enum class Kind { kDatagram, kSpin } kind = Kind::kDatagram;
  std::vector<std::uint8_t> bytes;              // a datagram
  Eigen::Vector3d w = Eigen::Vector3d::Zero();  // a spin measurement [rad/s]
};

struct PerceptionInputs {
  std::vector<PerceptionInput> inputs;  // by log time; equal times keep the file's order
  std::uint64_t datagrams = 0;
  std::uint64_t dropped_datagrams = 0;  // of the cameras left out
  std::uint64_t spin_measurements = 0;
};

// Reads a log's mask datagrams (/camera/<id>/mask) and spin measurements (/sensors/spin),
// leaving out the datagrams of the cameras in `dropped` (ids). Every other message goes to
// `other`, if given. Throws std::runtime_error naming a file that cannot be read or has no masks.
PerceptionInputs ReadPerceptionInputs(
    const std::filesystem::path& in, const std::set<int>& dropped = {},
    const std::function<void(const io::McapMessage&)>& other = {});

// One datagram as it arrived, for the recorder (a value: it crosses threads through a bounded
// queue). Datagrams up to the standard MTU's payload fit; a larger one (jumbo frames) is not
// recorded, and counted as a recorder drop.
struct ReceivedDatagram {
  std::int64_t arrival_ns = 0;
  std::uint16_t size = 0;
  std::array<std::uint8_t, perception::kDefaultMaskDatagramBytes> bytes{};
};

// What one finished frame gave: a value (no pointers, nothing allocated), so that it can cross
// from the perception thread to the recorder and telemetry through bounded queues.
struct PerceptionOutput {
  std::uint64_t trigger_index = 0;
  std::int64_t exposure_ns = 0;  // the frame's exposure time (its first complete mask's)
  std::int64_t now_ns = 0;       // when it was finished: the arrival that completed it, or its
                                 // deadline
  perception::BallFrameResult result;
  bool tracking = false;          // the track's state follows
  perception::TrackedBall state;  // at the frame's exposure
  std::uint32_t track_length = 0;
  std::int64_t processing_ns = 0;  // wall time of the pipeline on this frame
};

// The messages of `/perception/ball_3d` (only for a triangulated frame) and
// `/perception/ball_state` (only while tracking).
msgs::TriangulatedBall ToTriangulatedBallMessage(const PerceptionOutput& output);
msgs::TrackedBall ToTrackedBallMessage(const PerceptionOutput& output);

// Those two channels of an MCAP log, and with `wall_timing` /perception/timing.
class PerceptionChannels {
 public:
  PerceptionChannels(io::McapWriter& writer, bool wall_timing);
  // Writes the frame's point and state (what it has of them) and its timing, logged at the time
  // the frame was finished, published at its exposure. Returns the messages written.
  std::size_t Write(const PerceptionOutput& output);

 private:
  io::McapWriter* writer_;
  std::uint16_t point_ = 0;
  std::uint16_t state_ = 0;
  std::optional<std::uint16_t> timing_;
  std::vector<std::byte> buffer_;
};

class PerceptionStage {
 public:
  using Sink = std::function<void(const PerceptionOutput&)>;

  // The rig is `config.perception.calibration`. Throws std::runtime_error naming a calibration
  // file that cannot be read.
  PerceptionStage(const AceConfig& config, Sink sink);

  // One input, arriving at `now_ns`: first the frames whose deadline passed before it, then the
  // input itself (a datagram may complete a frame).
  void Push(std::span<const std::uint8_t> datagram, std::int64_t now_ns);
  void SetSpin(const Eigen::Vector3d& w, std::int64_t now_ns);
  // Everything the receiver's sockets hold, arriving at `now_ns`, and the frames it finishes.
  // Each datagram is shown to the tap first, if one is set.
  void Receive(perception::MaskReceiver& receiver, std::int64_t now_ns);
  void SetDatagramTap(perception::DatagramTap tap) { tap_ = std::move(tap); }
  // Finishes every frame whose deadline is at or before `now_ns`.
  void Drain(std::int64_t now_ns);
  // Finishes the frames still waiting: their deadlines, all passed by the last arrival's.
  void Flush(std::int64_t last_arrival_ns) { Drain(last_arrival_ns + deadline_ns_); }

  const perception::FrameAssemblerCounts& assembly() const { return assembler_.counts(); }
  const perception::BallPipelineCounts& pipeline() const { return pipeline_.counts(); }
  const std::uint64_t* track_updates() const { return track_updates_; }
  // The track as the last finished frame left it (the sink may snapshot it for the gcs thread).
  const perception::BallTracker& tracker() const { return pipeline_.tracker(); }

 private:
  PerceptionStage(const AceConfig& config, const std::vector<perception::CameraCalibration>& rig,
                  Sink sink);
  void Process(const perception::AssembledFrame& frame, std::int64_t now_ns);

  std::int64_t deadline_ns_;
  perception::FrameAssembler assembler_;
  perception::BallPipeline pipeline_;
  Sink sink_;
  perception::DatagramTap tap_;
  std::uint64_t track_updates_[perception::kTrackUpdateCount] = {};
};

}  // namespace ace::app
