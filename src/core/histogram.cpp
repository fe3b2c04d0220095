#include "ace/core/histogram.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ace::core {

DurationHistogram::DurationHistogram(std::int64_t lo_ns, std::int64_t bin_width_ns, int bin_count)
    : lo_ns_(lo_ns), bin_width_ns_(bin_width_ns) {
  if (bin_width_ns <= 0 || bin_count <= 0) {
    throw std::invalid_argument("DurationHistogram: bin width and bin count must be positive");
  }
  bins_.assign(static_cast<std::size_t>(bin_count), 0);
}

void DurationHistogram::Record(std::int64_t value_ns) {
  if (count_ == 0) {
    min_ns_ = max_ns_ = value_ns;
  } else {
    min_ns_ = std::min(min_ns_, value_ns);
    max_ns_ = std::max(max_ns_, value_ns);
  }
  ++count_;
  sum_ns_ += static_cast<double>(value_ns);
  if (value_ns < lo_ns_) {
    ++underflow_;
    return;
  }
  const std::int64_t bin = (value_ns - lo_ns_) / bin_width_ns_;
  if (bin >= static_cast<std::int64_t>(bins_.size())) {
    ++overflow_;
    return;
  }
  ++bins_[static_cast<std::size_t>(bin)];
}

void DurationHistogram::Clear() {
  std::fill(bins_.begin(), bins_.end(), 0);
  count_ = underflow_ = overflow_ = 0;
  min_ns_ = max_ns_ = 0;
  sum_ns_ = 0.0;
}

double DurationHistogram::mean_ns() const {
  return count_ ? sum_ns_ / static_cast<double>(count_) : 0.0;
}

std::int64_t DurationHistogram::QuantileNs(double q) const {
  if (count_ == 0) return 0;
  q = std::clamp(q, 0.0, 1.0);
  // The rank of the quantile, 1-based: the smallest value with at least q of the samples at or
  // below it.
  const auto rank = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_))));
  std::uint64_t seen = underflow_;
  if (seen >= rank) return std::min(lo_ns_, max_ns_);
  for (std::size_t i = 0; i < bins_.size(); ++i) {
    seen += bins_[i];
    if (seen >= rank) {
      const std::int64_t upper = lo_ns_ + static_cast<std::int64_t>(i + 1) * bin_width_ns_;
      return std::min(upper, max_ns_);
    }
  }
  return max_ns_;
}

}  // namespace ace::core
