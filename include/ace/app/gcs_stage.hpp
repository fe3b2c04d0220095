// The gaze control in the controller (issue 5, deliverable 3): at each tick the newest track the
// perception published goes into the stage's own tracker (used for predictions only, so the
// perception's is never shared across threads), and each unit's GazeController turns it into
// its command. The caller sends the commands (the UDP link, daemon.gcs) and records them as
// `/gcs/<k>/state`. The daemon's gcs thread runs it at gcs.rate_hz, replay mode on the log's
// simulated clock. docs/spin.md, "Gaze control in the controller".
#pragma once

#include <GazeState.h>

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "ace/app/config.hpp"
#include "ace/app/perception_replay.hpp"
#include "ace/perception/ball_tracker.hpp"
#include "ace/spin/gaze.hpp"

namespace ace::app {

// One unit's command, as it crosses from the gcs thread to the recorder.
struct GcsCommandSample {
  std::int64_t stamp_ns = 0;  // when it was computed and sent (process clock)
  std::uint8_t unit = 0;      // index in gcs.units
  spin::GazeCommand command;
};

// `/gcs/<k>/state` of a command the controller sent. Where the mirrors and lens really were, the
// ball's distance from the crop centre and its blur are not known to the controller: NaN.
msgs::GazeState ToGazeStateMessage(const GcsCommandSample& sample, const std::string& name);

class GcsStage {
 public:
  explicit GcsStage(const AceConfig& config);

  // The perception's newest track; until the first, and while it has none, the units look at
  // gcs.home_point.
  void SetTrack(const perception::TrackSnapshot& track) { tracker_.Restore(track); }
  // Every unit's command at now_ns, in unit order; valid until the next Step. Does not allocate.
  std::span<const GcsCommandSample> Step(std::int64_t now_ns);

  std::size_t units() const { return controllers_.size(); }
  std::vector<std::string> unit_names() const;  // gcs.units' names, in its order
  // Commands so far that followed a track, all units'.
  std::uint64_t tracking_commands() const;
  const spin::GazeController& controller(std::size_t unit) const { return controllers_[unit]; }
  std::int64_t period_ns() const { return period_ns_; }

 private:
  perception::BallTracker tracker_;
  std::vector<spin::GazeController> controllers_;
  std::vector<GcsCommandSample> commands_;
  std::int64_t period_ns_;
};

// How well a log's gaze commands aimed (`ace-tool eval gaze`): for each unit's commands that
// follow a track within the mirrors' range, the true ball (/truth/ball, between its 1 ms samples)
// one mirror lag after the command, seen through the commanded mirrors, and its distance from the
// crop centre. That is the controller's own share of the tracking error (its prediction), without
// the actuators' dynamics, which only the simulator's units (`sim run --render events`) add.
struct GazeUnitEvaluation {
  std::string name;
  std::uint64_t commands = 0;
  std::uint64_t tracking = 0;       // of them, following a track
  std::uint64_t out_of_limits = 0;  // of those, with a mirror at its limit (not scored)
  ErrorSummary aim_px;              // of the others with truth around them
  double within_20px = 0.0;         // fraction of aim_px's (NaN: none)
};
// The commands from `log`, the truth from `truth` (the same file for the daemon's sim-mode log;
// the input log for replay mode's output, which has none). Throws std::runtime_error for a file
// without /gcs/<k>/state or /truth/ball.
std::vector<GazeUnitEvaluation> EvaluateGaze(const std::filesystem::path& log,
                                             const std::filesystem::path& truth,
                                             const spin::GazeConfig& gaze);

}  // namespace ace::app
