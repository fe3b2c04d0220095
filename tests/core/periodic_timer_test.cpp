// The clock and the periodic timer: absolute deadlines that late cycles never move, missed
// cycles counted exactly (on the simulated clock, where time is what the test says), and the
// same behaviour on CLOCK_MONOTONIC with real sleeps.
#include "ace/core/periodic_timer.hpp"

#include <stdexcept>

#include <gtest/gtest.h>

#include "ace/core/clock.hpp"

namespace ace::core {
namespace {

constexpr std::int64_t kPeriod = kNsPerMs;

TEST(SimulatedClock, NeverGoesBackwards) {
  SimulatedClock clock(100);
  EXPECT_EQ(clock.AdvanceTo(50), 100);
  EXPECT_EQ(clock.NowNs(), 100);
  EXPECT_EQ(clock.Advance(25), 125);
  clock.SleepUntil(1000);
  EXPECT_EQ(clock.NowNs(), 1000);
}

TEST(MonotonicClock, SleepUntilReturnsAtOrAfterTheDeadline) {
  MonotonicClock clock;
  const std::int64_t deadline = clock.NowNs() + 2 * kNsPerMs;
  clock.SleepUntil(deadline);
  EXPECT_GE(clock.NowNs(), deadline);
  // A deadline in the past returns at once.
  const std::int64_t before = clock.NowNs();
  clock.SleepUntil(before - kNsPerS);
  EXPECT_LT(clock.NowNs() - before, 100 * kNsPerMs);
}

TEST(PeriodicTimer, RefusesANonPositivePeriod) {
  SimulatedClock clock;
  EXPECT_THROW(PeriodicTimer(clock, 0, 0), std::invalid_argument);
}

TEST(PeriodicTimer, CyclesOnTheGridWhenEveryCycleFits) {
  SimulatedClock clock(5);
  PeriodicTimer timer(clock, kPeriod, 1000);
  for (int k = 0; k < 100; ++k) {
    const PeriodicTick tick = timer.WaitNext();
    EXPECT_EQ(tick.cycle, k);
    EXPECT_EQ(tick.deadline_ns, 1000 + k * kPeriod);
    EXPECT_EQ(tick.wake_ns, tick.deadline_ns);
    EXPECT_EQ(tick.missed, 0);
    clock.Advance(kPeriod / 2);  // the cycle's work
  }
  EXPECT_EQ(timer.missed_total(), 0);
  EXPECT_EQ(timer.cycles_run(), 100);
}

TEST(PeriodicTimer, AnOverrunSkipsThePassedDeadlinesAndCountsThem) {
  SimulatedClock clock;
  PeriodicTimer timer(clock, kPeriod, 0);
  EXPECT_EQ(timer.WaitNext().cycle, 0);
  EXPECT_EQ(timer.NextDeadlineNs(), kPeriod);
  clock.Advance(3 * kPeriod + kPeriod / 2);        // deadlines 1, 2 and 3 pass during the work
  EXPECT_EQ(timer.NextDeadlineNs(), 4 * kPeriod);  // what WaitNext will wait for
  const PeriodicTick late = timer.WaitNext();
  EXPECT_EQ(late.missed, 3);
  EXPECT_EQ(late.cycle, 4);
  EXPECT_EQ(late.deadline_ns, 4 * kPeriod);  // back on the grid, not 3.5 periods
  // A cycle that ends exactly on the next deadline has missed nothing.
  clock.Advance(kPeriod);
  const PeriodicTick exact = timer.WaitNext();
  EXPECT_EQ(exact.missed, 0);
  EXPECT_EQ(exact.cycle, 5);
  // One nanosecond later it has.
  clock.Advance(kPeriod + 1);
  const PeriodicTick barely = timer.WaitNext();
  EXPECT_EQ(barely.missed, 1);
  EXPECT_EQ(barely.cycle, 7);
  EXPECT_EQ(timer.missed_total(), 4);
  EXPECT_EQ(timer.cycles_run(), 4);
}

TEST(PeriodicTimer, AStartInThePastCountsTheDeadlinesBeforeNow) {
  SimulatedClock clock(10 * kPeriod + 1);
  PeriodicTimer timer(clock, kPeriod, 0);
  const PeriodicTick tick = timer.WaitNext();
  EXPECT_EQ(tick.cycle, 11);
  EXPECT_EQ(tick.missed, 11);
}

TEST(PeriodicTimer, RunsOnTheMonotonicClockWithAbsoluteDeadlines) {
  MonotonicClock clock;
  const std::int64_t start = clock.NowNs() + kPeriod;
  PeriodicTimer timer(clock, kPeriod, start);
  std::int64_t last_cycle = -1;
  for (int k = 0; k < 50; ++k) {
    const PeriodicTick tick = timer.WaitNext();
    // On a loaded machine cycles may be missed, but never silently: the cycle index accounts
    // for every deadline, run or missed.
    EXPECT_EQ(tick.cycle, last_cycle + 1 + tick.missed);
    EXPECT_EQ(tick.deadline_ns, start + tick.cycle * kPeriod);
    EXPECT_GE(tick.wake_latency_ns(), 0);
    last_cycle = tick.cycle;
  }
  EXPECT_EQ(timer.cycles_run() + timer.missed_total(), last_cycle + 1);
}

}  // namespace
}  // namespace ace::core
