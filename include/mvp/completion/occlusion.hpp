#pragma once
// The camera's own view of the lidar: which projections the camera cannot see.
//
// The lidar sits above (and beside) each camera, so it sees surfaces that the camera sees
// hidden behind nearer ones: the wall over a car's roof, the road past a pedestrian's shoulder.
// Those points project inside the nearer object's mask, and a strategy that uses them copies
// the background's depth into the object. A lidar point hidden from the camera has, in the
// image, nearer lidar points of the occluding surface just below it (the lidar looks over the
// occluder's top edge, so the occluder's last ring lies below the hidden point) or beside it
// (lateral parallax).
//
// OcclusionTest: a projection (u, v, z) is hidden when some projection of the same camera in
// the window [u - side_px, u + side_px] x [v - above_px, v + below_px] (pixels, v down) is
// nearer than z - (margin_m + margin_rel z) (that limit rounded to Scalar). The window is evaluated
// on a coarse z-buffer, CameraDepthBuffer: the minimum depth of the camera's projections per
// cell_px x cell_px pixel cell, the window covering every cell it overlaps (so it reaches up to one
// cell farther).
//
// A depth strategy requests the test by carrying an `OcclusionTest occlusion` member
// (UsesOcclusion); the generator then builds one CameraDepthBuffer per camera from the camera's
// projections that the test can see from its masks (those in OcclusionTest::reach of a mask's
// box: the same answers as from all of them) and leaves hidden projections out of that
// strategy's frustums, counting them (DetectionStats::frustum_hidden, part of frustum_removed).
// Other strategies never see the step, and painting is unchanged.
#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <limits>
#include <span>
#include <vector>

#include "mvp/camera/pixel_convention.hpp"
#include "mvp/camera/projection.hpp"
#include "mvp/core/compiler.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/grow.hpp"
#include "mvp/core/mask.hpp"
#include "mvp/core/types.hpp"

namespace mvp {

struct OcclusionTest {
  double cell_px = 4;       // z-buffer cell size, pixels
  double side_px = 8;       // window half-width, pixels
  double above_px = 0;      // window extent above the point, pixels
  double below_px = 16;     // window extent below the point, pixels
  double margin_m = 1.0;    // a nearer point must be nearer by this much, metres
  double margin_rel = 0.1;  // plus this fraction of the point's depth

  void validate() const {
    auto check = [](const char* field, double v, double lo) {
      if (!(v >= lo) || !std::isfinite(v))
        detail::fail("OcclusionTest: ", field, " = ", v, " (must be finite and >= ", lo, ")");
    };
    check("cell_px", cell_px, 1);
    check("side_px", side_px, 0);
    check("above_px", above_px, 0);
    check("below_px", below_px, 0);
    check("margin_m", margin_m, 0);
    check("margin_rel", margin_rel, 0);
    if (cell_px > 4096) detail::fail("OcclusionTest: cell_px = ", cell_px, " (must be <= 4096)");
    // Images are at most 2^15 pixels a side (camera.hpp); a larger window is meaningless, and
    // the cell arithmetic stays far from integer overflow.
    auto bound = [](const char* field, double v) {
      if (v > 65536) detail::fail("OcclusionTest: ", field, " = ", v, " (must be <= 65536)");
    };
    bound("side_px", side_px);
    bound("above_px", above_px);
    bound("below_px", below_px);
  }

