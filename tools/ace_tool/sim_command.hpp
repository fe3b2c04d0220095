// The simulator's commands (docs/simulation.md, "Tools"):
//   sim shots --n N [--seed S]   initial states sampled as the simulator samples them
//                                (docs/shots.md), printed as a shot CSV that ReadShotsCsv reads
//   sim run --shots N --out FILE [--robot hold|scripted]   N episodes recorded to MCAP
//   sim stats FILE               outcomes and measured sensor statistics of a recorded run
#pragma once

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "ace/app/config.hpp"

namespace ace::tool {

// Samples `count` initial states with sim.seed (or `seed`) and prints them. Returns the exit
// status.
int RunSimShots(const app::AceConfig& config, std::size_t count, std::optional<std::uint64_t> seed,
                std::ostream& out);

// Plays `count` episodes with the robot `robot` ("hold" or "scripted") and records them to
// `output`; the seed is the configuration's sim.seed (main applies --seed as an override, so
// the log records it). Prints the outcome counts and the speed. Returns the exit status.
// `render` names sensors rendered and recorded besides the measurements: "cameras".
int RunSimRun(const app::AceConfig& config, std::size_t count, const std::string& robot,
              const std::filesystem::path& output, const std::vector<std::string>& render,
              std::ostream& out);

// Prints the statistics of a log written by RunSimRun next to its recorded configuration.
int RunSimStats(const std::filesystem::path& log, std::ostream& out);

}  // namespace ace::tool
