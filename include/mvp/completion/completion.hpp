#pragma once
// The DepthCompletion concept: how a sampled pixel of a mask gets its depth from the lidar points
// that project into the mask (the mask's frustum).
//
//   c.prepare(frustum, scratch) -> size_t
//       called once per mask before the image grid is built; may remove points from the
//       frustum (in place, keeping their order) and returns how many it removed. Strategies
//       that use every point do nothing and return 0.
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
};

// Checked with the index the strategy will be queried through (ImageGrid by default).
template <class C, class Scalar, class Index = ImageGrid<Scalar>>
concept DepthCompletion = PixelIndex<Index, Scalar> &&
    requires(const C& c, FrustumBuffers<Scalar>& frustum, const FrustumView<Scalar>& view,
             const Index& index, const Vec2<Scalar>& uv, CompletionScratch<Scalar>& scratch) {
  { C::name } -> std::convertible_to<std::string_view>;
  { c.prepare(frustum, scratch) } -> std::convertible_to<std::size_t>;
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
