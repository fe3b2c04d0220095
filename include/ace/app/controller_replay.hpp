// ace-controller --mode replay: the controller's pipeline on a recorded sensor log, in one
// thread, on a simulated clock that the log's times drive. Every input of the log (the cameras'
// mask datagrams, the spin measurements) is handed over at its log time; between inputs the
// 1 kHz CAN cycle runs every deadline that falls before the next one, with the simulated drives
// on in-process buses, exactly as in sim mode. Nothing depends on the machine's clock or on
// thread scheduling, so the same log and configuration give the same output bit for bit
// (compare two with `ace-tool replay diff`). What runs today: perception (frame assembly, the
// ball pipeline), the gaze control (with daemon.gcs.ports set, as the daemon's gcs thread: the
// commands are computed and recorded, not sent) and the CAN cycle holding the robot (or arming
// it with daemon.arm_on_start); the spin estimation and the policy join as their issues land.
// docs/operations.md, "Replay".
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "ace/app/config.hpp"

namespace ace::app {

struct ControllerReplayReport {
  std::uint64_t datagrams = 0;
  std::uint64_t spin_measurements = 0;
  std::uint64_t frames = 0;        // frames the perception finished
  std::uint64_t points = 0;        // of them, triangulated
  std::uint64_t states = 0;        // tracked states
  std::uint64_t cycles = 0;        // CAN cycles run
  std::uint64_t gcs_commands = 0;  // all units'
  std::uint64_t recorded = 0;
  std::uint64_t dropped = 0;  // recorder queue overflows (none in a replay: drained each cycle)
  std::int64_t start_ns = 0;  // the simulated clock: the first input's log time
  std::int64_t end_ns = 0;    // and where it stopped (after the controlled stop)
  std::string fault;          // a bus's first fault, "" if none
};

// Replays `log` under `config` (whose daemon.mode is replay), recording to `record` if given:
// /robot/state, /diagnostics/can, /perception/ball_3d, /perception/ball_state and /gcs/<k>/state
// (with daemon.gcs.ports set), with the
// configuration as metadata. At the end of the log the robot is brought to its controlled stop
// as on SIGTERM. Throws std::runtime_error naming a file that cannot be read or written, or a
// log without camera masks.
ControllerReplayReport ReplayController(const AceConfig& config, const std::filesystem::path& log,
                                        const std::optional<std::filesystem::path>& record);

}  // namespace ace::app
