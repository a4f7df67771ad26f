#pragma once
// ObjectDepth<Inner>: depth taken only from the lidar points of the mask's own object.
//
// A virtual point labelled with a detection's class helps a detector only if it lies on that
// object. Three things put other surfaces' points into a mask's frustum (docs/ACCURACY.md):
//   * parallax: the lidar, mounted above and beside the cameras, sees background that the
//     camera sees hidden behind the object; those points project inside the object's mask;
//   * bleed: a real mask overlaps its object's outline by a few pixels (or is shifted), so its
//     border band holds points of whatever surrounds the object: background behind, the ground
//     below, an occluder in front;
//   * derived masks (box silhouettes) hold anything inside the box's outline.
// ObjectDepth removes them in three steps, then runs Inner (nearest by default) on what is left:
//
//  1. Occlusion (requested from the generator through the `occlusion` member,
//     completion/occlusion.hpp): projections that the camera cannot see, because nearer lidar
//     points of the same camera lie just below or beside them, never enter the frustum.
//  2. The object's depth model (ObjectDepthModel::apply): every frustum point is weighted by
//     how deep inside the mask it lies, w = clamp(inset - border_px, 0, max_weight) (pixels;
//     InstanceMask::inset), so that points in the border band, where bleed lives, carry no
//     weight. The sorted depths are cut into clusters at gaps wider than gap_m + gap_rel z (as
//     in Foreground, but tighter: one object is dense in depth); the object is the nearest
//     cluster whose total weight is at least min_weight_share of the heaviest cluster's, and
//     only its points are kept. Weight, not count, keeps the bleed band's occluders and
//     background from being taken for the object; the nearest of the heavy clusters, not the
//     heaviest, keeps background that the lidar sees past a sparsely hit object (and that the
//     occlusion step cannot flag without the object's points) from outweighing it.
//  3. Support: a mask none of whose points lies deeper than border_px inside it (zero total
//     weight: its frustum is only border band) gets no virtual points; all of its points count
//     as removed and the generator counts the mask's frustum as empty. So does a mask whose
//     object cluster holds fewer than min_points points (off by default).
//
// Limitations (measured in docs/ACCURACY.md): the occlusion window is in pixels, tuned for
// nuScenes- and KITTI-like rigs; a mask thinner than about 2 border_px + 1 pixels has no
// weighted pixel and gets nothing (recall); an object without any lidar point of its own
// cannot be recognised when another surface's points fill its interior.
#include <algorithm>
#include <bit>
#include <cmath>
#include <numeric>
#include <optional>
#include <span>
#include <string_view>
#include <type_traits>
#include <vector>

#include "mvp/camera/pixel_convention.hpp"
#include "mvp/completion/completion.hpp"
#include "mvp/completion/nearest.hpp"  // the default Inner
#include "mvp/completion/occlusion.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/mask.hpp"
#include "mvp/core/type_list.hpp"

namespace mvp {

namespace detail {
// order = 0 .. n - 1 sorted by ascending depth[i], ties by index: the order of < for any depths
// but NaN. For float, the (depth, index) pairs are sorted as 64-bit integers, the depth's bits
// in the high half made order-preserving (negative depths flipped, -0 taken as +0), so that the
// comparisons load nothing through the indices (an object sweep of nuScenes 1.01x faster).
template <class Scalar>
void order_by_depth(std::span<const Scalar> depth, std::vector<std::uint32_t>& order,
                    std::vector<std::uint64_t>& keys) {
  const std::size_t n = depth.size();
  order.resize(n);
  if constexpr (std::is_same_v<Scalar, float>) {
    keys.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      // -0 as +0 (and, under flush-to-zero, a denormal that compares equal to 0 as well).
      const auto bits = std::bit_cast<std::uint32_t>(depth[i] == 0.f ? 0.f : depth[i]);
      const std::uint32_t ordered = bits ^ ((0u - (bits >> 31)) | 0x80000000u);
      keys[i] = std::uint64_t{ordered} << 32 | i;
    }
    std::sort(keys.begin(), keys.end());
    for (std::size_t k = 0; k < n; ++k) order[k] = static_cast<std::uint32_t>(keys[k]);
  } else {
    std::iota(order.begin(), order.end(), std::uint32_t{0});
    std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
      return depth[a] < depth[b] || (depth[a] == depth[b] && a < b);
    });
  }
}
}  // namespace detail

