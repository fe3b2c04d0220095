// Spin estimation on a recorded log (issue 5, deliverable 7): `ace-tool replay spin` cuts each GCS
// unit's recorded events (/gcs/<k>/events) into CMax windows, gives each event the ray of the
// unit's virtual camera at its time (the mirrors as /gcs/<k>/state recorded them), takes the
// ball's centre from a tracker on /sensors/ball_position, starts CMax from the view's previous
// estimate or the fast estimate (/sensors/spin: the simulator's spin sensor model stands in for
// the CNN, which is a later issue), fuses the views and feeds the fused spin back to the
// tracker; `ace-tool eval spin` measures the estimates against /truth/ball. docs/spin.md,
// "Replay and evaluation".
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "ace/app/config.hpp"
#include "ace/app/perception_replay.hpp"
#include "ace/spin/evt3.hpp"

namespace ace::app {

inline constexpr std::string_view kSpinFusedTopic = "/spin/fused";
inline constexpr std::string_view kSpinTimingTopic = "/spin/timing";
std::string SpinViewTopic(std::size_t view);  // "/spin/view/<k>"
inline constexpr std::uint8_t kFusedSpinView = 255;

struct SpinReplayReport {
  std::size_t units = 0;      // views with events in the log
  std::uint64_t events = 0;   // decoded, every view's
  std::uint64_t windows = 0;  // every view's
  std::uint64_t fused = 0;    // fused outputs written
  std::uint64_t fused_valid = 0;
  std::uint64_t skipped = 0;  // window periods skipped at an episode's start (the pause, two balls)
  // Per window: "ok", "no_track" (no track, or the unit not following it), "no_start" (neither
  // a previous estimate nor a fast one fresh enough), or CMax's status (cmax.hpp).
  std::map<std::string, std::uint64_t> statuses;
  std::vector<spin::Evt3Counters> decoding;  // per view
};

// Reads `in` in its file's order, which the simulator's logs keep in log time (the units of
// `config.gaze`; their events, commands, the positions and the fast spin) and writes `out`:
// /spin/view/<k> per window and view, /spin/fused once per window period, both reproduced bit for
// bit; /spin/timing (wall time per window); /truth/ball, /truth/events and /gcs/<k>/state copied
// through for the evaluation. Throws std::runtime_error naming a file that cannot be read or
// written, or a log without GCS events.
SpinReplayReport ReplaySpin(const std::filesystem::path& in, const std::filesystem::path& out,
                            const AceConfig& config);

struct SpinErrors {
  std::uint64_t estimates = 0;   // with an estimate ("ok")
  ErrorSummary magnitude;        // | |w| - |w_true| | / |w_true| [%]
  ErrorSummary axis;             // angle between w and w_true [deg]
  std::uint64_t straddling = 0;  // estimates left out: their window holds a contact (two spins)
  std::uint64_t slow = 0;        // estimates left out: the true spin under min_spin, or the
                                 // ball not in flight
  std::uint64_t no_truth = 0;    // estimates left out: no truth within 1 ms of t_ref
};

struct SpinEvaluation {
  std::vector<SpinErrors> views;
  SpinErrors fused;
  std::map<std::string, std::uint64_t> statuses;  // of the views' windows
  // From a window's end to its estimate: the wait for its inputs (the log's clock) plus the
  // work's wall time [s].
  ErrorSummary latency;
  ErrorSummary processing;  // wall time per window [s]
  ErrorSummary centre;      // the ball's centre CMax took, from the truth's, at its estimates [m]
  std::vector<ErrorSummary> tracking;        // per unit: the true ball's distance from the crop
                                             // centre at its commands while following it [px]
  std::vector<double> tracking_within_20px;  // of those, the fraction within 20 px (NaN: none)
};

// Compares a replay's output with the truth it carries. Errors count estimates whose window has
// no contact inside and whose true spin at the reference time is at least `min_spin` [rad/s].
// Throws std::runtime_error for a file without /truth/ball or /spin channels.
SpinEvaluation EvaluateSpin(const std::filesystem::path& replayed, double min_spin);

}  // namespace ace::app
