// Connected components of run-length masks: connectivity, exact moments, the moment ellipse, and
// agreement with OpenCV's own 8-connected labelling on random masks.
#include "ace/perception/mask_blobs.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "ace/core/random.hpp"

namespace ace::perception {
namespace {

// The runs of an 8-bit image's non-zero pixels, row by row.
std::vector<MaskRun> RunsOf(const cv::Mat& image) {
  std::vector<MaskRun> runs;
  for (int r = 0; r < image.rows; ++r) {
    for (int c = 0; c < image.cols;) {
      if (!image.at<std::uint8_t>(r, c)) {
        ++c;
        continue;
      }
      const int start = c;
      while (c < image.cols && image.at<std::uint8_t>(r, c))
        ++c;
      runs.push_back({static_cast<std::uint16_t>(r), static_cast<std::uint16_t>(start),
                      static_cast<std::uint16_t>(c - start)});
    }
  }
  return runs;
}

TEST(MaskBlobs, DiagonalNeighboursJoinAndGapsSeparate) {
  MaskBlobExtractor extractor(16);
  // Row 0: runs at 0-1 and 5-6; row 1: 2-3 touches 0-1 diagonally; 8 is apart from 5-6 by one
  // pixel; row 3 is not adjacent to row 1.
  const std::vector<MaskRun> runs = {{0, 0, 2}, {0, 5, 2}, {1, 2, 2}, {1, 8, 1}, {3, 2, 1}};
  const auto blobs = extractor.Extract(runs);
  ASSERT_EQ(blobs.size(), 4u);
  EXPECT_EQ(blobs[0].area, 4u);  // {0,0,2} + {1,2,2}
  EXPECT_EQ(blobs[1].area, 2u);
  EXPECT_EQ(blobs[2].area, 1u);
  EXPECT_EQ(blobs[3].area, 1u);
  EXPECT_EQ(blobs[0].max_column, 3);
  EXPECT_EQ(blobs[0].max_row, 1);
}

TEST(MaskBlobs, AUShapeBecomesOneBlobWhenItsArmsMeetBelow) {
  MaskBlobExtractor extractor(16);
  // Two arms in rows 0 and 1, joined by row 2: one blob, numbered by its first run.
  const std::vector<MaskRun> runs = {{0, 0, 1}, {0, 4, 1}, {1, 0, 1},
                                     {1, 4, 1}, {2, 0, 5}, {4, 9, 2}};
  const auto blobs = extractor.Extract(runs);
  ASSERT_EQ(blobs.size(), 2u);
  EXPECT_EQ(blobs[0].area, 9u);
  EXPECT_EQ(blobs[0].min_column, 0);
  EXPECT_EQ(blobs[0].max_column, 4);
  EXPECT_EQ(blobs[1].area, 2u);
  EXPECT_EQ(blobs[1].min_row, 4);
}

TEST(MaskBlobs, ARectanglesMomentsAreExact) {
  MaskBlobExtractor extractor(64);
  std::vector<MaskRun> runs;
  for (std::uint16_t r = 10; r < 17; ++r)  // 7 rows of 12 pixels at columns 100..111
    runs.push_back({r, 100, 12});
  const auto blobs = extractor.Extract(runs);
  ASSERT_EQ(blobs.size(), 1u);
  EXPECT_EQ(blobs[0].area, 84u);
  EXPECT_DOUBLE_EQ(blobs[0].u, 105.5);
  EXPECT_DOUBLE_EQ(blobs[0].v, 13.0);
  // A w x h rectangle of unit squares: w^2 / 12 and h^2 / 12, no cross moment.
  EXPECT_NEAR(blobs[0].uu, 144.0 / 12.0, 1e-12);
  EXPECT_NEAR(blobs[0].vv, 49.0 / 12.0, 1e-12);
  EXPECT_NEAR(blobs[0].uv, 0.0, 1e-12);
}

TEST(MaskBlobs, TheMomentEllipseOfADigitisedEllipse) {
  // An ellipse of semi-axes 24 and 12 turned by 0.5 rad, digitised at pixel centres: the moment
  // ellipse is within 1 % of its axes and 0.01 rad of its angle, its centroid within 0.15 px
  // (the digitisation's error at these sizes: one pixel more on one side moves the centroid by
  // about 24 / 905 px; this one is 0.06 and 0.09 px off).
  cv::Mat image = cv::Mat::zeros(200, 200, CV_8U);
  const double a = 24.0, b = 12.0, angle = 0.5;
  for (int r = 0; r < image.rows; ++r) {
    for (int c = 0; c < image.cols; ++c) {
      const double x = c - 100.3, y = r - 90.6;
      const double p = std::cos(angle) * x + std::sin(angle) * y;
      const double q = -std::sin(angle) * x + std::cos(angle) * y;
      if (p * p / (a * a) + q * q / (b * b) <= 1.0) image.at<std::uint8_t>(r, c) = 1;
    }
  }
  MaskBlobExtractor extractor(400);
  const auto blobs = extractor.Extract(RunsOf(image));
  ASSERT_EQ(blobs.size(), 1u);
  const MomentEllipse e = FitMomentEllipse(blobs[0]);
  EXPECT_NEAR(e.major, a, 0.01 * a);
  EXPECT_NEAR(e.minor, b, 0.01 * b);
  EXPECT_NEAR(e.angle, angle, 0.01);
  EXPECT_NEAR(blobs[0].u, 100.3, 0.15);
  EXPECT_NEAR(blobs[0].v, 90.6, 0.15);
}

TEST(MaskBlobs, AgreesWithOpenCvsLabellingOnRandomMasks) {
  core::Rng rng(11);
  MaskBlobExtractor extractor(20000);
  for (int trial = 0; trial < 40; ++trial) {
    // Random pixels at a density near the percolation threshold give intricate components.
    cv::Mat image = cv::Mat::zeros(60, 90, CV_8U);
    const double density = rng.Uniform(0.2, 0.6);
    for (int r = 0; r < image.rows; ++r) {
      for (int c = 0; c < image.cols; ++c)
        image.at<std::uint8_t>(r, c) = rng.Bernoulli(density) ? 1 : 0;
    }
    cv::Mat labels, stats, centroids;
    const int count = cv::connectedComponentsWithStats(image, labels, stats, centroids, 8, CV_32S);
    const auto blobs = extractor.Extract(RunsOf(image));
    ASSERT_EQ(static_cast<int>(blobs.size()), count - 1) << "trial " << trial;
    // The blobs come in raster order of their first pixel; OpenCV's labels need not.
    std::vector<int> label_order;
    std::vector<bool> seen(count, false);
    for (int r = 0; r < labels.rows; ++r) {
      for (int c = 0; c < labels.cols; ++c) {
        const int label = labels.at<int>(r, c);
        if (label > 0 && !seen[label]) {
          seen[label] = true;
          label_order.push_back(label);
        }
      }
    }
    for (int index = 0; index + 1 < count; ++index) {
      const int k = label_order[index];
      const MaskBlob& b = blobs[index];
      EXPECT_EQ(static_cast<int>(b.area), stats.at<int>(k, cv::CC_STAT_AREA));
      EXPECT_EQ(b.min_column, stats.at<int>(k, cv::CC_STAT_LEFT));
      EXPECT_EQ(b.min_row, stats.at<int>(k, cv::CC_STAT_TOP));
      EXPECT_EQ(b.max_column - b.min_column + 1, stats.at<int>(k, cv::CC_STAT_WIDTH));
      EXPECT_EQ(b.max_row - b.min_row + 1, stats.at<int>(k, cv::CC_STAT_HEIGHT));
      EXPECT_NEAR(b.u, centroids.at<double>(k, 0), 1e-9);
      EXPECT_NEAR(b.v, centroids.at<double>(k, 1), 1e-9);
    }
  }
}

TEST(MaskBlobs, AMaskOverTheCapacityIsCountedNotExtracted) {
  MaskBlobExtractor extractor(2);
  const std::vector<MaskRun> runs = {{0, 0, 1}, {0, 2, 1}, {0, 4, 1}};
  EXPECT_TRUE(extractor.Extract(runs).empty());
  EXPECT_TRUE(extractor.overflowed());
  EXPECT_EQ(extractor.Extract(std::span(runs).first(2)).size(), 2u);
  EXPECT_FALSE(extractor.overflowed());
  EXPECT_TRUE(extractor.Extract({}).empty());
}

}  // namespace
}  // namespace ace::perception
