// The daemon's supervisor: every thread beats its heartbeat, and the supervisor tells systemd
// WATCHDOG=1 only while every heartbeat is fresh, so a thread that hangs (or a CAN loop that
// stops cycling) makes systemd restart the service (WatchdogSec, docs/operations.md).
#pragma once

#include <atomic>
#include <cstdint>
#include <deque>
#include <limits>
#include <string>
#include <string_view>

namespace ace::app {

// One thread's last sign of life, written by that thread, read by the supervisor.
class Heartbeat {
 public:
  explicit Heartbeat(std::string name) : name_(std::move(name)) {}
  void Beat(std::int64_t now_ns) { last_ns_.store(now_ns, std::memory_order_release); }
  // A thread whose job has ended on purpose (sim mode's court after a stop or a failure): never
  // stale again, so that it does not hold WATCHDOG=1 back while the others go on.
  void Retire() {
    last_ns_.store(std::numeric_limits<std::int64_t>::max(), std::memory_order_release);
  }
  std::int64_t last_ns() const { return last_ns_.load(std::memory_order_acquire); }
  const std::string& name() const { return name_; }

 private:
  std::string name_;
  std::atomic<std::int64_t> last_ns_{std::numeric_limits<std::int64_t>::min()};
};

class Supervisor {
 public:
  explicit Supervisor(std::int64_t stale_after_ns) : stale_after_ns_(stale_after_ns) {}

  // Before the threads start: a heartbeat that lives as long as the supervisor.
  Heartbeat& Register(std::string name) { return heartbeats_.emplace_back(std::move(name)); }

  // The names of the threads whose heartbeat is older than stale_after at `now_ns` (never
  // beaten counts as stale), comma-separated; empty when all are fresh.
  std::string Stale(std::int64_t now_ns) const;

 private:
  std::int64_t stale_after_ns_;
  std::deque<Heartbeat> heartbeats_;  // stable addresses
};

// sd_notify(3) with the given state ("READY=1", "WATCHDOG=1", "STOPPING=1", "STATUS=..."). False
// when no service manager listens (NOTIFY_SOCKET unset: run by hand, in tests, in CI).
bool NotifyServiceManager(std::string_view state);

}  // namespace ace::app
