// Replaying recorded camera masks through the perception pipeline, and evaluating the result
// against the simulator's truth.
#include "ace/app/perception_replay.hpp"
#include "ace/app/perception_stage.hpp"

#include <FrameTiming.h>
#include <TrackedBall.h>
#include <TriangulatedBall.h>
#include <TruthBall.h>

#include <algorithm>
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

PerceptionReplayReport ReplayPerception(const std::filesystem::path& in,
                                        const std::filesystem::path& out, const AceConfig& config,
                                        const std::set<int>& dropped) {
  io::McapWriter writer(out, config.log);
  const std::uint16_t truth_channel =
      AddTypedChannel(writer, "ace::msgs::TruthBall", kTruthBallTopic);
  PerceptionChannels perception(writer, /*wall_timing=*/true);
  writer.AddMetadata(kConfigMetadataName, {{"yaml", config.resolved_yaml}});

  const PerceptionInputs inputs = ReadPerceptionInputs(in, dropped, [&](const io::McapMessage& m) {
    if (m.channel->topic == kTruthBallTopic) {
      writer.Write(truth_channel, m.log_time_ns, m.publish_time_ns, m.data);
    }
  });
  PerceptionReplayReport report;
  report.datagrams = inputs.datagrams;
  report.dropped_datagrams = inputs.dropped_datagrams;
  report.spin_measurements = inputs.spin_measurements;

  PerceptionStage stage(config, [&](const PerceptionOutput& o) { perception.Write(o); });
  for (const PerceptionInput& input : inputs.inputs) {
    const auto now = static_cast<std::int64_t>(input.log_time);
    if (input.kind == PerceptionInput::Kind::kSpin) {
      stage.SetSpin(input.w, now);
    } else {
      stage.Push(input.bytes, now);
    }
  }
  if (!inputs.inputs.empty()) stage.Flush(static_cast<std::int64_t>(inputs.inputs.back().log_time));
  writer.Close();
  report.assembly = stage.assembly();
  report.pipeline = stage.pipeline();
  std::copy(stage.track_updates(), stage.track_updates() + perception::kTrackUpdateCount,
            report.track_updates);
  return report;
}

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

namespace {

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
