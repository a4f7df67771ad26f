#pragma once
// The DepthCompletion concept: how a sampled pixel of a mask gets its depth from the lidar points
// that project into the mask (the mask's frustum).
//
//   c.prepare(frustum, scratch) -> size_t, or c.prepare(frustum, mask, scratch) -> size_t
//       called once per mask before the image grid is built; may remove points from the
//       frustum (in place, keeping their order) and returns how many it removed. Strategies
//       that use every point do nothing and return 0. A strategy that needs the mask itself
//       (where a point lies in it) takes the second form; detail::prepare_frustum calls
//       whichever a strategy has.
//   c.estimate(view, index, uv, scratch) -> optional<DepthEstimate>
//       the depth (camera z, metres) at continuous pixel uv, from the frustum `view` and a
//       PixelIndex (index/pixel_index.hpp) built over view.uv, for any index type (a strategy's
//       estimate is a template over it; the generator uses ImageGrid, the tests also a brute-
//       force index); nullopt when no usable neighbour lies within the strategy's
//       max_pixel_distance (the generator then makes no virtual point and counts the sample).
//
// Strategies are small value types carrying their parameters; they are const and thread-safe;
// per-thread memory lives in CompletionScratch.
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "mvp/core/error.hpp"
#include "mvp/core/mask.hpp"
#include "mvp/core/types.hpp"
#include "mvp/index/image_grid.hpp"
#include "mvp/index/pixel_index.hpp"

