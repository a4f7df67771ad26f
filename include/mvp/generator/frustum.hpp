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
//   F::exclusive  false: every containing mask; true: the first in list order. The generator
//                 implements the rule (generator.hpp, build_frustums).
#include <concepts>
#include <string_view>

namespace mvp {

struct AllMasks {
  static constexpr std::string_view name = "all_masks";
  static constexpr bool exclusive = false;
};

struct FirstOwner {
  static constexpr std::string_view name = "first_owner";
  static constexpr bool exclusive = true;
};

template <class F>
concept FrustumPolicy = requires {
  { F::name } -> std::convertible_to<std::string_view>;
  { F::exclusive } -> std::convertible_to<bool>;
};
static_assert(FrustumPolicy<AllMasks>);
static_assert(FrustumPolicy<FirstOwner>);

}  // namespace mvp
