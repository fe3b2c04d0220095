#include "ace/app/daemon.hpp"

#include <cstdio>
#include <mutex>

#include "ace/core/periodic_timer.hpp"
#include "ace/core/realtime.hpp"

namespace ace::app {
namespace {

constexpr std::size_t kCanStackPrefault = 256 * 1024;

std::mutex warnings_mutex;  // start-up only: threads append their set-up failures

std::int64_t Ns(double seconds) {
  return std::llround(seconds * 1e9);
}

}  // namespace

Daemon::Daemon(const AceConfig& config, DaemonOptions options, core::Clock& clock)
    : config_(config),
      options_(std::move(options)),
      clock_(&clock),
      cycle_(std::make_unique<CanCycle>(config_, clock)),
      supervisor_(Ns(config.daemon.stale_after)),
      perception_samples_(config.daemon.recorder_queue),
      datagram_samples_(options_.record ? config.daemon.recorder_queue : 1),  // 1.5 kB a slot
      gcs_samples_(config.daemon.recorder_queue),
      court_truth_(config.daemon.recorder_queue) {
  if (!config_.daemon.gcs_ports.empty()) {
    gcs_ = std::make_unique<GcsStage>(config_);
    for (std::size_t k = 0; k < gcs_->units(); ++k) {
      gcs_senders_.push_back(std::make_unique<spin::GcsCommandSender>(config_.daemon.gcs_address,
                                                                      config_.daemon.gcs_ports[k]));
    }
  }
  if (options_.record) {
    recorder_ = std::make_unique<ControllerRecorder>(
        *options_.record, config_.log, config_.resolved_yaml, cycle_->bus_names(),
        gcs_ ? gcs_->unit_names() : std::vector<std::string>{},
        /*wall_timing=*/true);
  }
  if (config_.daemon.telemetry) {
    telemetry_ = std::make_unique<ControllerTelemetry>(config_.daemon.telemetry_domain, *cycle_,
                                                       cycle_->bus_names());
  }
  if (!config_.daemon.perception_ports.empty()) {
    perception::MaskReceiverSettings receiving;
    receiving.address = config_.daemon.perception_address;
    receiving.ports = config_.daemon.perception_ports;
    receiver_ = std::make_unique<perception::MaskReceiver>(receiving);
    perception_ = std::make_unique<PerceptionStage>(config_, [this](const PerceptionOutput& o) {
      ++frames_;
      if (o.result.status == perception::TriangulationStatus::kOk) ++points_;
      if (recorder_ && !perception_samples_.TryPush(o)) {
        queue_drops_.fetch_add(1, std::memory_order_relaxed);
      }
      latest_ball_.Write(o);
      if (gcs_) {
        gcs_track_.Back() = perception_->tracker().Snapshot();
        gcs_track_.Publish();
      }
    });
    if (recorder_) {
      // Every datagram as it arrived, so that the session replays (--mode replay --log).
      perception_->SetDatagramTap([this](std::span<const std::uint8_t> d, std::int64_t now) {
        ReceivedDatagram& r = received_;
        if (d.size() > r.bytes.size()) {
          queue_drops_.fetch_add(1, std::memory_order_relaxed);
          return;
        }
        r.arrival_ns = now;
        r.size = static_cast<std::uint16_t>(d.size());
        std::copy(d.begin(), d.end(), r.bytes.begin());
        if (!datagram_samples_.TryPush(r)) queue_drops_.fetch_add(1, std::memory_order_relaxed);
      });
    }
    if (telemetry_) telemetry_->SetBallSource(&latest_ball_);
    if (config_.daemon.court)
      court_ = std::make_unique<SimCourt>(config_, receiver_->ports(), clock);
    if (court_ && recorder_) {
      court_->SetTruthSink([this](const CourtTruth& t) {
        if (!court_truth_.TryPush(t)) queue_drops_.fetch_add(1, std::memory_order_relaxed);
      });
    }
  }
  cycle_->EnableRecording(recorder_ != nullptr);
  can_heartbeat_ = &supervisor_.Register("can");
  if (recorder_) recorder_heartbeat_ = &supervisor_.Register("recorder");
  if (telemetry_) telemetry_heartbeat_ = &supervisor_.Register("telemetry");
  if (perception_) perception_heartbeat_ = &supervisor_.Register("perception");
  if (gcs_) gcs_heartbeat_ = &supervisor_.Register("gcs");
  if (court_) court_heartbeat_ = &supervisor_.Register("court");
}

std::vector<std::uint16_t> Daemon::perception_ports() const {
  return receiver_ ? receiver_->ports() : std::vector<std::uint16_t>{};
}

Daemon::~Daemon() {
  RequestStop();
  for (std::thread& t : threads_) {
    if (t.joinable()) t.join();
  }
}

std::vector<std::string> Daemon::Start() {
  if (config_.daemon.lock_memory) {
    const core::RealtimeResult locked = core::LockMemory();
    if (!locked.ok) warnings_.push_back(locked.message);
  }
  auto set_up = [this](const char* name, const ThreadConfig& t, std::size_t prefault) {
    core::NameCurrentThread(std::string("ace-") + name);
    std::vector<std::string> failed;
    const core::RealtimeResult priority = core::SetCurrentThreadPriority(t.priority);
    if (!priority.ok) failed.push_back(std::string(name) + " thread: " + priority.message);
    const core::RealtimeResult pinned = core::PinCurrentThread(t.cpus);
    if (!pinned.ok) failed.push_back(std::string(name) + " thread: " + pinned.message);
    if (prefault > 0) core::PrefaultStack(prefault);
    {
      const std::lock_guard<std::mutex> lock(warnings_mutex);
      warnings_.insert(warnings_.end(), failed.begin(), failed.end());
    }
    threads_set_up_.fetch_add(1, std::memory_order_acq_rel);
  };
  const DaemonConfig& d = config_.daemon;
  int expected = 0;
  // One thread per job: set up (name, priority, CPUs, stack), then its loop.
  const auto spawn = [&](const char* name, const ThreadConfig& t, std::size_t prefault,
                         void (Daemon::*loop)()) {
    ++expected;
    threads_.emplace_back([this, set_up, name, &t, prefault, loop] {
      set_up(name, t, prefault);
      (this->*loop)();
    });
  };
  spawn("can", d.can_thread, kCanStackPrefault, &Daemon::CanThread);
  spawn("supervisor", d.supervisor_thread, 0, &Daemon::SupervisorThread);
  if (recorder_) spawn("recorder", d.recorder_thread, 0, &Daemon::RecorderThread);
  if (telemetry_) spawn("telemetry", d.telemetry_thread, 0, &Daemon::TelemetryThread);
  if (perception_) spawn("perception", d.perception_thread, 0, &Daemon::PerceptionThread);
  if (court_) spawn("court", d.court_thread, 0, &Daemon::CourtThread);
  if (gcs_) spawn("gcs", d.gcs_thread, 0, &Daemon::GcsThread);
  while (threads_set_up_.load(std::memory_order_acquire) < expected)
    std::this_thread::yield();
  const std::lock_guard<std::mutex> lock(warnings_mutex);
  return warnings_;
}

void Daemon::RequestStop() {
  stop_requested_.store(true, std::memory_order_release);
}

void Daemon::CanThread() {
  const std::int64_t period = Ns(config_.daemon.cycle);
  core::PeriodicTimer timer(*clock_, period, clock_->NowNs() + period);
  bool stop_sent = false;
  bool was_running = false;
  for (;;) {
    const core::PeriodicTick tick = timer.WaitNext();
    can_heartbeat_->Beat(tick.wake_ns);
    if (!stop_sent && stop_requested_.load(std::memory_order_acquire)) {
      cycle_->RequestShutdown();
      stop_sent = true;
    }
    cycle_->Run(tick);
    bool all_running = true;
    bool start_up_fault = false;
    for (std::size_t b = 0; b < cycle_->buses(); ++b) {
      const io::Cia402Phase phase = cycle_->master(b).phase();
      all_running = all_running && phase == io::Cia402Phase::kRunning;
      start_up_fault = start_up_fault || (phase == io::Cia402Phase::kFault && !was_running);
    }
    if (all_running && !was_running) {
      was_running = true;
      ready_.store(true, std::memory_order_release);
    }
    if (start_up_fault) {
      summary_.startup_failed = true;
      break;
    }
    if (cycle_->shutdown_done()) break;
  }
  summary_.cycles = static_cast<std::uint64_t>(timer.cycles_run());
  summary_.missed_cycles = static_cast<std::uint64_t>(timer.missed_total());
  can_done_.store(true, std::memory_order_release);
}

void Daemon::PerceptionThread() {
  // Waits at most a millisecond for datagrams, so that a frame missing a camera is finished at
  // its deadline (1 ms by default) even when nothing else arrives.
  constexpr int kWaitMs = 1;
  constexpr int kFinalPasses = 16;  // of up to max_batches x batch datagrams per socket each
  for (;;) {
    // (sim mode's court may send until it sees the stop: its datagrams are read too)
    const bool last = can_done_.load(std::memory_order_acquire) &&
                      (!court_ || court_done_.load(std::memory_order_acquire));
    receiver_->Wait(kWaitMs);
    const std::int64_t now = clock_->NowNs();
    perception_heartbeat_->Beat(now);
    perception_->Receive(*receiver_, now);
    if (last) {
      // Stopping loses nothing that arrived: what the sockets hold (a bounded number of passes:
      // cameras that go on sending must not keep the process from ending), then the frames
      // still waiting for a camera, finished as at their deadline.
      for (int pass = 0; pass < kFinalPasses && receiver_->Wait(0); ++pass)
        perception_->Receive(*receiver_, clock_->NowNs());
      perception_->Flush(clock_->NowNs());
      break;
    }
  }
  perception_done_.store(true, std::memory_order_release);
}

void Daemon::GcsThread() {
  core::PeriodicTimer timer(*clock_, gcs_->period_ns(), clock_->NowNs() + gcs_->period_ns());
  for (;;) {
    const core::PeriodicTick tick = timer.WaitNext();
    gcs_heartbeat_->Beat(tick.wake_ns);
    if (gcs_track_.Take()) gcs_->SetTrack(gcs_track_.Front());
    const std::int64_t now = clock_->NowNs();
    for (const GcsCommandSample& c : gcs_->Step(now)) {
      gcs_senders_[c.unit]->Send(c.command, c.unit, now);
      if (recorder_ && !gcs_samples_.TryPush(c))
        queue_drops_.fetch_add(1, std::memory_order_relaxed);
    }
    // The units hold their last command once the link goes quiet (gcs.command_timeout).
    if (can_done_.load(std::memory_order_acquire)) break;
  }
  gcs_done_.store(true, std::memory_order_release);
}

void Daemon::CourtThread() {
  try {
    // Also on the CAN thread's end: a failed start-up ends the daemon without a stop request.
    court_->Run(
        [this] {
          return stop_requested_.load(std::memory_order_acquire) ||
                 can_done_.load(std::memory_order_acquire);
        },
        [this](std::int64_t now) { court_heartbeat_->Beat(now); });
  } catch (const std::exception& e) {
    // The simulated court is not worth the (simulated) robot: say so, and go on without balls.
    std::fprintf(stderr, "ace-controller: sim court stopped: %s\n", e.what());
  }
  court_heartbeat_->Retire();
  court_done_.store(true, std::memory_order_release);
}

void Daemon::RecorderThread() {
  const std::int64_t period = 5 * core::kNsPerMs;
  bool failed = false;
  for (;;) {
    recorder_heartbeat_->Beat(clock_->NowNs());
    // The last drain comes once the CAN thread and every thread that feeds the recorder have
    // ended (the perception's last frames come after the CAN thread's end).
    const bool last = can_done_.load(std::memory_order_acquire) &&
                      (!perception_ || perception_done_.load(std::memory_order_acquire)) &&
                      (!gcs_ || gcs_done_.load(std::memory_order_acquire)) &&
                      (!court_ || court_done_.load(std::memory_order_acquire));
    PerceptionOutput o;
    GcsCommandSample g;
    static thread_local ReceivedDatagram datagram;  // 1.5 kB: not on the stack
    CourtTruth truth;
    if (!failed) {
      try {
        recorder_->Drain(*cycle_);
        while (datagram_samples_.TryPop(datagram))
          recorder_->Record(datagram);
        while (perception_samples_.TryPop(o))
          recorder_->Record(o);
        while (gcs_samples_.TryPop(g))
          recorder_->Record(g);
        while (court_truth_.TryPop(truth))
          recorder_->Record(truth);
      } catch (const std::exception& e) {
        // A full disk must not take the robot down with it: say so once, then keep the queues
        // drained (the threads count what they refuse) and go on without a log.
        std::fprintf(stderr, "ace-controller: recording stopped: %s\n", e.what());
        failed = true;
      }
    }
    if (failed) {
      cycle_->DiscardRecorded();
      while (datagram_samples_.TryPop(datagram)) {
      }
      while (perception_samples_.TryPop(o)) {
      }
      while (gcs_samples_.TryPop(g)) {
      }
      while (court_truth_.TryPop(truth)) {
      }
    }
    if (last) break;
    clock_->SleepUntil(clock_->NowNs() + period);
  }
  try {
    recorder_->Close();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ace-controller: closing the log: %s\n", e.what());
  }
  recorder_done_.store(true, std::memory_order_release);
}

void Daemon::TelemetryThread() {
  const std::int64_t period = Ns(config_.daemon.telemetry_period);
  core::PeriodicTimer timer(*clock_, period, clock_->NowNs() + period);
  for (;;) {
    const core::PeriodicTick tick = timer.WaitNext();
    telemetry_heartbeat_->Beat(tick.wake_ns);
    const bool last = can_done_.load(std::memory_order_acquire);
    try {
      telemetry_->Step(true);
    } catch (const std::exception& e) {
      // Telemetry is never worth the robot: report, and try again next period.
      std::fprintf(stderr, "ace-controller: telemetry: %s\n", e.what());
    }
    if (last) break;
  }
  telemetry_done_.store(true, std::memory_order_release);
}

void Daemon::SupervisorThread() {
  const std::int64_t period = Ns(config_.daemon.supervisor_period);
  core::PeriodicTimer timer(*clock_, period, clock_->NowNs() + period);
  bool ready_sent = false;
  bool stopping_sent = false;
  std::string last_stale;
  Motion last_motion = Motion::kDisarmed;
  std::string last_fault;
  for (;;) {
    timer.WaitNext();
    const std::int64_t now = clock_->NowNs();
    if (!ready_sent && ready_.load(std::memory_order_acquire)) {
      ready_sent = true;
      NotifyServiceManager("READY=1");
      std::fprintf(stderr, "ace-controller: ready: %zu CAN bus(es) configured, %zu joints\n",
                   cycle_->buses(), cycle_->joints());
    }
    if (!stopping_sent && stop_requested_.load(std::memory_order_acquire)) {
      stopping_sent = true;
      NotifyServiceManager("STOPPING=1");
    }
    const std::string stale = supervisor_.Stale(now);
    if (stale.empty()) {
      NotifyServiceManager("WATCHDOG=1");
    } else if (stale != last_stale && ready_sent) {
      std::fprintf(stderr, "ace-controller: stale heartbeat: %s (no WATCHDOG=1)\n", stale.c_str());
    }
    last_stale = stale;
    const Motion motion = cycle_->motion();
    if (motion != last_motion) {
      std::fprintf(stderr, "ace-controller: motion: %s\n", ToString(motion));
      last_motion = motion;
    }
    for (std::size_t b = 0; b < cycle_->buses(); ++b) {
      const io::Cia402Fault f = cycle_->bus_fault(b);
      if (f.kind == io::Cia402FaultKind::kNone) continue;
      const std::string text =
          cycle_->master(b).options().bus_name + ": " + io::ToString(f.kind) +
          (f.drive >= 0
               ? " (drive " +
                     cycle_->master(b).options().drives[static_cast<std::size_t>(f.drive)].name +
                     ")"
               : std::string()) +
          (f.code != 0 ? " code " + std::to_string(f.code) : std::string());
      if (text != last_fault) {
        std::fprintf(stderr, "ace-controller: fault: %s\n", text.c_str());
        last_fault = text;
        if (summary_fault_.empty()) summary_fault_ = text;
      }
    }
    const bool recorder_finished = !recorder_ || recorder_done_.load(std::memory_order_acquire);
    const bool telemetry_finished = !telemetry_ || telemetry_done_.load(std::memory_order_acquire);
    const bool perception_finished =
        !perception_ || perception_done_.load(std::memory_order_acquire);
    const bool gcs_finished = !gcs_ || gcs_done_.load(std::memory_order_acquire);
    const bool court_finished = !court_ || court_done_.load(std::memory_order_acquire);
    if (can_done_.load(std::memory_order_acquire) && recorder_finished && telemetry_finished &&
        perception_finished && gcs_finished && court_finished) {
      break;
    }
  }
  finished_.store(true, std::memory_order_release);
}

DaemonSummary Daemon::Join() {
  for (std::thread& t : threads_) {
    if (t.joinable()) t.join();
  }
  const core::DurationHistogram& wake = cycle_->run_wake_latency();
  const core::DurationHistogram& period = cycle_->run_period();
  summary_.wake_p50_ns = wake.QuantileNs(0.5);
  summary_.wake_p99_ns = wake.QuantileNs(0.99);
  summary_.wake_max_ns = wake.max_ns();
  summary_.period_p50_ns = period.QuantileNs(0.5);
  summary_.period_p99_ns = period.QuantileNs(0.99);
  summary_.period_min_ns = period.min_ns();
  summary_.period_max_ns = period.max_ns();
  summary_.recorded = recorder_ ? recorder_->written() : 0;
  summary_.dropped = cycle_->dropped() + queue_drops_.load(std::memory_order_relaxed);
  if (receiver_) summary_.datagrams = receiver_->counts().datagrams;
  summary_.frames = frames_;
  summary_.points = points_;
  if (gcs_) {
    for (std::size_t k = 0; k < gcs_->units(); ++k) {
      summary_.gcs_commands += gcs_->controller(k).counters().commands;
      summary_.gcs_send_failed += gcs_senders_[k]->dropped();
    }
    summary_.gcs_tracking = gcs_->tracking_commands();
  }
  if (court_) {
    summary_.court_episodes = court_->counts().episodes;
    summary_.court_datagrams = court_->counts().datagrams;
  }
  summary_.fault = summary_fault_;
  return summary_;
}

}  // namespace ace::app
