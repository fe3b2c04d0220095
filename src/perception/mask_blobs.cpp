// Connected components of run-length masks by union-find over the runs: each run is joined to
// the runs of the row above that touch it, including diagonally (8-connectivity).
#include "ace/perception/mask_blobs.hpp"

#include <cmath>
#include <limits>

namespace ace::perception {
namespace {

constexpr std::uint32_t kNoBlob = std::numeric_limits<std::uint32_t>::max();
constexpr int kSums = 5;

// Whether run b, of the row above a, touches a: column ranges within one pixel of each other.
bool Touch(const MaskRun& a, const MaskRun& b) {
  return b.column <= a.column + a.length && a.column <= b.column + b.length;
}

}  // namespace

MomentEllipse FitMomentEllipse(const MaskBlob& blob) {
  // Eigen-decomposition of [uu uv; uv vv] in closed form.
  const double mean = 0.5 * (blob.uu + blob.vv);
  const double half_difference = 0.5 * (blob.uu - blob.vv);
  const double radius = std::hypot(half_difference, blob.uv);
  MomentEllipse e;
  e.major = 2.0 * std::sqrt(std::max(mean + radius, 0.0));
  e.minor = 2.0 * std::sqrt(std::max(mean - radius, 0.0));
  e.angle = 0.5 * std::atan2(2.0 * blob.uv, blob.uu - blob.vv);
  if (e.angle <= -M_PI / 2) e.angle += M_PI;
  return e;
}

MaskBlobExtractor::MaskBlobExtractor(std::size_t max_runs)
    : parent_(max_runs), blob_of_root_(max_runs), blobs_(max_runs), sums_(kSums * max_runs) {}

std::uint32_t MaskBlobExtractor::Find(std::uint32_t run) {
  while (parent_[run] != run) {
    parent_[run] = parent_[parent_[run]];  // path halving
    run = parent_[run];
  }
  return run;
}

void MaskBlobExtractor::Union(std::uint32_t a, std::uint32_t b) {
  a = Find(a);
  b = Find(b);
  // The earlier run becomes the root, so a blob's root is its first run.
  if (a < b) {
    parent_[b] = a;
  } else if (b < a) {
    parent_[a] = b;
  }
}

std::span<const MaskBlob> MaskBlobExtractor::Extract(std::span<const MaskRun> runs) {
  overflowed_ = runs.size() > parent_.size();
  if (overflowed_) return {};
  const auto n = static_cast<std::uint32_t>(runs.size());
  for (std::uint32_t i = 0; i < n; ++i)
    parent_[i] = i;

  // Runs [above_begin, above_end) are the row just above the current row (if it is one row up).
  std::uint32_t above_begin = 0;
  std::uint32_t above_end = 0;
  std::uint32_t row_begin = 0;
  while (row_begin < n) {
    const std::uint16_t row = runs[row_begin].row;
    std::uint32_t row_end = row_begin;
    while (row_end < n && runs[row_end].row == row)
      ++row_end;
    const bool adjacent = above_end > above_begin && runs[above_begin].row + 1 == row;
    std::uint32_t first_candidate = above_begin;
    for (std::uint32_t i = row_begin; adjacent && i < row_end; ++i) {
      // Runs of the row above that end left of this run cannot touch this or any later run.
      while (first_candidate < above_end &&
             runs[first_candidate].column + runs[first_candidate].length < runs[i].column) {
        ++first_candidate;
      }
      for (std::uint32_t j = first_candidate;
           j < above_end && runs[j].column <= runs[i].column + runs[i].length; ++j) {
        if (Touch(runs[i], runs[j])) Union(i, j);
      }
    }
    above_begin = row_begin;
    above_end = row_end;
    row_begin = row_end;
  }

  // Moments: the sums are of integers below 2^53, so exact in double.
  std::uint32_t blob_count = 0;
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t root = Find(i);
    if (root == i) {
      blob_of_root_[i] = blob_count;
      MaskBlob& b = blobs_[blob_count];
      b = MaskBlob{};
      b.min_row = b.max_row = runs[i].row;
      b.min_column = runs[i].column;
      b.max_column = static_cast<std::uint16_t>(runs[i].column + runs[i].length - 1);
      for (int k = 0; k < kSums; ++k)
        sums_[kSums * blob_count + k] = 0.0;
      ++blob_count;
    }
    const std::uint32_t index = blob_of_root_[root];
    MaskBlob& b = blobs_[index];
    const MaskRun& run = runs[i];
    const double length = run.length;
    const double c = run.column;
    const double r = run.row;
    const double sum_u = length * c + 0.5 * length * (length - 1.0);
    const double sum_uu = length * c * c + c * length * (length - 1.0) +
                          (length - 1.0) * length * (2.0 * length - 1.0) / 6.0;
    double* s = &sums_[kSums * index];
    s[0] += sum_u;
    s[1] += length * r;
    s[2] += sum_uu;
    s[3] += r * sum_u;
    s[4] += length * r * r;
    b.area += run.length;
    b.max_row = run.row;  // (runs come row by row)
    b.min_column = std::min(b.min_column, run.column);
    b.max_column = std::max(b.max_column, static_cast<std::uint16_t>(run.column + run.length - 1));
  }
  for (std::uint32_t k = 0; k < blob_count; ++k) {
    MaskBlob& b = blobs_[k];
    const double* s = &sums_[kSums * k];
    const double area = b.area;
    b.u = s[0] / area;
    b.v = s[1] / area;
    b.uu = s[2] / area - b.u * b.u + 1.0 / 12.0;
    b.uv = s[3] / area - b.u * b.v;
    b.vv = s[4] / area - b.v * b.v + 1.0 / 12.0;
  }
  return {blobs_.data(), blob_count};
}

}  // namespace ace::perception
