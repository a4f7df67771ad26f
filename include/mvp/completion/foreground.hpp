#pragma once
// Foreground<Inner>: a depth strategy (Inner: nearest by default) run on the frustum after the
// points that lie far behind the object were removed. A 2D mask is never exact: the mask of a
// pedestrian also covers lidar points on the wall or the ground behind them, and the lidar,
// mounted above the cameras, sees background that the camera sees hidden behind the object; a
// strategy that uses those points copies (or blends in) the background's depth. Lidar points on
// the object itself form the nearest dense cluster of depths in the frustum.
//
// ForegroundFilter::apply(), once per mask:
//  1. Sort the frustum depths z_1 <= ... <= z_n.
//  2. Cut them into clusters wherever z_{i+1} - z_i > gap_m + gap_rel * z_i.
//  3. The foreground cluster is the nearest cluster holding at least
//     max(min_points, min_fraction * n) points (if none does, the largest, nearest on ties).
//  4. Remove the points with z > z_far + margin_m + margin_rel * z_far, z_far being the
//     farthest depth of the foreground cluster. Points in front of it are kept.
// With n < min_points nothing is removed. Then Inner prepares and estimates as usual.
//
// Limitation: a small cluster in front of the object (a pole, or the few points an occluder
// leaves inside the mask) that reaches the support threshold is taken for the object.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string_view>

#include "mvp/completion/completion.hpp"
#include "mvp/completion/nearest.hpp"  // the default Inner
#include "mvp/core/error.hpp"
#include "mvp/core/type_list.hpp"

namespace mvp {

struct ForegroundFilter {
  double gap_m = 1.0;          // absolute depth gap that separates clusters, metres
  double gap_rel = 0.05;       // plus this fraction of the depth
  double min_fraction = 0.05;  // a foreground cluster holds at least this share of the points
  int min_points = 3;          // ... and at least this many
  double margin_m = 0.5;       // points up to this far behind the cluster are kept, metres
  double margin_rel = 0.05;    // plus this fraction of the cluster's far depth

  void validate() const {
    auto nonneg = [](const char* field, double v) {
      if (!(v >= 0) || !std::isfinite(v))
        detail::fail("ForegroundFilter: ", field, " = ", v, " (must be finite and >= 0)");
    };
    nonneg("gap_m", gap_m);
    nonneg("gap_rel", gap_rel);
    nonneg("margin_m", margin_m);
    nonneg("margin_rel", margin_rel);
    if (!(min_fraction >= 0 && min_fraction <= 1))
      detail::fail("ForegroundFilter: min_fraction = ", min_fraction, " (must be in [0, 1])");
    if (min_points < 1) detail::fail("ForegroundFilter: min_points = ", min_points, " (>= 1)");
  }

  // The depth limit for a frustum's sorted depths (+inf when nothing is to be removed).
  template <class Scalar>
  double depth_limit(std::span<const Scalar> sorted) const {
    const std::size_t n = sorted.size();
    if (n < static_cast<std::size_t>(min_points)) return std::numeric_limits<double>::infinity();
    const double support = std::max<double>(min_points, min_fraction * double(n));
    std::size_t best_end = 0, best_size = 0;
    detail::for_each_depth_cluster(
        n, [&](std::size_t i) { return sorted[i]; }, gap_m, gap_rel,
        [&](std::size_t begin, std::size_t end) {
          if (double(end - begin) >= support) {
            best_end = end;
            return false;
          }
          if (end - begin > best_size) {
            best_end = end;
            best_size = end - begin;
          }
          return true;
        });
    const double far = double(sorted[best_end - 1]);
    return far + margin_m + margin_rel * far;
  }

  // Removes the background points of one frustum (keeping order); returns how many.
  template <class Scalar>
  std::size_t apply(FrustumBuffers<Scalar>& f, CompletionScratch<Scalar>& s) const {
    if (f.size() < static_cast<std::size_t>(min_points)) return 0;
    s.values.assign(f.depth.begin(), f.depth.end());
    std::sort(s.values.begin(), s.values.end());
    const double limit = depth_limit<Scalar>(s.values);
    if (!(limit < std::numeric_limits<double>::infinity())) return 0;
    return f.compact([&](std::size_t i) { return double(f.depth[i]) <= limit; });
  }
};

namespace detail {
inline constexpr std::string_view foreground_name_prefix = "foreground_";
// "foreground" over the paper's nearest depth (the tool's default), else "foreground_<inner>".
template <class Inner>
inline constexpr std::string_view foreground_name =
    Inner::name == std::string_view("nearest")
        ? std::string_view("foreground")
        : JoinedName<foreground_name_prefix, Inner::name>::value;
}  // namespace detail

template <class Inner = NearestDepth>
struct Foreground {
  static constexpr std::string_view name = detail::foreground_name<Inner>;
  ForegroundFilter filter;
  Inner inner;

  Foreground() = default;
  Foreground(ForegroundFilter filter_, Inner inner_) : filter(filter_), inner(std::move(inner_)) {
    filter.validate();
  }

  template <class Scalar>
  std::size_t prepare(FrustumBuffers<Scalar>& f, const InstanceMask& mask,
                      CompletionScratch<Scalar>& s) const {
    const std::size_t removed = filter.apply(f, s);
    return removed + detail::prepare_frustum(inner, f, mask, s);
  }

  template <class Scalar, PixelIndex<Scalar> Index>
  std::optional<DepthEstimate<Scalar>> estimate(const FrustumView<Scalar>& f, const Index& index,
                                                const Vec2<Scalar>& uv,
                                                CompletionScratch<Scalar>& s) const {
    return inner.estimate(f, index, uv, s);
  }
};

using ForegroundNearest = Foreground<NearestDepth>;
static_assert(DepthCompletion<ForegroundNearest, float>);
static_assert(DepthCompletion<ForegroundNearest, double>);
static_assert(ForegroundNearest::name == "foreground");

}  // namespace mvp
