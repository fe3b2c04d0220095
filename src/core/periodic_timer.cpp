#include "ace/core/periodic_timer.hpp"

#include <stdexcept>

namespace ace::core {

PeriodicTimer::PeriodicTimer(Clock& clock, std::int64_t period_ns, std::int64_t start_ns)
    : clock_(&clock), period_ns_(period_ns), start_ns_(start_ns) {
  if (period_ns <= 0) throw std::invalid_argument("PeriodicTimer: period must be positive");
}

std::int64_t PeriodicTimer::NextDeadlineNs() const {
  const std::int64_t now = clock_->NowNs();
  const std::int64_t deadline = start_ns_ + next_cycle_ * period_ns_;
  if (deadline >= now) return deadline;
  // The first deadline at or after now: ceil((now - deadline) / period) cycles on.
  return deadline + (now - deadline + period_ns_ - 1) / period_ns_ * period_ns_;
}

PeriodicTick PeriodicTimer::WaitNext() {
  const std::int64_t deadline = NextDeadlineNs();
  const std::int64_t missed = (deadline - (start_ns_ + next_cycle_ * period_ns_)) / period_ns_;
  const std::int64_t cycle = next_cycle_ + missed;
  clock_->SleepUntil(deadline);
  PeriodicTick tick;
  tick.cycle = cycle;
  tick.deadline_ns = deadline;
  tick.wake_ns = clock_->NowNs();
  tick.missed = missed;
  next_cycle_ = cycle + 1;
  missed_total_ += missed;
  ++cycles_run_;
  return tick;
}

}  // namespace ace::core
