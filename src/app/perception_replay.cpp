// Replaying recorded camera masks through the perception pipeline, and evaluating the result
// against the simulator's truth.
#include "ace/app/perception_replay.hpp"

#include <FrameTiming.h>
#include <SpinMeasurement.h>
#include <TrackedBall.h>
#include <TriangulatedBall.h>
#include <TruthBall.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <vector>

#include "ace/app/ball_log.hpp"
#include "ace/app/sim_log.hpp"
#include "ace/io/mcap_reader.hpp"
#include "ace/io/mcap_writer.hpp"
#include "ace/msgs/cdr.hpp"
#include "log_channels.hpp"

namespace ace::app {
namespace {

// One recorded input, in arrival order.
struct Input {
  std::uint64_t log_time = 0;
  std::size_t order = 0;  // in the file, for equal log times
  enum class Kind { kDatagram, kSpin } kind = Kind::kDatagram;
  std::vector<std::uint8_t> bytes;  // a datagram
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
};

Eigen::Vector3d FromArray(const std::array<double, 3>& a) {
  return {a[0], a[1], a[2]};
}

}  // namespace

PerceptionReplayReport ReplayPerception(const std::filesystem::path& in,
                                        const std::filesystem::path& out, const AceConfig& config,
                                        const std::set<int>& dropped) {
  io::McapReader reader(in);
  std::vector<Input> inputs;
  io::McapWriter writer(out, config.log);
  const std::uint16_t truth_channel =
      AddTypedChannel(writer, "ace::msgs::TruthBall", kTruthBallTopic);
  const std::uint16_t point_channel =
      AddTypedChannel(writer, "ace::msgs::TriangulatedBall", kPerceptionPointTopic);
  const std::uint16_t state_channel =
      AddTypedChannel(writer, "ace::msgs::TrackedBall", kPerceptionStateTopic);
  const std::uint16_t timing_channel =
      AddTypedChannel(writer, "ace::msgs::FrameTiming", kPerceptionTimingTopic);
  writer.AddMetadata(kConfigMetadataName, {{"yaml", config.resolved_yaml}});

  PerceptionReplayReport report;
  reader.ReadMessages([&](const io::McapMessage& m) {
    const std::string& topic = m.channel->topic;
    if (topic == kTruthBallTopic) {
      writer.Write(truth_channel, m.log_time_ns, m.publish_time_ns, m.data);
    } else if (topic == kSpinTopic) {
      msgs::SpinMeasurement spin;
      if (!msgs::DecodeCdr(m.data, spin)) return;
      Input input;
      input.log_time = m.log_time_ns;
      input.order = inputs.size();
      input.kind = Input::Kind::kSpin;
      input.w = FromArray(spin.w());
      inputs.push_back(std::move(input));
      ++report.spin_measurements;
    } else if (topic.rfind("/camera/", 0) == 0 &&
               m.channel->message_encoding == kCameraMaskEncoding) {
      const auto* bytes = reinterpret_cast<const std::uint8_t*>(m.data.data());
      // The camera id, little-endian at offset 6 (docs/protocols.md); a datagram too short for
      // it goes on to the assembler, which counts it.
      if (m.data.size() >= 8 && dropped.count(bytes[6] | (bytes[7] << 8))) {
        ++report.dropped_datagrams;
        return;
      }
      Input input;
      input.log_time = m.log_time_ns;
      input.order = inputs.size();
      input.bytes.assign(bytes, bytes + m.data.size());
      inputs.push_back(std::move(input));
      ++report.datagrams;
    }
  });
  if (report.datagrams == 0) {
    throw std::runtime_error(in.string() +
                             ": no camera masks (/camera/<id>/mask; record them with "
                             "`ace-tool sim run --render cameras`)");
  }
  std::stable_sort(inputs.begin(), inputs.end(),
                   [](const Input& a, const Input& b) { return a.log_time < b.log_time; });

  std::vector<perception::CameraModel> rig;
  perception::FrameAssemblerSettings assembly;
  for (const perception::CameraCalibration& c :
       perception::ReadRigCalibrations(config.perception.calibration)) {
    rig.emplace_back(c);
    assembly.camera_ids.push_back(static_cast<std::uint16_t>(c.id));
  }
  assembly.deadline_ns = config.perception.deadline_ns;
  perception::FrameAssembler assembler(assembly);
  perception::BallPipelineSettings settings = config.perception.pipeline;
  settings.ball_radius = config.physics.ball.radius;
  perception::BallPipeline pipeline(std::move(rig), config.physics, settings);

  std::vector<std::byte> buffer;
  const auto process = [&](const perception::AssembledFrame& frame, std::int64_t now) {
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
    const perception::BallFrameResult& result = pipeline.Process(frame, t);
    const auto end = std::chrono::steady_clock::now();
    const auto log_time = static_cast<std::uint64_t>(std::max<std::int64_t>(now, 0));
    const auto publish_time = static_cast<std::uint64_t>(std::max<std::int64_t>(exposure, 0));
    if (result.status == perception::TriangulationStatus::kOk) {
      msgs::TriangulatedBall b;
      b.stamp_ns(exposure);
      b.trigger_index(frame.trigger_index);
      b.p(ToArray(result.point.p));
      std::array<double, 9> covariance;
      Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(covariance.data()) =
          result.point.covariance;
      b.covariance(covariance);
      b.views(static_cast<std::uint32_t>(result.views));
      b.inliers(static_cast<std::uint32_t>(result.point.inlier_count));
      b.rms_px(result.point.rms);
      b.acquisition(result.acquisition);
      msgs::EncodeCdr(b, buffer);
      writer.Write(point_channel, log_time, publish_time, buffer);
    }
    if (result.update) ++report.track_updates[static_cast<int>(*result.update)];
    if (pipeline.tracker().Status(t) == perception::TrackStatus::kTracking) {
      const perception::TrackedBall& s = pipeline.tracker().state();
      msgs::TrackedBall m;
      m.stamp_ns(ToNanoseconds(s.t));
      m.trigger_index(frame.trigger_index);
      m.update(result.update ? perception::ToString(*result.update) : "none");
      m.track_length(pipeline.tracker().track_length());
      m.p(ToArray(s.p));
      m.v(ToArray(s.v));
      std::array<double, 36> covariance;
      Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(covariance.data()) = s.covariance;
      m.covariance(covariance);
      msgs::EncodeCdr(m, buffer);
      writer.Write(state_channel, log_time, publish_time, buffer);
    }
    msgs::FrameTiming timing;
    timing.stamp_ns(exposure);
    timing.trigger_index(frame.trigger_index);
    timing.processing_ns(std::chrono::duration_cast<std::chrono::nanoseconds>(end - begin).count());
    msgs::EncodeCdr(timing, buffer);
    writer.Write(timing_channel, log_time, publish_time, buffer);
  };
  const auto drain = [&](std::int64_t now) {
    while (const auto frame = assembler.Pop(now))
      process(*frame, now);
  };
  for (const Input& input : inputs) {
    const auto now = static_cast<std::int64_t>(input.log_time);
    drain(now);  // frames whose deadline passed before this input arrived
    if (input.kind == Input::Kind::kSpin) {
      pipeline.tracker().SetSpin(input.w);
    } else {
      assembler.Push(input.bytes, now);
      drain(now);
    }
  }
  // The frames still waiting go on at their deadlines, all passed by the last arrival's.
  if (!inputs.empty()) {
    drain(static_cast<std::int64_t>(inputs.back().log_time) + config.perception.deadline_ns);
  }
  writer.Close();
  report.assembly = assembler.counts();
  report.pipeline = pipeline.counts();
  return report;
}

namespace {

ErrorSummary Summarise(std::vector<double> errors) {
  ErrorSummary s;
  s.count = errors.size();
  if (errors.empty()) return s;
  double squares = 0.0;
  for (const double e : errors)
    squares += e * e;
  std::sort(errors.begin(), errors.end());
  s.rms = std::sqrt(squares / static_cast<double>(errors.size()));
  s.median = errors[errors.size() / 2];
  s.p99 = errors[std::min(errors.size() - 1, errors.size() * 99 / 100)];
  return s;
}

bool InVolume(const Eigen::Vector3d& p) {
  // The volume the rig is placed for (docs/perception.md, rig coverage).
  return std::abs(p.x()) <= 2.87 && std::abs(p.y()) <= 0.7625 && p.z() >= 0.0 && p.z() <= 1.0;
}

}  // namespace

PerceptionEvaluation EvaluatePerception(const std::filesystem::path& replayed, double plane_x,
                                        double plane_band, std::uint32_t converged_after) {
  io::McapReader reader(replayed);
  struct Truth {
    Eigen::Vector3d p, v;
    bool in_flight;
  };
  std::map<std::int64_t, Truth> truth;
  std::map<std::int64_t, Eigen::Vector3d> points;
  std::vector<double> point_errors, p_errors, v_errors, plane_p, plane_v, processing;
  std::vector<std::int64_t> frames;
  reader.ReadMessages([&](const io::McapMessage& m) {
    const std::string& topic = m.channel->topic;
    if (topic == kTruthBallTopic) {
      msgs::TruthBall b;
      if (msgs::DecodeCdr(m.data, b))
        truth[b.stamp_ns()] = {FromArray(b.p()), FromArray(b.v()), b.in_flight()};
    }
  });
  if (truth.empty()) throw std::runtime_error(replayed.string() + ": no /truth/ball messages");
  reader.ReadMessages([&](const io::McapMessage& m) {
    const std::string& topic = m.channel->topic;
    if (topic == kPerceptionPointTopic) {
      msgs::TriangulatedBall b;
      if (!msgs::DecodeCdr(m.data, b)) return;
      const auto t = truth.find(b.stamp_ns());
      points[b.stamp_ns()] = FromArray(b.p());
      if (t != truth.end() && t->second.in_flight) {
        point_errors.push_back((FromArray(b.p()) - t->second.p).norm());
      }
    } else if (topic == kPerceptionStateTopic) {
      msgs::TrackedBall s;
      if (!msgs::DecodeCdr(m.data, s)) return;
      const auto t = truth.find(s.stamp_ns());
      if (t == truth.end() || !t->second.in_flight || s.update() != "updated" ||
          s.track_length() < converged_after) {
        return;
      }
      const double pe = (FromArray(s.p()) - t->second.p).norm();
      const double ve = (FromArray(s.v()) - t->second.v).norm();
      p_errors.push_back(pe);
      v_errors.push_back(ve);
      // At the plane: the incoming ball, before the racket meets it.
      if (std::abs(t->second.p.x() - plane_x) <= plane_band && t->second.v.x() < 0.0) {
        plane_p.push_back(pe);
        plane_v.push_back(ve);
      }
    } else if (topic == kPerceptionTimingTopic) {
      msgs::FrameTiming timing;
      if (!msgs::DecodeCdr(m.data, timing)) return;
      frames.push_back(timing.stamp_ns());
      processing.push_back(static_cast<double>(timing.processing_ns()) * 1e-9);
    }
  });
  if (frames.empty()) {
    throw std::runtime_error(replayed.string() +
                             ": no /perception channels (write them with `ace-tool replay "
                             "perception`)");
  }
  PerceptionEvaluation e;
  for (const std::int64_t stamp : frames) {
    const auto t = truth.find(stamp);
    if (t == truth.end() || !t->second.in_flight || !InVolume(t->second.p)) continue;
    ++e.frames_in_view;
    e.frames_detected += points.count(stamp);
  }
  e.point_error = Summarise(std::move(point_errors));
  e.position_error = Summarise(std::move(p_errors));
  e.velocity_error = Summarise(std::move(v_errors));
  e.plane_position_error = Summarise(std::move(plane_p));
  e.plane_velocity_error = Summarise(std::move(plane_v));
  e.processing = Summarise(std::move(processing));
  return e;
}

}  // namespace ace::app
