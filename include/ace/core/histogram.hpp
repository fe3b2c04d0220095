// A fixed-bin histogram of durations for the real-time loops' wake-up latency and period: all
// memory is taken at construction, so recording is allocation-free and O(1) on a real-time
// thread, and a snapshot can be copied out for the diagnostics topic.
#pragma once

#include <cstdint>
#include <vector>

namespace ace::core {

class DurationHistogram {
 public:
  // Bins [lo + i w, lo + (i + 1) w) for i < bin_count; values below lo go to the first bin's
  // underflow count, values at or above lo + bin_count w to the overflow count. Throws
  // std::invalid_argument unless bin_width_ns > 0 and bin_count > 0.
  DurationHistogram(std::int64_t lo_ns, std::int64_t bin_width_ns, int bin_count);

  void Record(std::int64_t value_ns);
  void Clear();

  std::uint64_t count() const { return count_; }
  std::uint64_t underflow() const { return underflow_; }
  std::uint64_t overflow() const { return overflow_; }
  // Exact extremes and mean of everything recorded (0 when empty).
  std::int64_t min_ns() const { return count_ ? min_ns_ : 0; }
  std::int64_t max_ns() const { return count_ ? max_ns_ : 0; }
  double mean_ns() const;

  // The upper edge of the bin holding the q-quantile (q in [0, 1]): an upper bound of the true
  // quantile with the bin width's resolution. Underflow reports lo, overflow the exact max.
  std::int64_t QuantileNs(double q) const;

  std::int64_t lo_ns() const { return lo_ns_; }
  std::int64_t bin_width_ns() const { return bin_width_ns_; }
  const std::vector<std::uint64_t>& bins() const { return bins_; }

 private:
  std::int64_t lo_ns_;
  std::int64_t bin_width_ns_;
  std::vector<std::uint64_t> bins_;
  std::uint64_t count_ = 0;
  std::uint64_t underflow_ = 0;
  std::uint64_t overflow_ = 0;
  std::int64_t min_ns_ = 0;
  std::int64_t max_ns_ = 0;
  double sum_ns_ = 0.0;
};

}  // namespace ace::core
