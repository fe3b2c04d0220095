// The one source of time in the pipeline (../shared/design.md): int64 nanoseconds of a process
// clock, read through this interface so that live mode runs on CLOCK_MONOTONIC and sim and
// replay on a simulated clock that the simulation or the log's timestamps move.
#pragma once

#include <atomic>
#include <cstdint>

namespace ace::core {

inline constexpr std::int64_t kNsPerUs = 1'000;
inline constexpr std::int64_t kNsPerMs = 1'000'000;
inline constexpr std::int64_t kNsPerS = 1'000'000'000;

// A monotonic clock. Implementations must be safe to read from any thread.
class Clock {
 public:
  virtual ~Clock() = default;

  // The current time in nanoseconds; never decreases.
  virtual std::int64_t NowNs() const = 0;

  // Blocks the calling thread until NowNs() >= deadline_ns (at once if it already is).
  virtual void SleepUntil(std::int64_t deadline_ns) = 0;
};

// CLOCK_MONOTONIC: not moved by NTP steps or settimeofday, so deadlines never jump. Sleeps with
// clock_nanosleep(TIMER_ABSTIME), which resumes after a signal and keeps the absolute deadline.
class MonotonicClock final : public Clock {
 public:
  std::int64_t NowNs() const override;
  void SleepUntil(std::int64_t deadline_ns) override;
};

// A clock that moves only when told to. SleepUntil advances it to the deadline at once, so a
// loop run on it steps through its cycles as fast as the work allows, each cycle at exactly its
// deadline: the simulated time of sim and replay mode, and of deterministic tests.
class SimulatedClock final : public Clock {
 public:
  explicit SimulatedClock(std::int64_t start_ns = 0) : now_ns_(start_ns) {}

  std::int64_t NowNs() const override { return now_ns_.load(std::memory_order_acquire); }
  void SleepUntil(std::int64_t deadline_ns) override { AdvanceTo(deadline_ns); }

  // Moves the clock to t_ns; a time before the current one leaves it where it is (the clock
  // is monotonic). Returns the time after the call.
  std::int64_t AdvanceTo(std::int64_t t_ns);
  std::int64_t Advance(std::int64_t dt_ns) { return AdvanceTo(NowNs() + dt_ns); }

 private:
  std::atomic<std::int64_t> now_ns_;
};

}  // namespace ace::core