  // The pixels, clipped to the image, that hold every projection whose z-buffer cell
  // CameraDepthBuffer::hidden can read for a query at a pixel of `box`: the window reaches
  // side_px, above_px and below_px beyond the query, and the cells it overlaps one cell_px
  // farther; one pixel more absorbs the rounding of the cell computation.
  PixelBox reach(PixelBox box, ImageSize size) const {
    // In long: no overflow for any finite parameters (an extent is capped at 2^40 pixels, far
    // beyond any image, so the reach still holds the box).
    const auto extent = [&](double px) {
      return static_cast<long>(std::min(std::ceil(px + cell_px) + 1, 0x1p40));
    };
    const long side = extent(side_px), above = extent(above_px), below = extent(below_px);
    return PixelBox{static_cast<int>(std::max(0L, box.x0 - side)),
                    static_cast<int>(std::max(0L, box.y0 - above)),
                    static_cast<int>(std::min(long(size.width), box.x1 + side)),
                    static_cast<int>(std::min(long(size.height), box.y1 + below))};
  }
};

// A strategy that asks the generator for the occlusion step.
template <class C>
concept UsesOcclusion = requires(const C& c) {
  { c.occlusion } -> std::convertible_to<const OcclusionTest&>;
};

namespace detail {
// value into p[0 .. n), with an AVX2 clone: its 32-byte stores (the baseline build has 16-byte
// ones) reset the z-buffer, about 500 KB a nuScenes sweep, in half the instructions.
template <class Scalar>
MVP_CLONES void fill_cells(Scalar* p, std::size_t n, Scalar value) {
  for (std::size_t i = 0; i < n; ++i) p[i] = value;
}
}  // namespace detail

// The coarse z-buffer of one camera over a rectangle of its image (the region where hidden
// tests will be asked: the camera's masks). Reused from sweep to sweep without allocating once
// it has seen its largest region.
template <class Scalar>
class CameraDepthBuffer {
 public:
  // Rebuilds from every projection of one camera; `region` (pixels) is where hidden() will be
  // asked, the buffer covers it grown by the test's window. `test` must be valid.
  void build(std::span<const ProjectedPoint<Scalar>> points, ImageSize size, PixelBox region,
             const OcclusionTest& test) {
    build_from(
        points.size(), [&](std::size_t i) -> const ProjectedPoint<Scalar>& { return points[i]; },
        size, region, test);
  }
  // The same from the projections points[i], i in `which`. hidden() answers as if built from
  // all of them wherever its window holds no cell of a projection left out: the generator
  // passes the projections in the reach (OcclusionTest::reach) of some mask box, and asks
  // only at pixels of those masks.
  void build(std::span<const ProjectedPoint<Scalar>> points, std::span<const std::uint32_t> which,
             ImageSize size, PixelBox region, const OcclusionTest& test) {
    build_from(
        which.size(),
        [&](std::size_t i) -> const ProjectedPoint<Scalar>& { return points[which[i]]; }, size,
        region, test);
  }

  // Whether a point at pixel (u, v) with camera depth z is hidden behind a nearer projection of
  // the window (OcclusionTest). Outside the built region only the cells inside count.
  bool hidden(Scalar u, Scalar v, Scalar z) const {
    const auto limit = Scalar(double(z) - test_.margin_m - test_.margin_rel * double(z));
    const auto cell_of = [&](double px) { return floor_to<long>(px * inv_cell_); };
    const long cx0 = std::max(0L, cell_of(double(u) - test_.side_px) - x0_);
    const long cx1 = std::min(cols_ - 1, cell_of(double(u) + test_.side_px) - x0_);
    const long cy0 = std::max(0L, cell_of(double(v) - test_.above_px) - y0_);
    const long cy1 = std::min(rows_ - 1, cell_of(double(v) + test_.below_px) - y0_);
    if (cx0 > cx1) return false;
    const long b0 = cx0 / kBlock, b1 = cx1 / kBlock;
    if (b1 - b0 <= 1) {
      // The window's cells lie in at most two blocks of each row (the default window, 5 cells,
      // always): first whether any row has a nearer block, without a branch per row; most
      // frustum points have none.
      bool any = false;
      for (long cy = cy0; cy <= cy1; ++cy) {
        const Scalar* blocks = block_min_.data() + cy * block_cols_;
        any |= (blocks[b0] < limit) | (blocks[b1] < limit);
      }
      if (!any) return false;
    }
    for (long cy = cy0; cy <= cy1; ++cy) {
      // A row whose blocks are all at or beyond the limit has no nearer cell: the block
      // minima (kBlock times fewer than the cells, so mostly in L1) spare most rows the scan
      // of their cells (an object sweep of nuScenes 1.04x faster; blocks of 4 or 16 the same).
      const Scalar* blocks = block_min_.data() + cy * block_cols_;
      bool nearer = false;
      for (long b = b0; b <= b1 && !nearer; ++b) nearer = blocks[b] < limit;
      if (!nearer) continue;
      const Scalar* row = min_depth_.data() + cy * cols_;
      for (long cx = cx0; cx <= cx1; ++cx)
        if (row[cx] < limit) return true;
    }
    return false;
  }