namespace mvp {

// The frustum of one mask as the generator gathers it: parallel arrays in increasing point
// index. uv are the pixel positions used for neighbour search (continuous projections, or
// pixel-snapped ones in parity mode).
template <class Scalar>
struct FrustumBuffers {
  std::vector<Vec2<Scalar>> uv;
  std::vector<Scalar> depth;      // camera-frame z, metres
  std::vector<PointIndex> index;  // index into the input cloud
  std::size_t size() const { return index.size(); }
  void clear() {
    uv.clear();
    depth.clear();
    index.clear();
  }
  // Keeps the points i with keep(i), in order.
  template <class Keep>
  std::size_t compact(Keep&& keep) {
    std::size_t out = 0;
    for (std::size_t i = 0; i < index.size(); ++i) {
      if (!keep(i)) continue;
      uv[out] = uv[i];
      depth[out] = depth[i];
      index[out] = index[i];
      ++out;
    }
    const std::size_t removed = index.size() - out;
    uv.resize(out);
    depth.resize(out);
    index.resize(out);
    return removed;
  }
};

template <class Scalar>
struct FrustumView {
  std::span<const Vec2<Scalar>> uv;
  std::span<const Scalar> depth;
  std::span<const PointIndex> index;
  explicit FrustumView(const FrustumBuffers<Scalar>& f)
      : uv(f.uv), depth(f.depth), index(f.index) {}
  std::size_t size() const { return index.size(); }
};

template <class Scalar>
struct DepthEstimate {
  Scalar depth;           // camera-frame z of the virtual point, metres
  PointIndex source;      // the input point the estimate leans on most (the nearest one used)
  Scalar pixel_distance;  // pixels from the sample to that point
};

template <class Scalar>
struct CompletionScratch {
  std::vector<Neighbor<Scalar>> neighbors;
  std::vector<Scalar> values;
  std::vector<std::uint32_t> order;
  std::vector<std::uint64_t> keys;  // sort keys (ObjectDepthModel)
};

// The strategy's prepare step given the mask (MaskPrepare) or without it (FrustumPrepare).
template <class C, class Scalar>
concept MaskPrepare = requires(const C& c, FrustumBuffers<Scalar>& frustum,
                               const InstanceMask& mask, CompletionScratch<Scalar>& scratch) {
  { c.prepare(frustum, mask, scratch) } -> std::convertible_to<std::size_t>;
};
template <class C, class Scalar>
concept FrustumPrepare = requires(const C& c, FrustumBuffers<Scalar>& frustum,
                                  CompletionScratch<Scalar>& scratch) {
  { c.prepare(frustum, scratch) } -> std::convertible_to<std::size_t>;
};

// Checked with the index the strategy will be queried through (ImageGrid by default).
template <class C, class Scalar, class Index = ImageGrid<Scalar>>
concept DepthCompletion = PixelIndex<Index, Scalar> &&
    (MaskPrepare<C, Scalar> ||
     FrustumPrepare<C, Scalar>)&&requires(const C& c, const FrustumView<Scalar>& view,
                                          const Index& index, const Vec2<Scalar>& uv,
                                          CompletionScratch<Scalar>& scratch) {
  { C::name } -> std::convertible_to<std::string_view>;
  { c.estimate(view, index, uv, scratch) } -> std::same_as<std::optional<DepthEstimate<Scalar>>>;
};

// Base of the strategies that use every frustum point: prepare() removes nothing.
struct UsesEveryPoint {
  template <class Scalar>
  std::size_t prepare(FrustumBuffers<Scalar>&, CompletionScratch<Scalar>&) const {
    return 0;
  }
};

namespace detail {
// c.prepare with the mask if the strategy takes it, else without.
template <class C, class Scalar>
std::size_t prepare_frustum(const C& c, FrustumBuffers<Scalar>& frustum, const InstanceMask& mask,
                            CompletionScratch<Scalar>& scratch) {
  if constexpr (MaskPrepare<C, Scalar>)
    return c.prepare(frustum, mask, scratch);
  else
    return c.prepare(frustum, scratch);
}

// The clusters of ascending depths depth(0) <= ... <= depth(n - 1): a cluster ends where the
// next depth is more than gap_m + gap_rel * depth(i) metres farther. Calls visit(begin, end)
// for each cluster [begin, end), nearest first, until visit returns false.
template <class DepthAt, class Visit>
void for_each_depth_cluster(std::size_t n, DepthAt&& depth, double gap_m, double gap_rel,
                            Visit&& visit) {
  std::size_t begin = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (i + 1 < n && double(depth(i + 1)) - double(depth(i)) <= gap_m + gap_rel * double(depth(i)))
      continue;
    if (!visit(begin, i + 1)) return;
    begin = i + 1;
  }
}

// max_pixel_distance (pixels, +inf = unlimited) as the squared limit of a grid query.
template <class Scalar>
Scalar sq_limit(double max_pixel_distance) {
  if (!(max_pixel_distance < std::numeric_limits<double>::infinity()))
    return std::numeric_limits<Scalar>::infinity();
  return Scalar(max_pixel_distance * max_pixel_distance);
}
template <class Scalar>
void check_max_pixel_distance(const char* who, double d) {
  if (!(d > 0)) fail(who, ": max_pixel_distance = ", d, " (must be > 0)");
}
// The up-to-k nearest frustum points to uv within max_pixel_distance, nearest first, in
// scratch.neighbors (grown once, then reused).
template <class Scalar, PixelIndex<Scalar> Index>
std::span<const Neighbor<Scalar>> nearest_k(const Index& index, const Vec2<Scalar>& uv, int k,
                                            double max_pixel_distance,
                                            CompletionScratch<Scalar>& s) {
  const auto kk = static_cast<std::size_t>(k);
  if (s.neighbors.size() < kk) s.neighbors.resize(kk);
  const std::size_t n = index.knn(uv, kk, std::span<Neighbor<Scalar>>(s.neighbors.data(), kk),
                                  sq_limit<Scalar>(max_pixel_distance));
  return {s.neighbors.data(), n};
}
// The estimate that copies neighbour nb's depth unchanged.
template <class Scalar>
DepthEstimate<Scalar> copy_of(const FrustumView<Scalar>& f, const Neighbor<Scalar>& nb) {
  return {f.depth[nb.index], f.index[nb.index], std::sqrt(nb.sq_dist)};
}
}  // namespace detail

}  // namespace mvp
