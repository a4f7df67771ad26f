#pragma once
// Frustum policies: which masks of one camera a projected lidar point joins.
//
//   AllMasks    the paper (Algorithm 1): the point joins the frustum of every mask that contains
//               its pixel, so overlapping masks share points.
//   FirstOwner  the reference: inside one camera, the first detection in list order that
//               contains the pixel owns the point (detectors list detections by descending
//               score, so this is the highest-scoring one). Across cameras each projection is
//               handled independently.
//
//   F::assign(x, y, detections, order, f) calls f(k) for the k-th entry of `order` (the camera's
//   detection indices in list order) whose mask contains pixel (x, y), in increasing k.
#include <concepts>
#include <cstdint>
#include <span>
#include <string_view>

#include "mvp/core/detection.hpp"

namespace mvp {

struct AllMasks {
  static constexpr std::string_view name = "all_masks";
  template <class F>
  static void assign(int x, int y, std::span<const Detection> detections,
                     std::span<const std::uint32_t> order, F&& f) {
    for (std::size_t k = 0; k < order.size(); ++k)
      if (detections[order[k]].mask.contains(x, y)) f(k);
  }
};

struct FirstOwner {
  static constexpr std::string_view name = "first_owner";
  template <class F>
  static void assign(int x, int y, std::span<const Detection> detections,
                     std::span<const std::uint32_t> order, F&& f) {
    for (std::size_t k = 0; k < order.size(); ++k)
      if (detections[order[k]].mask.contains(x, y)) {
        f(k);
        return;
      }
  }
};

template <class F>
concept FrustumPolicy = requires(int x, std::span<const Detection> d,
                                 std::span<const std::uint32_t> o) {
  { F::name } -> std::convertible_to<std::string_view>;
  F::assign(x, x, d, o, [](std::size_t) {});
};
static_assert(FrustumPolicy<AllMasks>);
static_assert(FrustumPolicy<FirstOwner>);

}  // namespace mvp