 private:
  template <class PointAt>
  void build_from(std::size_t n, PointAt&& point_at, ImageSize size, PixelBox region,
                  const OcclusionTest& test) {
    test_ = test;
    inv_cell_ = 1 / test.cell_px;
    const auto cell_of = [&](double px) { return floor_to<long>(px * inv_cell_); };
    const PixelBox clip{0, 0, size.width, size.height};
    // The cells a query anywhere in the region can reach, clipped to the image.
    x0_ = cell_of(std::max<double>(clip.x0, region.x0 - test.side_px));
    y0_ = cell_of(std::max<double>(clip.y0, region.y0 - test.above_px));
    const long x1 = cell_of(std::min<double>(clip.x1, region.x1 + test.side_px));
    const long y1 = cell_of(std::min<double>(clip.y1, region.y1 + test.below_px));
    cols_ = region.empty() ? 0 : std::max(0L, x1 - x0_ + 1);
    rows_ = region.empty() ? 0 : std::max(0L, y1 - y0_ + 1);
    block_cols_ = (cols_ + kBlock - 1) / kBlock;
    const auto cells = static_cast<std::size_t>(cols_ * rows_),
               blocks = static_cast<std::size_t>(block_cols_ * rows_);
    detail::grow(min_depth_, cells);
    detail::grow(block_min_, blocks);
    detail::fill_cells(min_depth_.data(), cells, kInf);
    detail::fill_cells(block_min_.data(), blocks, kInf);
    // A cell's worth of pixels around the buffer, in Scalar: a projection beyond it lies in no
    // cell of the buffer whatever the rounding, and is skipped before the exact cell test
    // below (70 % of a camera's projections on nuScenes when built from all of them).
    const auto lo_u = Scalar((double(x0_) - 1) * test.cell_px),
               hi_u = Scalar((double(x0_ + cols_) + 1) * test.cell_px),
               lo_v = Scalar((double(y0_) - 1) * test.cell_px),
               hi_v = Scalar((double(y0_ + rows_) + 1) * test.cell_px);
    for (std::size_t i = 0; i < n; ++i) {
      const ProjectedPoint<Scalar>& p = point_at(i);
      if (p.u < lo_u || p.u >= hi_u || p.v < lo_v || p.v >= hi_v) continue;
      const long cx = cell_of(double(p.u)) - x0_, cy = cell_of(double(p.v)) - y0_;
      if (cx < 0 || cy < 0 || cx >= cols_ || cy >= rows_) continue;
      Scalar& z = min_depth_[static_cast<std::size_t>(cy * cols_ + cx)];
      z = std::min(z, p.depth);
      Scalar& b = block_min_[static_cast<std::size_t>(cy * block_cols_ + cx / kBlock)];
      b = std::min(b, p.depth);
    }
  }

  static constexpr Scalar kInf = std::numeric_limits<Scalar>::infinity();
  OcclusionTest test_;
  double inv_cell_ = 1;
  long x0_ = 0, y0_ = 0, cols_ = 0, rows_ = 0;  // cells, relative to the image's cell grid
  std::vector<Scalar> min_depth_;    // rows_ x cols_ (at least), +inf where no projection
  static constexpr long kBlock = 8;  // cells per block of a row
  long block_cols_ = 0;
  std::vector<Scalar> block_min_;  // rows_ x block_cols_ (at least): minima of kBlock cells
};

}  // namespace mvp
