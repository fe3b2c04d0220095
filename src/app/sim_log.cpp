// Writing the simulator's truth and measurements to MCAP; conversion to the IDL types at the
// boundary.
#include "ace/app/sim_log.hpp"

#include <BallPositionMeasurement.h>
#include <SpinMeasurement.h>
#include <TruthBall.h>
#include <TruthEvent.h>
#include <TruthRobot.h>
#include <Eigen/Geometry>

#include "ace/app/ball_log.hpp"
#include "ace/msgs/cdr.hpp"
#include "log_channels.hpp"

namespace ace::app {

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
}

void SimLogWriter::OnTruth(std::uint32_t episode, double t, const physics::BallState& ball,
                           bool in_flight, const sim::RobotState& robot) {
  const std::int64_t stamp = ToNanoseconds(t);
  msgs::TruthBall b;
  b.stamp_ns(stamp);
  b.episode(episode);
  b.in_flight(in_flight);
  b.p(ToArray(ball.p));
  b.v(ToArray(ball.v));
  b.w(ToArray(ball.w));
  msgs::EncodeCdr(b, buffer_);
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
}

void SimLogWriter::OnContact(std::uint32_t episode, const physics::ContactEvent& contact) {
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
  msgs::BallPositionMeasurement msg;
  msg.capture_ns(ToNanoseconds(m.capture_time));
  msg.arrival_ns(ToNanoseconds(m.arrival_time));
  msg.episode(episode);
  msg.p(ToArray(m.p));
  msgs::EncodeCdr(msg, buffer_);
  writer_.Write(position_channel_, LogTime(msg.arrival_ns()), LogTime(msg.capture_ns()), buffer_);
}

void SimLogWriter::OnSpin(std::uint32_t episode, const sim::SpinMeasurement& m) {
  msgs::SpinMeasurement msg;
  msg.capture_ns(ToNanoseconds(m.capture_time));
  msg.arrival_ns(ToNanoseconds(m.arrival_time));
  msg.episode(episode);
  msg.w(ToArray(m.w));
  msgs::EncodeCdr(msg, buffer_);
  writer_.Write(spin_channel_, LogTime(msg.arrival_ns()), LogTime(msg.capture_ns()), buffer_);
}

}  // namespace ace::app
