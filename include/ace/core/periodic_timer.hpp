// The cycle of a periodic loop on absolute deadlines (start + k period), the way the 1 kHz CAN
// loop runs: a late cycle never moves the grid, and a deadline that has already passed when the
// loop comes to wait for it is a missed cycle, counted and reported in the tick, not run late.
#pragma once

#include <cstdint>

#include "ace/core/clock.hpp"

namespace ace::core {

// What one wait returned: the deadline the cycle belongs to, when the thread really woke, and
// how many deadlines were skipped because the previous cycle overran them.
struct PeriodicTick {
  std::int64_t cycle = 0;        // index k of the deadline start + k period
  std::int64_t deadline_ns = 0;  // start + k period
  std::int64_t wake_ns = 0;      // clock time after the sleep returned
  std::int64_t missed = 0;       // deadlines skipped just before this one

  std::int64_t wake_latency_ns() const { return wake_ns - deadline_ns; }
};

class PeriodicTimer {
 public:
  // The first deadline is start_ns (cycle 0). Throws std::invalid_argument unless period_ns > 0.
  PeriodicTimer(Clock& clock, std::int64_t period_ns, std::int64_t start_ns);

  // Sleeps until the next deadline that has not passed yet and returns its tick. Deadlines that
  // passed while the previous cycle ran are skipped, counted in the tick and in missed_total().
  // Never allocates or throws.
  PeriodicTick WaitNext();
  // The deadline WaitNext() would wait for if called now (the next one not yet passed).
  std::int64_t NextDeadlineNs() const;

  std::int64_t period_ns() const { return period_ns_; }
  std::int64_t missed_total() const { return missed_total_; }
  // Cycles returned by WaitNext so far.
  std::int64_t cycles_run() const { return cycles_run_; }

 private:
  Clock* clock_;
  std::int64_t period_ns_;
  std::int64_t start_ns_;
  std::int64_t next_cycle_ = 0;
  std::int64_t missed_total_ = 0;
  std::int64_t cycles_run_ = 0;
};

}  // namespace ace::core
