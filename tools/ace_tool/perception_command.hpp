// `ace-tool replay perception --log IN.mcap --out OUT.mcap` and `ace-tool eval perception
// OUT.mcap`: the perception pipeline on recorded camera masks, and its errors against the
// simulator's truth (app/perception_replay.hpp).
#pragma once

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <set>

#include <nlohmann/json.hpp>

#include "ace/app/config.hpp"
#include "ace/app/perception_replay.hpp"

namespace ace::tool {

// {"count", "rms", "median", "p99"}, the values times `scale` (a unit's conversion).
nlohmann::json SummaryJson(const app::ErrorSummary& s, double scale);

// Replays and prints one JSON object: datagrams, frames, triangulation statuses, track updates
// and the assembler's refusals by reason.
int RunReplayPerception(const app::AceConfig& config, const std::filesystem::path& in,
                        const std::filesystem::path& out_file, const std::set<int>& dropped,
                        std::ostream& out);

// Prints one JSON object of errors (RMS, median, p99: of the points, of the tracked positions and
// velocities overall and at the hitting plane), the detection rate and the processing time per
// frame. Exit status 1 when nothing was detected.
int RunEvalPerception(const std::filesystem::path& replayed, double plane_x, double plane_band,
                      std::uint32_t converged_after, std::ostream& out);

}  // namespace ace::tool