struct ObjectDepthModel {
  double gap_m = 0.5;     // absolute depth gap that separates clusters, metres
  double gap_rel = 0.02;  // plus this fraction of the depth
  int border_px = 3;      // the masks' border error: points this close to an edge weigh 0
  int max_weight = 5;     // a point border_px + max_weight or more pixels inside weighs this
  double min_weight_share = 0.5;  // the object's cluster weighs at least this share of the
                                  // heaviest cluster (the nearest such cluster is the object)
  std::size_t min_points = 1;     // a mask whose object cluster holds fewer points gets nothing
                                  // (1: off; precision for recall, docs/ACCURACY.md)

  void validate() const {
    if (!(gap_m >= 0) || !std::isfinite(gap_m))
      detail::fail("ObjectDepthModel: gap_m = ", gap_m, " (must be finite and >= 0)");
    if (!(gap_rel >= 0) || !std::isfinite(gap_rel))
      detail::fail("ObjectDepthModel: gap_rel = ", gap_rel, " (must be finite and >= 0)");
    if (border_px < 0 || border_px > 1000)
      detail::fail("ObjectDepthModel: border_px = ", border_px, " (must be 0..1000)");
    if (max_weight < 1 || max_weight > 1000)
      detail::fail("ObjectDepthModel: max_weight = ", max_weight, " (must be 1..1000)");
    if (min_points < 1) detail::fail("ObjectDepthModel: min_points = 0 (must be >= 1)");
    if (!(min_weight_share > 0 && min_weight_share <= 1))
      detail::fail("ObjectDepthModel: min_weight_share = ", min_weight_share,
                   " (must be in (0, 1])");
  }

  // The weight of a frustum point at continuous pixel uv.
  template <class Scalar>
  int weight(const InstanceMask& mask, const Vec2<Scalar>& uv) const {
    const int inset = mask.inset(pixel_of(uv.x()), pixel_of(uv.y()), border_px + max_weight);
    return std::max(0, inset - border_px);
  }

  // Keeps the points of the object's cluster (in order); returns how many were removed (all of
  // them when no point has weight).
  template <class Scalar>
  std::size_t apply(FrustumBuffers<Scalar>& f, const InstanceMask& mask,
                    CompletionScratch<Scalar>& s) const {
    const std::size_t n = f.size();
    if (n == 0) return 0;
    // s.order: point indices by ascending depth (ties by index).
    detail::order_by_depth(std::span<const Scalar>(f.depth), s.order, s.keys);
    const auto depth_at = [&](std::size_t k) { return f.depth[s.order[k]]; };
    // The clusters' shape: how many, where the nearest one ends, the largest of the others.
    std::size_t clusters = 0, first_end = 0, largest_other = 0;
    detail::for_each_depth_cluster(n, depth_at, gap_m, gap_rel,
                                   [&](std::size_t begin, std::size_t end) {
                                     if (clusters++ == 0)
                                       first_end = end;
                                     else
                                       largest_other = std::max(largest_other, end - begin);
                                     return true;
                                   });
    const auto drop_all = [&] { return f.compact([](std::size_t) { return false; }); };
    if (clusters == 1 && n < min_points) return drop_all();
    if (clusters == 1) {  // one cluster: the weights only decide whether the mask has support
      for (std::size_t i = 0; i < n; ++i)
        if (weight(mask, f.uv[i]) > 0) return 0;
      return drop_all();
    }
    // s.values: the weights, by point index; the nearest cluster's first.
    s.values.resize(n);
    double first = 0;
    for (std::size_t k = 0; k < first_end; ++k) {
      s.values[s.order[k]] = Scalar(weight(mask, f.uv[s.order[k]]));
      first += double(s.values[s.order[k]]);
    }
    std::size_t best_begin = 0, best_end = first_end;
    // The nearest cluster is the object when it weighs at least the share of the most that any
    // other could (max_weight a point): the heaviest cluster weighs no more than that bound, so
    // the choice below would be the same, and the others' insets (this step's main cost) are
    // spared. first > 0 is asked too: the mask then has support (for valid parameters it
    // follows from the bound, but the generator does not validate a model set field by field).
    const double bound = std::max(first, double(max_weight) * double(largest_other));
    if (!(first > 0 && first >= min_weight_share * bound)) {
      double total = first;
      for (std::size_t k = first_end; k < n; ++k) {
        s.values[s.order[k]] = Scalar(weight(mask, f.uv[s.order[k]]));
        total += double(s.values[s.order[k]]);
      }
      if (total == 0) return drop_all();
      choose_cluster(n, depth_at, s, best_begin, best_end);
    }
    if (best_end - best_begin < min_points) return drop_all();
    // A cluster is a contiguous depth range, so its points are those with depth in [lo, hi].
    const Scalar lo = f.depth[s.order[best_begin]], hi = f.depth[s.order[best_end - 1]];
    return f.compact([&](std::size_t i) { return f.depth[i] >= lo && f.depth[i] <= hi; });
  }

