// The spin replay and evaluation commands.
#include "spin_command.hpp"

#include <numbers>
#include <ostream>

#include <nlohmann/json.hpp>

#include "ace/app/gcs_stage.hpp"
#include "ace/app/spin_replay.hpp"
#include "perception_command.hpp"

namespace ace::tool {
namespace {

nlohmann::json CountersJson(const spin::Evt3Counters& c) {
  return {{"words", c.words},
          {"events", c.events},
          {"unknown_words", c.unknown_words},
          {"time_regressions", c.time_regressions},
          {"time_jumps", c.time_jumps},
          {"truncated_bytes", c.truncated_bytes},
          {"dropped_before_time", c.dropped_before_time},
          {"dropped_outside_sensor", c.dropped_outside_sensor},
          {"dropped_behind_time", c.dropped_behind_time},
          {"repaired", c.Repaired()}};
}

nlohmann::json ErrorsJson(const app::SpinErrors& e) {
  return {{"estimates", e.estimates},
          {"magnitude_error_pct", SummaryJson(e.magnitude, 1.0)},
          {"axis_error_deg", SummaryJson(e.axis, 1.0)},
          {"left_out_across_contact", e.straddling},
          {"left_out_slow", e.slow},
          {"left_out_no_truth", e.no_truth}};
}

}  // namespace

int RunReplaySpin(const app::AceConfig& config, const std::filesystem::path& in,
                  const std::filesystem::path& out_file, std::ostream& out) {
  const app::SpinReplayReport r = app::ReplaySpin(in, out_file, config);
  nlohmann::json decoding = nlohmann::json::array();
  for (const spin::Evt3Counters& c : r.decoding)
    decoding.push_back(CountersJson(c));
  const nlohmann::json j = {{"log", in.string()},
                            {"out", out_file.string()},
                            {"views", r.units},
                            {"events", r.events},
                            {"windows", r.windows},
                            {"statuses", r.statuses},
                            {"skipped_at_episode_starts", r.skipped},
                            {"fused", r.fused},
                            {"fused_valid", r.fused_valid},
                            {"decoding", decoding}};
  out << j.dump() << '\n';
  const auto ok = r.statuses.find("ok");
  return ok != r.statuses.end() && ok->second > 0 ? 0 : 1;
}

int RunEvalSpin(const std::filesystem::path& replayed, double min_spin_rps, std::ostream& out) {
  const app::SpinEvaluation e = app::EvaluateSpin(replayed, min_spin_rps * 2.0 * std::numbers::pi);
  nlohmann::json views = nlohmann::json::array();
  for (const app::SpinErrors& v : e.views)
    views.push_back(ErrorsJson(v));
  nlohmann::json tracking = nlohmann::json::array();
  for (std::size_t k = 0; k < e.tracking.size(); ++k) {
    tracking.push_back({{"error_px", SummaryJson(e.tracking[k], 1.0)},
                        {"within_20px", e.tracking_within_20px[k]}});
  }
  const nlohmann::json j = {{"file", replayed.string()},
                            {"min_spin_rps", min_spin_rps},
                            {"views", views},
                            {"fused", ErrorsJson(e.fused)},
                            {"statuses", e.statuses},
                            {"latency_ms", SummaryJson(e.latency, 1e3)},
                            {"ball_centre_error_mm", SummaryJson(e.centre, 1e3)},
                            {"processing_ms", SummaryJson(e.processing, 1e3)},
                            {"gcs_tracking", tracking}};
  out << j.dump() << '\n';
  std::uint64_t estimates = e.fused.estimates;
  for (const app::SpinErrors& v : e.views)
    estimates += v.estimates;
  return estimates > 0 ? 0 : 1;
}

int RunEvalGaze(const app::AceConfig& config, const std::filesystem::path& log,
                const std::filesystem::path& truth, std::ostream& out) {
  const std::vector<app::GazeUnitEvaluation> units = app::EvaluateGaze(log, truth, config.gaze);
  nlohmann::json j = {{"file", log.string()}, {"units", nlohmann::json::array()}};
  std::uint64_t scored = 0;
  for (const app::GazeUnitEvaluation& u : units) {
    j["units"].push_back({{"name", u.name},
                          {"commands", u.commands},
                          {"tracking", u.tracking},
                          {"out_of_limits", u.out_of_limits},
                          {"aim_error_px", SummaryJson(u.aim_px, 1.0)},
                          {"within_20px", u.within_20px}});
    scored += u.aim_px.count;
  }
  out << j.dump() << '\n';
  return scored > 0 ? 0 : 1;
}

}  // namespace ace::tool
