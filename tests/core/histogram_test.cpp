// The duration histogram: binning, the quantile as the upper edge of its bin, the exact
// extremes, and the under- and overflow counts.
#include "ace/core/histogram.hpp"

#include <stdexcept>

#include <gtest/gtest.h>

namespace ace::core {
namespace {

TEST(DurationHistogram, RefusesAnEmptyRange) {
  EXPECT_THROW(DurationHistogram(0, 0, 10), std::invalid_argument);
  EXPECT_THROW(DurationHistogram(0, 10, 0), std::invalid_argument);
}

TEST(DurationHistogram, QuantilesAreTheUpperEdgesOfTheirBins) {
  DurationHistogram h(0, 10, 100);
  for (int v = 0; v < 1000; ++v)
    h.Record(v);  // ten values in each bin
  EXPECT_EQ(h.count(), 1000u);
  EXPECT_EQ(h.min_ns(), 0);
  EXPECT_EQ(h.max_ns(), 999);
  EXPECT_DOUBLE_EQ(h.mean_ns(), 499.5);
  EXPECT_EQ(h.QuantileNs(0.5), 500);   // the 500th value, 499, is in [490, 500)
  EXPECT_EQ(h.QuantileNs(0.99), 990);  // the 990th, 989, is in [980, 990)
  EXPECT_EQ(h.QuantileNs(1.0), 999);   // never above the exact max
  EXPECT_EQ(h.QuantileNs(0.0), 10);
}

TEST(DurationHistogram, CountsValuesOutsideTheBins) {
  DurationHistogram h(100, 10, 5);  // [100, 150)
  h.Record(50);
  h.Record(120);
  h.Record(150);
  h.Record(10'000);
  EXPECT_EQ(h.underflow(), 1u);
  EXPECT_EQ(h.overflow(), 2u);
  EXPECT_EQ(h.bins()[2], 1u);
  EXPECT_EQ(h.QuantileNs(0.25), 100);  // in the underflow: bounded by lo
  EXPECT_EQ(h.QuantileNs(1.0), 10'000);
  h.Clear();
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.QuantileNs(0.5), 0);
}

}  // namespace
}  // namespace ace::core