 private:
  // The nearest cluster whose weight (s.values, by point index) is at least min_weight_share of
  // the heaviest cluster's, as [best_begin, best_end) of s.order.
  template <class Scalar, class DepthAt>
  void choose_cluster(std::size_t n, const DepthAt& depth_at, const CompletionScratch<Scalar>& s,
                      std::size_t& best_begin, std::size_t& best_end) const {
    const auto weight_of = [&](std::size_t begin, std::size_t end) {
      double w = 0;
      for (std::size_t k = begin; k < end; ++k) w += double(s.values[s.order[k]]);
      return w;
    };
    double heaviest = 0;
    detail::for_each_depth_cluster(n, depth_at, gap_m, gap_rel,
                                   [&](std::size_t begin, std::size_t end) {
                                     heaviest = std::max(heaviest, weight_of(begin, end));
                                     return true;
                                   });
    detail::for_each_depth_cluster(n, depth_at, gap_m, gap_rel,
                                   [&](std::size_t begin, std::size_t end) {
                                     if (weight_of(begin, end) < min_weight_share * heaviest)
                                       return true;
                                     best_begin = begin;
                                     best_end = end;
                                     return false;
                                   });
  }
};

namespace detail {
inline constexpr std::string_view object_name_prefix = "object_";
// "object" over nearest depth, else "object_<inner>".
template <class Inner>
inline constexpr std::string_view object_name =
    Inner::name == std::string_view("nearest") ? std::string_view("object")
                                               : JoinedName<object_name_prefix, Inner::name>::value;
}  // namespace detail

template <class Inner = NearestDepth>
struct ObjectDepth {
  static constexpr std::string_view name = detail::object_name<Inner>;
  OcclusionTest occlusion;  // asks the generator for the occlusion step (UsesOcclusion)
  ObjectDepthModel model;
  Inner inner;

  ObjectDepth() = default;
  ObjectDepth(OcclusionTest occlusion_, ObjectDepthModel model_, Inner inner_)
      : occlusion(occlusion_), model(model_), inner(std::move(inner_)) {
    occlusion.validate();
    model.validate();
  }

  template <class Scalar>
  std::size_t prepare(FrustumBuffers<Scalar>& f, const InstanceMask& mask,
                      CompletionScratch<Scalar>& s) const {
    const std::size_t removed = model.apply(f, mask, s);
    return removed + detail::prepare_frustum(inner, f, mask, s);
  }

  template <class Scalar, PixelIndex<Scalar> Index>
  std::optional<DepthEstimate<Scalar>> estimate(const FrustumView<Scalar>& f, const Index& index,
                                                const Vec2<Scalar>& uv,
                                                CompletionScratch<Scalar>& s) const {
    return inner.estimate(f, index, uv, s);
  }
};

using ObjectNearest = ObjectDepth<NearestDepth>;
static_assert(DepthCompletion<ObjectNearest, float>);
static_assert(DepthCompletion<ObjectNearest, double>);
static_assert(UsesOcclusion<ObjectNearest>);
static_assert(ObjectNearest::name == "object");

}  // namespace mvp
