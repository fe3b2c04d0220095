// The perception replay and evaluation commands.
#include "perception_command.hpp"

#include <ostream>

#include <nlohmann/json.hpp>

#include "ace/app/perception_replay.hpp"

namespace ace::tool {

nlohmann::json SummaryJson(const app::ErrorSummary& s, double scale) {
  return {{"count", s.count},
          {"rms", s.rms * scale},
          {"median", s.median * scale},
          {"p99", s.p99 * scale}};
}

int RunReplayPerception(const app::AceConfig& config, const std::filesystem::path& in,
                        const std::filesystem::path& out_file, const std::set<int>& dropped,
                        std::ostream& out) {
  const app::PerceptionReplayReport r = app::ReplayPerception(in, out_file, config, dropped);
  nlohmann::json statuses;
  for (int i = 0; i < perception::kTriangulationStatusCount; ++i) {
    statuses[perception::ToString(static_cast<perception::TriangulationStatus>(i))] =
        r.pipeline.by_status[i];
  }
  nlohmann::json updates;
  for (int i = 0; i < perception::kTrackUpdateCount; ++i)
    updates[perception::ToString(static_cast<perception::TrackUpdate>(i))] = r.track_updates[i];
  nlohmann::json decode_errors;
  for (int i = 1; i < perception::kMaskPacketErrorCount; ++i) {
    decode_errors[perception::ToString(static_cast<perception::MaskPacketError>(i))] =
        r.assembly.decode_errors[i];
  }
  const perception::FrameAssemblerCounts& a = r.assembly;
  nlohmann::json j = {
      {"log", in.string()},
      {"out", out_file.string()},
      {"datagrams", r.datagrams},
      {"dropped_datagrams", r.dropped_datagrams},
      {"spin_measurements", r.spin_measurements},
      {"frames", r.pipeline.frames},
      {"acquisitions", r.pipeline.acquisitions},
      {"triangulation", statuses},
      {"track_updates", updates},
      {"assembly",
       {{"frames", a.frames},
        {"incomplete_frames", a.incomplete_frames},
        {"sparse_frames", a.sparse_frames},
        {"evicted_frames", a.evicted_frames},
        {"dropped_frames", a.dropped_frames},
        {"late", a.late},
        {"duplicate", a.duplicate},
        {"unknown_camera", a.unknown_camera},
        {"header_mismatch", a.header_mismatch},
        {"bad_reassembly", a.bad_reassembly},
        {"too_large", a.too_large},
        {"out_of_window", a.out_of_window},
        {"decode_errors", decode_errors}}},
  };
  out << j.dump() << '\n';
  return 0;
}

int RunEvalPerception(const std::filesystem::path& replayed, double plane_x, double plane_band,
                      std::uint32_t converged_after, std::ostream& out) {
  const app::PerceptionEvaluation e =
      app::EvaluatePerception(replayed, plane_x, plane_band, converged_after);
  const double rate = e.frames_in_view > 0 ? static_cast<double>(e.frames_detected) /
                                                 static_cast<double>(e.frames_in_view)
                                           : 0.0;
  nlohmann::json j = {
      {"file", replayed.string()},
      {"point_error_mm", SummaryJson(e.point_error, 1e3)},
      {"position_error_mm", SummaryJson(e.position_error, 1e3)},
      {"velocity_error_m_s", SummaryJson(e.velocity_error, 1.0)},
      {"hitting_plane",
       {{"x", plane_x},
        {"band", plane_band},
        {"converged_after", converged_after},
        {"position_error_mm", SummaryJson(e.plane_position_error, 1e3)},
        {"velocity_error_m_s", SummaryJson(e.plane_velocity_error, 1.0)}}},
      {"frames_in_view", e.frames_in_view},
      {"frames_detected", e.frames_detected},
      {"detection_rate", rate},
      {"processing_us", SummaryJson(e.processing, 1e6)},
  };
  out << j.dump() << '\n';
  return e.frames_detected > 0 ? 0 : 1;
}

}  // namespace ace::tool
