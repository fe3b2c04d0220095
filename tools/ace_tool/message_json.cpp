// One converter per generated message type.
#include "message_json.hpp"

#include <BallContact.h>
#include <BallPositionMeasurement.h>
#include <BallState.h>
#include <CanDiagnostics.h>
#include <Command.h>
#include <FrameTiming.h>
#include <GazeState.h>
#include <RobotState.h>
#include <SpinEstimate.h>
#include <SpinMeasurement.h>
#include <SpinTiming.h>
#include <TrackedBall.h>
#include <TriangulatedBall.h>
#include <TruthBall.h>
#include <TruthEvent.h>
#include <TruthRobot.h>
#include "ace/msgs/cdr.hpp"

namespace ace::tool {
namespace {

const char* SurfaceName(msgs::ContactSurface surface) {
  switch (surface) {
    case msgs::CONTACT_TABLE:
      return "table";
    case msgs::CONTACT_NET:
      return "net";
    case msgs::CONTACT_FLOOR:
      return "floor";
    case msgs::CONTACT_RACKET:
      return "racket";
  }
  return "unknown";
}

nlohmann::json ToJson(const msgs::BallState& m) {
  return {{"stamp_ns", m.stamp_ns()}, {"p", m.p()}, {"v", m.v()}, {"w", m.w()}};
}

nlohmann::json ToJson(const msgs::BallContact& m) {
  return {{"stamp_ns", m.stamp_ns()},
          {"surface", SurfaceName(m.surface())},
          {"p", m.p()},
          {"v_in", m.v_in()},
          {"w_in", m.w_in()},
          {"v", m.v()},
          {"w", m.w()}};
}

nlohmann::json ToJson(const msgs::TruthBall& m) {
  return {{"stamp_ns", m.stamp_ns()},
          {"episode", m.episode()},
          {"in_flight", m.in_flight()},
          {"p", m.p()},
          {"v", m.v()},
          {"w", m.w()}};
}

nlohmann::json ToJson(const msgs::TruthRobot& m) {
  return {{"stamp_ns", m.stamp_ns()}, {"episode", m.episode()},  {"q", m.q()}, {"qd", m.qd()},
          {"racket_p", m.racket_p()}, {"racket_q", m.racket_q()}};
}

const char* EventKindName(msgs::TruthEventKind kind) {
  switch (kind) {
    case msgs::EVENT_EPISODE_START:
      return "episode_start";
    case msgs::EVENT_CONTACT:
      return "contact";
    case msgs::EVENT_EPISODE_END:
      return "episode_end";
  }
  return "unknown";
}

// Every field, whichever kind the event is (the others are zero or empty), so that one event
// type reads as one JSON shape.
nlohmann::json ToJson(const msgs::TruthEvent& m) {
  return {{"stamp_ns", m.stamp_ns()},
          {"episode", m.episode()},
          {"kind", EventKindName(m.kind())},
          {"shot_kind", m.shot_kind()},
          {"human", m.human()},
          {"y_desired", m.y_desired()},
          {"w_p", m.w_p()},
          {"w_s", m.w_s()},
          {"surface", m.surface()},
          {"p", m.p()},
          {"v_in", m.v_in()},
          {"w_in", m.w_in()},
          {"v", m.v()},
          {"w", m.w()},
          {"outcome", m.outcome()},
          {"end_reason", m.end_reason()},
          {"reward", m.reward()},
          {"landed", m.landed()},
          {"landing_p", m.landing_p()},
          {"landing_spin_y", m.landing_spin_y()},
          {"closest_approach", m.closest_approach()}};
}

nlohmann::json ToJson(const msgs::BallPositionMeasurement& m) {
  return {{"capture_ns", m.capture_ns()},
          {"arrival_ns", m.arrival_ns()},
          {"episode", m.episode()},
          {"p", m.p()}};
}

nlohmann::json ToJson(const msgs::SpinMeasurement& m) {
  return {{"capture_ns", m.capture_ns()},
          {"arrival_ns", m.arrival_ns()},
          {"episode", m.episode()},
          {"w", m.w()}};
}

nlohmann::json ToJson(const msgs::GazeState& m) {
  return {{"stamp_ns", m.stamp_ns()},
          {"unit", m.unit()},
          {"name", m.name()},
          {"mirror", m.mirror()},
          {"focus", m.focus()},
          {"command_mirror", m.command_mirror()},
          {"command_focus", m.command_focus()},
          {"command_rate", m.command_rate()},
          {"tracking", m.tracking()},
          {"within_limits", m.within_limits()},
          {"tracking_error_px", m.tracking_error_px()},
          {"blur_px", m.blur_px()}};
}

nlohmann::json ToJson(const msgs::SpinEstimate& m) {
  return {{"stamp_ns", m.stamp_ns()},
          {"window_begin_ns", m.window_begin_ns()},
          {"window_end_ns", m.window_end_ns()},
          {"available_ns", m.available_ns()},
          {"view", m.view()},
          {"source", m.source()},
          {"status", m.status()},
          {"w", m.w()},
          {"covariance", m.covariance()},
          {"events", m.events()},
          {"events_used", m.events_used()},
          {"iterations", m.iterations()},
          {"contrast_gain", m.contrast_gain()},
          {"ball_p", m.ball_p()}};
}

nlohmann::json ToJson(const msgs::SpinTiming& m) {
  return {{"window_end_ns", m.window_end_ns()},
          {"view", m.view()},
          {"processing_ns", m.processing_ns()}};
}

nlohmann::json ToJson(const msgs::TriangulatedBall& m) {
  return {{"stamp_ns", m.stamp_ns()},
          {"trigger_index", m.trigger_index()},
          {"p", m.p()},
          {"covariance", m.covariance()},
          {"views", m.views()},
          {"inliers", m.inliers()},
          {"rms_px", m.rms_px()},
          {"acquisition", m.acquisition()}};
}

nlohmann::json ToJson(const msgs::TrackedBall& m) {
  return {{"stamp_ns", m.stamp_ns()},
          {"trigger_index", m.trigger_index()},
          {"update", m.update()},
          {"track_length", m.track_length()},
          {"p", m.p()},
          {"v", m.v()},
          {"covariance", m.covariance()}};
}

nlohmann::json ToJson(const msgs::FrameTiming& m) {
  return {{"stamp_ns", m.stamp_ns()},
          {"trigger_index", m.trigger_index()},
          {"processing_ns", m.processing_ns()}};
}

nlohmann::json ToJson(const msgs::RobotState& m) {
  return {{"stamp_ns", m.stamp_ns()},
          {"cycle", m.cycle()},
          {"q", m.q()},
          {"qd", m.qd()},
          {"q_cmd", m.q_cmd()},
          {"qd_cmd", m.qd_cmd()},
          {"drive_state", m.drive_state()},
          {"motion", m.motion()}};
}

nlohmann::json ToJson(const msgs::CanBusStatus& b) {
  return {{"name", b.name()},
          {"phase", b.phase()},
          {"bus_state", b.bus_state()},
          {"fault_kind", b.fault_kind()},
          {"fault_drive", b.fault_drive()},
          {"fault_code", b.fault_code()},
          {"load", b.load()},
          {"tx_frames", b.tx_frames()},
          {"rx_frames", b.rx_frames()},
          {"tx_queue_full", b.tx_queue_full()},
          {"rx_overflows", b.rx_overflows()},
          {"error_frames", b.error_frames()},
          {"controller_overflows", b.controller_overflows()},
          {"bus_off_events", b.bus_off_events()},
          {"restarts", b.restarts()},
          {"unexpected_frames", b.unexpected_frames()},
          {"malformed_frames", b.malformed_frames()},
          {"emergencies", b.emergencies()},
          {"missed_feedback", b.missed_feedback()}};
}

nlohmann::json ToJson(const msgs::CanDiagnostics& m) {
  nlohmann::json buses = nlohmann::json::array();
  for (const msgs::CanBusStatus& b : m.buses())
    buses.push_back(ToJson(b));
  return {{"stamp_ns", m.stamp_ns()},
          {"cycles", m.cycles()},
          {"missed_cycles", m.missed_cycles()},
          {"wake_latency_p50_ns", m.wake_latency_p50_ns()},
          {"wake_latency_p99_ns", m.wake_latency_p99_ns()},
          {"wake_latency_max_ns", m.wake_latency_max_ns()},
          {"period_min_ns", m.period_min_ns()},
          {"period_p50_ns", m.period_p50_ns()},
          {"period_p99_ns", m.period_p99_ns()},
          {"period_max_ns", m.period_max_ns()},
          {"histogram_bin_ns", m.histogram_bin_ns()},
          {"wake_latency_histogram", m.wake_latency_histogram()},
          {"period_histogram", m.period_histogram()},
          {"recorder_drops", m.recorder_drops()},
          {"rejected_setpoints", m.rejected_setpoints()},
          {"rejected_commands", m.rejected_commands()},
          {"arming_timeouts", m.arming_timeouts()},
          {"estop_configured", m.estop_configured()},
          {"estop_permitted", m.estop_permitted()},
          {"estop_stops", m.estop_stops()},
          {"buses", buses}};
}

nlohmann::json ToJson(const msgs::CommandResult& m) {
  return {{"id", m.id()},
          {"kind", m.kind()},
          {"accepted", m.accepted()},
          {"reason", m.reason()},
          {"motion", m.motion()}};
}

template <class Message>
nlohmann::json Decode(std::span<const std::byte> data) {
  Message message;
  if (!msgs::DecodeCdr(data, message)) {
    return {{"error", "bytes do not decode as this schema"}};
  }
  return ToJson(message);
}

}  // namespace

std::optional<nlohmann::json> DecodeMessageJson(std::string_view schema_name,
                                                std::span<const std::byte> data) {
  if (schema_name == "ace::msgs::BallState") return Decode<msgs::BallState>(data);
  if (schema_name == "ace::msgs::BallContact") return Decode<msgs::BallContact>(data);
  if (schema_name == "ace::msgs::TruthBall") return Decode<msgs::TruthBall>(data);
  if (schema_name == "ace::msgs::TruthRobot") return Decode<msgs::TruthRobot>(data);
  if (schema_name == "ace::msgs::TruthEvent") return Decode<msgs::TruthEvent>(data);
  if (schema_name == "ace::msgs::BallPositionMeasurement")
    return Decode<msgs::BallPositionMeasurement>(data);
  if (schema_name == "ace::msgs::SpinMeasurement") return Decode<msgs::SpinMeasurement>(data);
  if (schema_name == "ace::msgs::TriangulatedBall") return Decode<msgs::TriangulatedBall>(data);
  if (schema_name == "ace::msgs::TrackedBall") return Decode<msgs::TrackedBall>(data);
  if (schema_name == "ace::msgs::FrameTiming") return Decode<msgs::FrameTiming>(data);
  if (schema_name == "ace::msgs::RobotState") return Decode<msgs::RobotState>(data);
  if (schema_name == "ace::msgs::CanDiagnostics") return Decode<msgs::CanDiagnostics>(data);
  if (schema_name == "ace::msgs::CommandResult") return Decode<msgs::CommandResult>(data);
  if (schema_name == "ace::msgs::GazeState") return Decode<msgs::GazeState>(data);
  if (schema_name == "ace::msgs::SpinEstimate") return Decode<msgs::SpinEstimate>(data);
  if (schema_name == "ace::msgs::SpinTiming") return Decode<msgs::SpinTiming>(data);
  return std::nullopt;
}

}  // namespace ace::tool
