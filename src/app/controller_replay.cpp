#include "ace/app/controller_replay.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ace/app/can_cycle.hpp"
#include "ace/app/controller_recorder.hpp"
#include "ace/app/gcs_stage.hpp"
#include "ace/app/perception_stage.hpp"
#include "ace/core/clock.hpp"
#include "ace/core/periodic_timer.hpp"

namespace ace::app {
namespace {

// The controlled stop at the end of the log gets this long (simulated) before giving up.
constexpr std::int64_t kStopTimeoutNs = 10'000'000'000;

}  // namespace

ControllerReplayReport ReplayController(const AceConfig& config, const std::filesystem::path& log,
                                        const std::optional<std::filesystem::path>& record) {
  const PerceptionInputs inputs = ReadPerceptionInputs(log);
  ControllerReplayReport report;
  report.datagrams = inputs.datagrams;
  report.spin_measurements = inputs.spin_measurements;
  report.start_ns = static_cast<std::int64_t>(inputs.inputs.front().log_time);

  core::SimulatedClock clock(report.start_ns);
  CanCycle cycle(config, clock);
  // The gaze control runs as the daemon's would with daemon.gcs.ports set; nothing is sent.
  std::unique_ptr<GcsStage> gcs;
  if (!config.daemon.gcs_ports.empty()) gcs = std::make_unique<GcsStage>(config);
  std::unique_ptr<ControllerRecorder> recorder;
  if (record) {
    recorder = std::make_unique<ControllerRecorder>(
        *record, config.log, config.resolved_yaml, cycle.bus_names(),
        gcs ? gcs->unit_names() : std::vector<std::string>{},
        /*wall_timing=*/false);
  }
  cycle.EnableRecording(recorder != nullptr);

  PerceptionStage perception(config, [&](const PerceptionOutput& o) {
    ++report.frames;
    if (o.result.status == perception::TriangulationStatus::kOk) ++report.points;
    if (o.tracking) ++report.states;
    if (recorder) recorder->Record(o);
    if (gcs) gcs->SetTrack(perception.tracker().Snapshot());
  });

  const std::int64_t period = std::llround(config.daemon.cycle * 1e9);
  core::PeriodicTimer timer(clock, period, report.start_ns + period);
  // The gaze control's deadlines, every one run and stamped with its deadline (a cycle may have
  // slept past one: see below; the gcs thread would have run then).
  std::int64_t gcs_deadline =
      gcs ? report.start_ns + gcs->period_ns() : std::numeric_limits<std::int64_t>::max();
  // The CAN cycle or the gaze control, whichever is due first; at the same deadline the gaze
  // control.
  const auto run_next = [&] {
    if (gcs_deadline <= timer.NextDeadlineNs()) {
      if (clock.NowNs() < gcs_deadline) clock.AdvanceTo(gcs_deadline);
      for (const GcsCommandSample& c : gcs->Step(gcs_deadline)) {
        ++report.gcs_commands;
        if (recorder) recorder->Record(c);
      }
      gcs_deadline += gcs->period_ns();
      return;
    }
    cycle.Run(timer.WaitNext());
    if (recorder) recorder->Drain(cycle);
  };
  // Every deadline up to `t`, then the clock to `t` (a cycle may have slept past it: sim mode's
  // drives answer half a cycle after the deadline; a deadline a cycle slept past is skipped and
  // counted, as on the machine's clock).
  const auto run_until = [&](std::int64_t t) {
    while (std::min(timer.NextDeadlineNs(), gcs_deadline) <= t)
      run_next();
    if (clock.NowNs() < t) clock.AdvanceTo(t);
  };

  for (const PerceptionInput& input : inputs.inputs) {
    const auto now = static_cast<std::int64_t>(input.log_time);
    run_until(now);
    if (input.kind == PerceptionInput::Kind::kSpin) {
      perception.SetSpin(input.w, now);
    } else {
      perception.Push(input.bytes, now);
    }
  }
  const std::int64_t last = static_cast<std::int64_t>(inputs.inputs.back().log_time);
  run_until(last + config.perception.deadline_ns);
  perception.Flush(last);

  cycle.RequestShutdown();
  const std::int64_t give_up = clock.NowNs() + kStopTimeoutNs;
  while (!cycle.shutdown_done() && clock.NowNs() < give_up)
    run_next();

  for (std::size_t b = 0; b < cycle.buses() && report.fault.empty(); ++b) {
    const io::Cia402Fault f = cycle.bus_fault(b);
    if (f.kind != io::Cia402FaultKind::kNone) {
      report.fault = cycle.master(b).options().bus_name + ": " + io::ToString(f.kind);
    }
  }
  report.cycles = static_cast<std::uint64_t>(timer.cycles_run());
  report.end_ns = clock.NowNs();
  report.dropped = cycle.dropped();
  if (recorder) {
    recorder->Close();
    report.recorded = recorder->written();
  }
  return report;
}

}  // namespace ace::app
