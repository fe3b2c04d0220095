// Writing ball states and contacts to MCAP; the conversion to the IDL types happens here, at
// the boundary, so that the physics keeps its Eigen types.
#include "ace/app/ball_log.hpp"

#include <cmath>
#include <span>

#include <BallContact.h>
#include <BallState.h>
#include "ace/msgs/cdr.hpp"
#include "log_channels.hpp"

namespace ace::app {
namespace {

msgs::ContactSurface ToMsg(physics::ContactSurface surface) {
  switch (surface) {
    case physics::ContactSurface::kTable:
      return msgs::CONTACT_TABLE;
    case physics::ContactSurface::kNet:
      return msgs::CONTACT_NET;
    case physics::ContactSurface::kFloor:
      return msgs::CONTACT_FLOOR;
    case physics::ContactSurface::kRacket:
      return msgs::CONTACT_RACKET;
  }
  return msgs::CONTACT_TABLE;
}

}  // namespace

std::int64_t ToNanoseconds(double t) {
  return std::llround(t * 1e9);
}

BallLogWriter::BallLogWriter(const std::filesystem::path& path,
                             const io::McapWriterOptions& options, std::string_view config_yaml)
    : writer_(path, options) {
  state_channel_ = AddTypedChannel(writer_, "ace::msgs::BallState", kBallStateTopic);
  contact_channel_ = AddTypedChannel(writer_, "ace::msgs::BallContact", kBallContactTopic);
  writer_.AddMetadata(kConfigMetadataName, {{"yaml", std::string(config_yaml)}});
}

void BallLogWriter::WriteState(double t, const physics::BallState& state) {
  msgs::BallState msg;
  msg.stamp_ns(ToNanoseconds(t));
  msg.p(ToArray(state.p));
  msg.v(ToArray(state.v));
  msg.w(ToArray(state.w));
  msgs::EncodeCdr(msg, buffer_);
  writer_.Write(state_channel_, LogTime(msg.stamp_ns()), LogTime(msg.stamp_ns()), buffer_);
}

void BallLogWriter::WriteContact(const physics::ContactEvent& event) {
  msgs::BallContact msg;
  msg.stamp_ns(ToNanoseconds(event.t));
  msg.surface(ToMsg(event.surface));
  msg.p(ToArray(event.p));
  msg.v_in(ToArray(event.v_in));
  msg.w_in(ToArray(event.w_in));
  msg.v(ToArray(event.v));
  msg.w(ToArray(event.w));
  msgs::EncodeCdr(msg, buffer_);
  writer_.Write(contact_channel_, LogTime(msg.stamp_ns()), LogTime(msg.stamp_ns()), buffer_);
}

void BallLogWriter::WriteTrajectory(const physics::Trajectory& trajectory, double until) {
  physics::VisitInTimeOrder(
      trajectory, until,
      [this](const physics::TrajectorySample& sample) { WriteState(sample.t, sample.state); },
      [this](const physics::ContactEvent& event) { WriteContact(event); });
}

}  // namespace ace::app
