// ace-controller: the robot's real-time process (docs/operations.md).
//
//   ace-controller [--config FILE] [--mode live|sim|replay] [--log IN.mcap] [--record OUT.mcap]
//                  [--set key=value]... [--duration S] [--arm]
//
// Replay mode runs the log through the pipeline on a simulated clock, in this thread, as fast as
// it goes, and ends with the log (app/controller_replay.hpp); signals then end it at once.
// SIGTERM and SIGINT bring the robot to a controlled stop, disable the drives and flush the log.
// Signals are taken synchronously by this thread (sigtimedwait), never in a handler, so that no
// other thread is ever interrupted by one. Exit status: 0 after a stop, 1 when the start-up
// failed (a bus or drive did not come up) or on another error, 2 for a configuration error.
#include <pthread.h>
#include <signal.h>

#include <cstdio>
#include <ctime>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "ace/app/config.hpp"
#include "ace/app/controller_replay.hpp"
#include "ace/app/daemon.hpp"
#include "ace/core/clock.hpp"

namespace {

using namespace ace;

void PrintSummary(const app::DaemonSummary& s) {
  auto us = [](std::int64_t ns) { return static_cast<double>(ns) / 1e3; };
  std::printf(
      "ace-controller: %llu cycles, %llu missed; wake-up latency p50 %.0f us, p99 %.0f us, max "
      "%.0f us; period p50 %.0f us, p99 %.0f us, min %.0f us, max %.0f us; recorded %llu, "
      "dropped %llu; %llu datagrams, %llu frames, %llu points; %llu gcs commands (%llu "
      "tracking, %llu not sent); court: %llu shots, %llu datagrams%s%s\n",
      static_cast<unsigned long long>(s.cycles), static_cast<unsigned long long>(s.missed_cycles),
      us(s.wake_p50_ns), us(s.wake_p99_ns), us(s.wake_max_ns), us(s.period_p50_ns),
      us(s.period_p99_ns), us(s.period_min_ns), us(s.period_max_ns),
      static_cast<unsigned long long>(s.recorded), static_cast<unsigned long long>(s.dropped),
      static_cast<unsigned long long>(s.datagrams), static_cast<unsigned long long>(s.frames),
      static_cast<unsigned long long>(s.points), static_cast<unsigned long long>(s.gcs_commands),
      static_cast<unsigned long long>(s.gcs_tracking),
      static_cast<unsigned long long>(s.gcs_send_failed),
      static_cast<unsigned long long>(s.court_episodes),
      static_cast<unsigned long long>(s.court_datagrams),
      s.fault.empty() ? "" : "; first fault: ", s.fault.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  // Before any thread exists, so that every thread inherits the mask and only this one takes them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  CLI::App cli{"Ace controller: the robot's real-time process"};
  std::string config_file;
  std::string mode;
  std::string log_in;
  std::string record;
  std::vector<std::string> overrides;
  double duration = 0.0;
  bool arm = false;
  cli.add_option("--config", config_file, "YAML file layered on the built-in config/default.yaml");
  cli.add_option("--mode", mode, "live, sim or replay (default: daemon.mode)")
      ->check(CLI::IsMember({"live", "sim", "replay"}));
  cli.add_option("--log", log_in, "replay mode: the sensor log to replay");
  cli.add_option("--record", record, "record the threads' messages to this MCAP file");
  cli.add_option("--set", overrides, "override one value: key.path=value (repeatable)");
  cli.add_option("--duration", duration, "stop by itself after this many seconds (0 = never)")
      ->check(CLI::NonNegativeNumber);
  cli.add_flag("--arm", arm, "enable the drives once they are configured (daemon.arm_on_start)");
  CLI11_PARSE(cli, argc, argv);

  try {
    if (!mode.empty()) overrides.push_back("daemon.mode=" + mode);
    if (arm) overrides.push_back("daemon.arm_on_start=true");
    const std::optional<std::filesystem::path> file =
        config_file.empty() ? std::nullopt : std::optional<std::filesystem::path>(config_file);
    const app::AceConfig config = app::LoadAceConfig(file, overrides);
    const bool replay = config.daemon.mode == app::DaemonMode::kReplay;
    if (replay != !log_in.empty()) {
      std::cerr << "ace-controller: "
                << (replay ? "replay mode needs --log IN.mcap" : "--log is for --mode replay")
                << '\n';
      return 2;
    }
    if (replay) {
      pthread_sigmask(SIG_UNBLOCK, &signals, nullptr);  // one thread, nothing to stop in order
      const app::ControllerReplayReport r = app::ReplayController(
          config, log_in,
          record.empty() ? std::nullopt : std::optional<std::filesystem::path>(record));
      std::printf(
          "ace-controller: replayed %s: %llu datagrams, %llu spin measurements, %.3f s of log; "
          "%llu frames, %llu points, %llu tracked states; %llu gcs commands; %llu cycles; recorded "
          "%llu%s%s\n",
          log_in.c_str(), static_cast<unsigned long long>(r.datagrams),
          static_cast<unsigned long long>(r.spin_measurements),
          static_cast<double>(r.end_ns - r.start_ns) * 1e-9,
          static_cast<unsigned long long>(r.frames), static_cast<unsigned long long>(r.points),
          static_cast<unsigned long long>(r.states),
          static_cast<unsigned long long>(r.gcs_commands),
          static_cast<unsigned long long>(r.cycles), static_cast<unsigned long long>(r.recorded),
          r.fault.empty() ? "" : "; first fault: ", r.fault.c_str());
      return 0;
    }

    app::DaemonOptions options;
    if (!record.empty()) options.record = record;
    core::MonotonicClock clock;
    app::Daemon daemon(config, options, clock);
    const std::vector<std::string> warnings = daemon.Start();
    if (!warnings.empty()) {
      std::string text;
      for (const std::string& w : warnings)
        text += (text.empty() ? "" : "; ") + w;
      std::cerr << "ace-controller: warning: running without real-time guarantees: " << text
                << '\n';
    }
    const std::vector<std::uint16_t> ports = daemon.perception_ports();
    if (!ports.empty()) {
      std::string text;
      for (const std::uint16_t p : ports)
        text += (text.empty() ? "" : ", ") + std::to_string(p);
      std::cerr << "ace-controller: perception: mask datagrams on UDP "
                << config.daemon.perception_address << " port(s) " << text << '\n';
    }
    if (!config.daemon.gcs_ports.empty()) {
      std::string text;
      for (const std::uint16_t p : config.daemon.gcs_ports)
        text += (text.empty() ? "" : ", ") + std::to_string(p);
      std::cerr << "ace-controller: gcs: commands at " << config.gaze.rate_hz << " Hz to UDP "
                << config.daemon.gcs_address << " port(s) " << text << '\n';
    }
    const std::int64_t end_ns =
        duration > 0 ? clock.NowNs() + static_cast<std::int64_t>(duration * 1e9) : -1;
    bool stopping = false;
    while (!daemon.Finished()) {
      const timespec wait{0, 50'000'000};
      const int signal = sigtimedwait(&signals, nullptr, &wait);
      const bool timed_out = end_ns >= 0 && clock.NowNs() >= end_ns;
      if ((signal > 0 || timed_out) && !stopping) {
        stopping = true;
        std::cerr << "ace-controller: stopping ("
                  << (signal > 0 ? (signal == SIGTERM ? "SIGTERM" : "SIGINT") : "duration")
                  << ")\n";
        daemon.RequestStop();
      }
    }
    const app::DaemonSummary summary = daemon.Join();
    PrintSummary(summary);
    if (summary.startup_failed) {
      std::cerr << "ace-controller: start-up failed: " << summary.fault << '\n';
      return 1;
    }
  } catch (const core::ConfigError& e) {
    std::cerr << "ace-controller: configuration error: " << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "ace-controller: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
