// The connected components of a camera's detection mask (issue 4, deliverable 4): the FPGA sends
// foreground pixels as runs, and every ball (or false detection) is a blob of 8-connected runs.
// Each blob carries its pixel moments, from which the shape check fits an ellipse. Extraction
// works on the runs themselves (no image) and does not allocate after construction.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "ace/perception/mask_packet.hpp"

namespace ace::perception {

// One 8-connected component. Pixels are unit squares centred on their integer coordinates (u the
// column, v the row), so the moments are those of the union of the squares: a pixel adds 1/12 to
// its own second moments about each axis.
struct MaskBlob {
  std::uint32_t area = 0;  // pixels
  double u = 0.0;          // centroid [px]
  double v = 0.0;
  double uu = 0.0;  // central second moments per unit area [px^2]
  double uv = 0.0;
  double vv = 0.0;
  std::uint16_t min_row = 0;  // bounding box, inclusive
  std::uint16_t max_row = 0;
  std::uint16_t min_column = 0;
  std::uint16_t max_column = 0;
};

// The ellipse with a blob's area-normalised second moments: a uniform ellipse of semi-axes
// (a, b) has second moments a^2 / 4 and b^2 / 4 along its axes, so a = 2 sqrt(lambda_max).
struct MomentEllipse {
  double major = 0.0;  // semi-axes [px], major >= minor
  double minor = 0.0;
  double angle = 0.0;  // of the major axis from +u towards +v [rad], in (-pi/2, pi/2]
};
MomentEllipse FitMomentEllipse(const MaskBlob& blob);

class MaskBlobExtractor {
 public:
  // Room for masks of up to `max_runs` runs (and so up to that many blobs).
  explicit MaskBlobExtractor(std::size_t max_runs);

  // The blobs of a mask whose runs are ordered by row, then column, without overlap (as
  // DecodeMaskFragment checks them), in the order of their first run. A mask with more runs
  // than the capacity is not extracted: the result is empty and `overflowed()` is true.
  std::span<const MaskBlob> Extract(std::span<const MaskRun> runs);
  bool overflowed() const { return overflowed_; }

 private:
  std::uint32_t Find(std::uint32_t run);
  void Union(std::uint32_t a, std::uint32_t b);

  std::vector<std::uint32_t> parent_;  // union-find over the runs
  std::vector<std::uint32_t> blob_of_root_;
  std::vector<MaskBlob> blobs_;
  std::vector<double> sums_;  // per blob: sum u, sum v, sum u^2, sum u v, sum v^2
  bool overflowed_ = false;
};

}  // namespace ace::perception
