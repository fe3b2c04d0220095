#include "ace/core/clock.hpp"

#include <cerrno>
#include <ctime>

namespace ace::core {

std::int64_t MonotonicClock::NowNs() const {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

void MonotonicClock::SleepUntil(std::int64_t deadline_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / kNsPerS);
  ts.tv_nsec = static_cast<long>(deadline_ns % kNsPerS);
  // An absolute deadline survives EINTR unchanged: sleeping again is exact.
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

std::int64_t SimulatedClock::AdvanceTo(std::int64_t t_ns) {
  std::int64_t now = now_ns_.load(std::memory_order_relaxed);
  while (t_ns > now && !now_ns_.compare_exchange_weak(now, t_ns, std::memory_order_acq_rel,
                                                      std::memory_order_relaxed)) {
  }
  return t_ns > now ? t_ns : now;
}

}  // namespace ace::core
