// Writing the simulator's truth and measurements to MCAP; conversion to the IDL types at the
// boundary.
#include "ace/app/sim_log.hpp"

#include <BallPositionMeasurement.h>
#include <GazeState.h>
#include <SpinMeasurement.h>
#include <TruthBall.h>
#include <TruthEvent.h>
#include <TruthRobot.h>
#include <Eigen/Geometry>

#include <cmath>

#include "ace/app/ball_log.hpp"
#include "ace/msgs/cdr.hpp"
#include "log_channels.hpp"

namespace ace::app {

std::string CameraMaskTopic(int camera_id) {
  return "/camera/" + std::to_string(camera_id) + "/mask";
}

void SimLogWriter::EnableCameraMasks(std::vector<perception::CameraModel> rig,
                                     const sim::CameraMasksConfig& config, double command_period,
                                     double ball_radius, const sim::WorldRobotConfig& robot,
                                     std::uint64_t seed) {
  CameraMasks m;
  for (const perception::CameraModel& camera : rig) {
    m.channels.push_back(
        writer_.AddChannel(0, CameraMaskTopic(camera.calibration().id), kCameraMaskEncoding));
  }
  m.rig = std::make_unique<sim::RigMasks>(std::move(rig), config, command_period, ball_radius,
                                          robot, seed);
  masks_ = std::move(m);
}

void SimLogWriter::RecordMasks(double t, const physics::BallState& ball,
                               const sim::RobotState& robot) {
  masks_->rig->Render(t, ball, robot);  // written once the log reaches their arrival
}

void SimLogWriter::FlushMasks(std::optional<std::uint64_t> log_time) {
  if (!masks_) return;
  std::optional<std::int64_t> until;
  if (log_time) until = static_cast<std::int64_t>(*log_time);
  masks_->rig->TakeArrived(until, [&](const sim::RigDatagram& d) {
    writer_.Write(masks_->channels[d.camera], LogTime(d.arrival_ns), LogTime(d.exposure_ns),
                  std::as_bytes(std::span(d.bytes)));
  });
}

std::string GcsEventsTopic(std::size_t unit) {
  return "/gcs/" + std::to_string(unit) + "/events";
}

std::string GcsStateTopic(std::size_t unit) {
  return "/gcs/" + std::to_string(unit) + "/state";
}

void SimLogWriter::EnableGcsEvents(std::unique_ptr<sim::GcsEventCameras> cameras) {
  GcsEvents g;
  const std::size_t units = cameras->units();
  g.encoders.resize(units);
  for (std::size_t k = 0; k < units; ++k) {
    g.event_channels.push_back(writer_.AddChannel(0, GcsEventsTopic(k), kGcsEventsEncoding));
    g.state_channels.push_back(AddTypedChannel(writer_, "ace::msgs::GazeState", GcsStateTopic(k)));
  }
  g.cameras = std::move(cameras);
  gcs_ = std::move(g);
}

void SimLogWriter::RecordGcs(double t, const physics::BallState& ball) {
  GcsEvents& g = *gcs_;
  g.cameras->Step(t, ball, g.steps);
  const double t_begin = std::min(g.t, t);
  g.t = t;
  for (std::size_t k = 0; k < g.steps.size(); ++k) {
    const sim::GcsUnitStep& s = g.steps[k];
    g.words.clear();
    g.encoders[k].Encode(s.events, g.words);
    // A quiet sensor still sends its time: the stream's clock follows the simulation's.
    g.encoders[k].AdvanceTo(static_cast<std::int64_t>(std::floor(t * 1e6)), g.words);
    g.events += s.events.size();
    if (!g.words.empty()) {
      writer_.Write(g.event_channels[k], LogTime(ToNanoseconds(t)), LogTime(ToNanoseconds(t_begin)),
                    std::as_bytes(std::span(g.words)));
    }
    if (!s.commanded) continue;
    const spin::GcsGeometry& geometry = g.cameras->gaze().systems[k];
    msgs::GazeState msg;
    msg.stamp_ns(ToNanoseconds(s.command.t));
    msg.unit(static_cast<std::uint8_t>(k));
    msg.name(geometry.name);
    msg.mirror({s.state.mirror[0], s.state.mirror[1]});
    msg.focus(s.state.focus);
    msg.command_mirror({s.command.state.mirror[0], s.command.state.mirror[1]});
    msg.command_focus(s.command.state.focus);
    msg.command_rate({s.command.rate.mirror[0], s.command.rate.mirror[1], s.command.rate.focus});
    msg.tracking(s.command.tracking);
    msg.within_limits(s.command.within_limits);
    msg.tracking_error_px(s.tracking_error_px);
    msg.blur_px(s.blur_px);
    msgs::EncodeCdr(msg, buffer_);
    writer_.Write(g.state_channels[k], LogTime(msg.stamp_ns()), LogTime(msg.stamp_ns()), buffer_);
  }
}

SimLogWriter::SimLogWriter(const std::filesystem::path& path, const io::McapWriterOptions& options,
                           std::string_view config_yaml)
    : writer_(path, options) {
  ball_channel_ = AddTypedChannel(writer_, "ace::msgs::TruthBall", kTruthBallTopic);
  robot_channel_ = AddTypedChannel(writer_, "ace::msgs::TruthRobot", kTruthRobotTopic);
  events_channel_ = AddTypedChannel(writer_, "ace::msgs::TruthEvent", kTruthEventsTopic);
  position_channel_ =
      AddTypedChannel(writer_, "ace::msgs::BallPositionMeasurement", kBallPositionTopic);
  spin_channel_ = AddTypedChannel(writer_, "ace::msgs::SpinMeasurement", kSpinTopic);
  writer_.AddMetadata(kConfigMetadataName, {{"yaml", std::string(config_yaml)}});
}

msgs::TruthBall ToTruthBallMessage(std::int64_t stamp_ns, std::uint32_t episode, bool in_flight,
                                   const physics::BallState& ball) {
  msgs::TruthBall b;
  b.stamp_ns(stamp_ns);
  b.episode(episode);
  b.in_flight(in_flight);
  b.p(ToArray(ball.p));
  b.v(ToArray(ball.v));
  b.w(ToArray(ball.w));
  return b;
}

void SimLogWriter::OnEpisodeStart(std::uint32_t episode, double t,
                                  const sim::InitialState& initial) {
  msgs::TruthEvent msg;
  msg.stamp_ns(ToNanoseconds(t));
  msg.episode(episode);
  msg.kind(msgs::EVENT_EPISODE_START);
  msg.shot_kind(sim::ToString(initial.shot.kind));
  msg.human(initial.human);
  msg.y_desired(initial.skill.y_desired);
  msg.w_p(initial.skill.w_p);
  msg.w_s(initial.skill.w_s);
  msg.p(ToArray(initial.shot.p));
  msg.v(ToArray(initial.shot.v));
  msg.w(ToArray(initial.shot.w));
  msgs::EncodeCdr(msg, buffer_);
  writer_.Write(events_channel_, LogTime(msg.stamp_ns()), LogTime(msg.stamp_ns()), buffer_);
  if (gcs_) gcs_->cameras->OnBallReset();
}

void SimLogWriter::OnTruth(std::uint32_t episode, double t, const physics::BallState& ball,
                           bool in_flight, const sim::RobotState& robot) {
  const std::int64_t stamp = ToNanoseconds(t);
  FlushMasks(LogTime(stamp));  // (so that the log stays in log-time order)
  msgs::EncodeCdr(ToTruthBallMessage(stamp, episode, in_flight, ball), buffer_);
  writer_.Write(ball_channel_, LogTime(stamp), LogTime(stamp), buffer_);

  msgs::TruthRobot r;
  r.stamp_ns(stamp);
  r.episode(episode);
  r.q().assign(robot.q.data(), robot.q.data() + robot.q.size());
  r.qd().assign(robot.qd.data(), robot.qd.data() + robot.qd.size());
  r.racket_p(ToArray(robot.racket.translation()));
  const Eigen::Quaterniond q(robot.racket.linear());
  r.racket_q({q.w(), q.x(), q.y(), q.z()});
  msgs::EncodeCdr(r, buffer_);
  writer_.Write(robot_channel_, LogTime(stamp), LogTime(stamp), buffer_);
  if (masks_) RecordMasks(t, ball, robot);
  if (gcs_) RecordGcs(t, ball);
}

void SimLogWriter::OnContact(std::uint32_t episode, const physics::ContactEvent& contact) {
  FlushMasks(LogTime(ToNanoseconds(contact.t)));
  msgs::TruthEvent msg;
  msg.stamp_ns(ToNanoseconds(contact.t));
  msg.episode(episode);
  msg.kind(msgs::EVENT_CONTACT);
  msg.surface(physics::ToString(contact.surface));
  msg.p(ToArray(contact.p));
  msg.v_in(ToArray(contact.v_in));
  msg.w_in(ToArray(contact.w_in));
  msg.v(ToArray(contact.v));
  msg.w(ToArray(contact.w));
  msgs::EncodeCdr(msg, buffer_);
  writer_.Write(events_channel_, LogTime(msg.stamp_ns()), LogTime(msg.stamp_ns()), buffer_);
}

void SimLogWriter::OnEpisodeEnd(const sim::EpisodeResult& result) {
  FlushMasks(LogTime(ToNanoseconds(result.t_end)));
  msgs::TruthEvent msg;
  msg.stamp_ns(ToNanoseconds(result.t_end));
  msg.episode(result.index);
  msg.kind(msgs::EVENT_EPISODE_END);
  msg.outcome(sim::ToString(result.outcome));
  msg.end_reason(sim::ToString(result.end));
  msg.reward(result.reward);
  msg.landed(result.landing.has_value());
  if (result.landing) {
    msg.surface(physics::ToString(result.landing->surface));
    msg.landing_p(ToArray(result.landing->p));
  }
  msg.landing_spin_y(result.landing_spin_y);
  msg.closest_approach(result.closest_approach);
  msgs::EncodeCdr(msg, buffer_);
  writer_.Write(events_channel_, LogTime(msg.stamp_ns()), LogTime(msg.stamp_ns()), buffer_);
}

void SimLogWriter::OnBallPosition(std::uint32_t episode, const sim::BallPositionMeasurement& m) {
  FlushMasks(LogTime(ToNanoseconds(m.arrival_time)));
  msgs::BallPositionMeasurement msg;
  msg.capture_ns(ToNanoseconds(m.capture_time));
  msg.arrival_ns(ToNanoseconds(m.arrival_time));
  msg.episode(episode);
  msg.p(ToArray(m.p));
  msgs::EncodeCdr(msg, buffer_);
  writer_.Write(position_channel_, LogTime(msg.arrival_ns()), LogTime(msg.capture_ns()), buffer_);
  if (gcs_) gcs_->cameras->OnBallPosition(m);
}

void SimLogWriter::OnSpin(std::uint32_t episode, const sim::SpinMeasurement& m) {
  FlushMasks(LogTime(ToNanoseconds(m.arrival_time)));
  msgs::SpinMeasurement msg;
  msg.capture_ns(ToNanoseconds(m.capture_time));
  msg.arrival_ns(ToNanoseconds(m.arrival_time));
  msg.episode(episode);
  msg.w(ToArray(m.w));
  msgs::EncodeCdr(msg, buffer_);
  writer_.Write(spin_channel_, LogTime(msg.arrival_ns()), LogTime(msg.capture_ns()), buffer_);
  if (gcs_) gcs_->cameras->OnSpin(m);
}

}  // namespace ace::app
