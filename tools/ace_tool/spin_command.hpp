// `ace-tool replay spin --log IN.mcap --out OUT.mcap` and `ace-tool eval spin OUT.mcap`: spin
// estimation on recorded GCS events, and its errors against the simulator's truth
// (app/spin_replay.hpp); `ace-tool eval gaze LOG`: the gaze commands' aim (app/gcs_stage.hpp).
#pragma once

#include <filesystem>
#include <iosfwd>

#include "ace/app/config.hpp"

namespace ace::tool {

// Replays and prints one JSON object: views, events, windows by status, fused outputs, and each
// view's decoder counters. Exit status 1 when no window gave an estimate.
int RunReplaySpin(const app::AceConfig& config, const std::filesystem::path& in,
                  const std::filesystem::path& out_file, std::ostream& out);

// Prints one JSON object: per view and fused, the magnitude error [%] and axis error [deg]
// (count, RMS, median, p99) of the estimates, how many were left out and why; the windows by
// status; the latency from a window's end to its estimate and the processing time [ms]; each
// unit's tracking error [px] and the fraction within 20 px. Exit status 1 without an estimate.
int RunEvalSpin(const std::filesystem::path& replayed, double min_spin_rps, std::ostream& out);

// `ace-tool eval gaze LOG [--truth IN]` (app::EvaluateGaze, the units of config.gaze; the truth
// from IN, by default LOG itself): per unit, its commands,
// those following a track, the true ball's distance from the crop centre through the commanded
// mirrors one lag later [px] and the fraction within 20 px. Exit status 1 without a tracking
// command scored.
int RunEvalGaze(const app::AceConfig& config, const std::filesystem::path& log,
                const std::filesystem::path& truth, std::ostream& out);

}  // namespace ace::tool
