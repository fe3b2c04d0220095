// The perception pipeline on a recorded log (issue 4, deliverable 8): `ace-tool replay
// perception` runs the cameras' recorded mask datagrams through frame assembly and the ball
// pipeline, exactly as they arrived, and writes the triangulated points and the tracked states;
// `ace-tool eval perception` measures them against the simulator's truth. docs/perception.md,
// "Replay and evaluation", gives the channels and the measures.
#pragma once

#include <cstdint>
#include <filesystem>
#include <set>
#include <string_view>
#include <vector>

#include "ace/app/config.hpp"
#include "ace/app/perception_stage.hpp"
#include "ace/perception/ball_pipeline.hpp"
#include "ace/perception/frame_assembler.hpp"

namespace ace::app {

struct PerceptionReplayReport {
  std::uint64_t datagrams = 0;          // replayed
  std::uint64_t dropped_datagrams = 0;  // of the cameras left out
  std::uint64_t spin_measurements = 0;
  perception::FrameAssemblerCounts assembly;
  perception::BallPipelineCounts pipeline;
  std::uint64_t track_updates[perception::kTrackUpdateCount] = {};
};

// Reads `in` (the masks on /camera/<id>/mask, the spin on /sensors/spin, both in arrival order,
// i.e. by log time; /truth/ball copied through for the evaluation) and writes `out`:
// /perception/ball_3d and /perception/ball_state (bit for bit the same on every replay) and
// /perception/timing (wall time per frame). The rig is `config.perception.calibration`; the
// datagrams of the cameras in `dropped` (ids) are left out, as if those cameras had failed.
// Throws std::runtime_error naming a file that cannot be read or written, or a log without
// masks.
PerceptionReplayReport ReplayPerception(const std::filesystem::path& in,
                                        const std::filesystem::path& out, const AceConfig& config,
                                        const std::set<int>& dropped = {});

struct ErrorSummary {
  std::uint64_t count = 0;
  double rms = 0.0;
  double median = 0.0;
  double p99 = 0.0;
};
ErrorSummary Summarise(std::vector<double> errors);

struct PerceptionEvaluation {
  ErrorSummary point_error;           // |ball_3d - truth p| [m]
  ErrorSummary position_error;        // |ball_state p - truth p| of converged updated states [m]
  ErrorSummary velocity_error;        // |ball_state v - truth v| of the same [m/s]
  ErrorSummary plane_position_error;  // the same within `plane_band` of the hitting plane, for
  ErrorSummary plane_velocity_error;  // the incoming ball (truth v_x < 0)
  std::uint64_t frames_in_view = 0;   // triggers with the ball in flight inside the volume
  std::uint64_t frames_detected = 0;  // of them, with a triangulated point
  ErrorSummary processing;            // per frame [s]
};

// Compares a replay's output with the truth it carries. Tracked states count once their track
// has `converged_after` points (a track starts with no velocity) and their frame's point was
// taken (update "updated"). `plane_x` is the robot's hitting plane (x, [m]); states within
// `plane_band` of it in x, of a ball coming towards the robot, count for the plane's errors.
// Throws std::runtime_error for a file without /truth/ball or /perception channels.
PerceptionEvaluation EvaluatePerception(const std::filesystem::path& replayed, double plane_x,
                                        double plane_band, std::uint32_t converged_after = 10);

}  // namespace ace::app
