#pragma once
// Nearest: the depth of the nearest frustum point in pixel space, copied unchanged (the paper's
// d_k = argmin ||p_i - s_k||, and the reference). Ties go to the lowest point index.
#include <cmath>
#include <limits>
#include <optional>
#include <string_view>

#include "mvp/completion/completion.hpp"

namespace mvp {

struct NearestDepth : UsesEveryPoint {
  static constexpr std::string_view name = "nearest";
  double max_pixel_distance = std::numeric_limits<double>::infinity();

  NearestDepth() = default;
  explicit NearestDepth(double max_pixel_distance_) : max_pixel_distance(max_pixel_distance_) {
    detail::check_max_pixel_distance<double>("NearestDepth", max_pixel_distance);
  }

  template <class Scalar, PixelIndex<Scalar> Index>
  std::optional<DepthEstimate<Scalar>> estimate(const FrustumView<Scalar>& f, const Index& index,
                                                const Vec2<Scalar>& uv,
                                                CompletionScratch<Scalar>&) const {
    const auto nb = index.nearest(uv, detail::sq_limit<Scalar>(max_pixel_distance));
    if (!nb) return std::nullopt;
    return detail::copy_of(f, *nb);
  }
};
static_assert(DepthCompletion<NearestDepth, float>);
static_assert(DepthCompletion<NearestDepth, double>);

}  // namespace mvp
