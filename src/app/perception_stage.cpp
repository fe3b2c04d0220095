#include "ace/app/perception_stage.hpp"

#include <FrameTiming.h>

#include <SpinMeasurement.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "ace/app/ball_log.hpp"
#include "ace/app/sim_log.hpp"
#include "ace/msgs/cdr.hpp"
#include "log_channels.hpp"

namespace ace::app {
namespace {

perception::FrameAssemblerSettings AssemblySettings(
    const std::vector<perception::CameraCalibration>& rig, std::int64_t deadline_ns) {
  perception::FrameAssemblerSettings s;
  for (const perception::CameraCalibration& c : rig)
    s.camera_ids.push_back(static_cast<std::uint16_t>(c.id));
  s.deadline_ns = deadline_ns;
  return s;
}

std::vector<perception::CameraModel> Models(const std::vector<perception::CameraCalibration>& rig) {
  std::vector<perception::CameraModel> models;
  for (const perception::CameraCalibration& c : rig)
    models.emplace_back(c);
  return models;
}

perception::BallPipelineSettings PipelineSettings(const AceConfig& config) {
  perception::BallPipelineSettings s = config.perception.pipeline;
  s.ball_radius = config.physics.ball.radius;
  return s;
}

}  // namespace

PerceptionInputs ReadPerceptionInputs(const std::filesystem::path& in, const std::set<int>& dropped,
                                      const std::function<void(const io::McapMessage&)>& other) {
  io::McapReader reader(in);
  PerceptionInputs result;
  reader.ReadMessages([&](const io::McapMessage& m) {
    const std::string& topic = m.channel->topic;
    if (topic == kSpinTopic) {
      msgs::SpinMeasurement spin;
      if (!msgs::DecodeCdr(m.data, spin)) return;
      PerceptionInput input;
      input.log_time = m.log_time_ns;
      input.kind = PerceptionInput::Kind::kSpin;
      input.w = FromArray(spin.w());
      result.inputs.push_back(std::move(input));
      ++result.spin_measurements;
    } else if (topic.rfind("/camera/", 0) == 0 &&
               m.channel->message_encoding == kCameraMaskEncoding) {
      const auto* bytes = reinterpret_cast<const std::uint8_t*>(m.data.data());
      // The camera id, little-endian at offset 6 (docs/protocols.md); a datagram too short for
      // it goes on to the assembler, which counts it.
      if (m.data.size() >= 8 && dropped.count(bytes[6] | (bytes[7] << 8))) {
        ++result.dropped_datagrams;
        return;
      }
      PerceptionInput input;
      input.log_time = m.log_time_ns;
      input.bytes.assign(bytes, bytes + m.data.size());
      result.inputs.push_back(std::move(input));
      ++result.datagrams;
    } else if (other) {
      other(m);
    }
  });
  if (result.datagrams == 0) {
    throw std::runtime_error(in.string() +
                             ": no camera masks (/camera/<id>/mask; record them with "
                             "`ace-tool sim run --render cameras`)");
  }
  std::stable_sort(
      result.inputs.begin(), result.inputs.end(),
      [](const PerceptionInput& a, const PerceptionInput& b) { return a.log_time < b.log_time; });
  return result;
}

msgs::TriangulatedBall ToTriangulatedBallMessage(const PerceptionOutput& o) {
  msgs::TriangulatedBall b;
  b.stamp_ns(o.exposure_ns);
  b.trigger_index(o.trigger_index);
  b.p(ToArray(o.result.point.p));
  std::array<double, 9> covariance;
  Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(covariance.data()) =
      o.result.point.covariance;
  b.covariance(covariance);
  b.views(static_cast<std::uint32_t>(o.result.views));
  b.inliers(static_cast<std::uint32_t>(o.result.point.inlier_count));
  b.rms_px(o.result.point.rms);
  b.acquisition(o.result.acquisition);
  return b;
}

msgs::TrackedBall ToTrackedBallMessage(const PerceptionOutput& o) {
  const perception::TrackedBall& s = o.state;
  msgs::TrackedBall m;
  m.stamp_ns(ToNanoseconds(s.t));
  m.trigger_index(o.trigger_index);
  m.update(o.result.update ? perception::ToString(*o.result.update) : "none");
  m.track_length(o.track_length);
  m.p(ToArray(s.p));
  m.v(ToArray(s.v));
  std::array<double, 36> covariance;
  Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(covariance.data()) = s.covariance;
  m.covariance(covariance);
  return m;
}

PerceptionChannels::PerceptionChannels(io::McapWriter& writer, bool wall_timing)
    : writer_(&writer),
      point_(AddTypedChannel(writer, "ace::msgs::TriangulatedBall", kPerceptionPointTopic)),
      state_(AddTypedChannel(writer, "ace::msgs::TrackedBall", kPerceptionStateTopic)) {
  if (wall_timing)
    timing_ = AddTypedChannel(writer, "ace::msgs::FrameTiming", kPerceptionTimingTopic);
}

std::size_t PerceptionChannels::Write(const PerceptionOutput& o) {
  const std::uint64_t log_time = LogTime(o.now_ns);
  const std::uint64_t publish_time = LogTime(o.exposure_ns);
  std::size_t n = 0;
  if (o.result.status == perception::TriangulationStatus::kOk) {
    msgs::EncodeCdr(ToTriangulatedBallMessage(o), buffer_);
    writer_->Write(point_, log_time, publish_time, buffer_);
    ++n;
  }
  if (o.tracking) {
    msgs::EncodeCdr(ToTrackedBallMessage(o), buffer_);
    writer_->Write(state_, log_time, publish_time, buffer_);
    ++n;
  }
  if (timing_) {
    msgs::FrameTiming timing;
    timing.stamp_ns(o.exposure_ns);
    timing.trigger_index(o.trigger_index);
    timing.processing_ns(o.processing_ns);
    msgs::EncodeCdr(timing, buffer_);
    writer_->Write(*timing_, log_time, publish_time, buffer_);
    ++n;
  }
  return n;
}

PerceptionStage::PerceptionStage(const AceConfig& config, Sink sink)
    : PerceptionStage(config, perception::ReadRigCalibrations(config.perception.calibration),
                      std::move(sink)) {}

PerceptionStage::PerceptionStage(const AceConfig& config,
                                 const std::vector<perception::CameraCalibration>& rig, Sink sink)
    : deadline_ns_(config.perception.deadline_ns),
      assembler_(AssemblySettings(rig, config.perception.deadline_ns)),
      pipeline_(Models(rig), config.physics, PipelineSettings(config)),
      sink_(std::move(sink)) {}

void PerceptionStage::Push(std::span<const std::uint8_t> datagram, std::int64_t now_ns) {
  Drain(now_ns);  // frames whose deadline passed before this datagram arrived
  assembler_.Push(datagram, now_ns);
  Drain(now_ns);
}

void PerceptionStage::Receive(perception::MaskReceiver& receiver, std::int64_t now_ns) {
  Drain(now_ns);
  receiver.Receive(now_ns, assembler_, tap_ ? &tap_ : nullptr);
  Drain(now_ns);
}

void PerceptionStage::SetSpin(const Eigen::Vector3d& w, std::int64_t now_ns) {
  Drain(now_ns);
  pipeline_.tracker().SetSpin(w);
}

void PerceptionStage::Drain(std::int64_t now_ns) {
  while (const auto frame = assembler_.Pop(now_ns))
    Process(*frame, now_ns);
}

void PerceptionStage::Process(const perception::AssembledFrame& frame, std::int64_t now_ns) {
  std::int64_t exposure = 0;
  for (const perception::AssembledMask& mask : frame.masks) {
    if (mask.complete) {
      exposure = mask.header.exposure_ns;
      break;
    }
  }
  if (frame.complete_masks == 0) return;
  const double t = static_cast<double>(exposure) * 1e-9;
  const auto begin = std::chrono::steady_clock::now();
  const perception::BallFrameResult& result = pipeline_.Process(frame, t);
  const auto end = std::chrono::steady_clock::now();
  if (result.update) ++track_updates_[static_cast<int>(*result.update)];
  PerceptionOutput output;
  output.trigger_index = frame.trigger_index;
  output.exposure_ns = exposure;
  output.now_ns = now_ns;
  output.result = result;
  if (pipeline_.tracker().Status(t) == perception::TrackStatus::kTracking) {
    output.tracking = true;
    output.state = pipeline_.tracker().state();
    output.track_length = pipeline_.tracker().track_length();
  }
  output.processing_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(end - begin).count();
  if (sink_) sink_(output);
}

}  // namespace ace::app
