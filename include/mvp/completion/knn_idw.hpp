#pragma once
// KnnInverseDistance: inverse-distance weighting of the k nearest frustum points,
//   w_i = 1 / d_i^power,  z = sum w_i z_i / sum w_i   (d_i in pixels),
// or, by default (`inverse_depth`), of their inverse depths 1/z_i (then z = 1 / weighted mean),
// which is exact on a fronto-parallel plane either way and closer to a tilted plane's true
// depth (1/z is affine in the pixel coordinates of a plane). A neighbour at distance 0 gives
// its depth exactly. Only neighbours within max_pixel_distance are used; none -> nullopt.
// The reported source is the nearest neighbour.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string_view>

#include "mvp/completion/completion.hpp"
#include "mvp/core/error.hpp"

namespace mvp {

struct KnnInverseDistance : UsesEveryPoint {
  static constexpr std::string_view name = "knn_idw";
  int k = 4;
  double power = 2;
  bool inverse_depth = true;
  double max_pixel_distance = std::numeric_limits<double>::infinity();

  KnnInverseDistance() = default;
  KnnInverseDistance(int k_, double power_, bool inverse_depth_ = true,
                     double max_pixel_distance_ = std::numeric_limits<double>::infinity())
      : k(k_),
        power(power_),
        inverse_depth(inverse_depth_),
        max_pixel_distance(max_pixel_distance_) {
    if (k < 1) detail::fail("KnnInverseDistance: k = ", k, " (must be >= 1)");
    if (!(power >= 0) || !std::isfinite(power))
      detail::fail("KnnInverseDistance: power = ", power, " (must be finite and >= 0)");
    detail::check_max_pixel_distance<double>("KnnInverseDistance", max_pixel_distance);
  }

  template <class Scalar, PixelIndex<Scalar> Index>
  std::optional<DepthEstimate<Scalar>> estimate(const FrustumView<Scalar>& f, const Index& index,
                                                const Vec2<Scalar>& uv,
                                                CompletionScratch<Scalar>& s) const {
    const auto nbs = detail::nearest_k(index, uv, k, max_pixel_distance, s);
    if (nbs.empty()) return std::nullopt;
    const DepthEstimate<Scalar> exact = detail::copy_of(f, nbs[0]);
    if (nbs[0].sq_dist == 0) return exact;
    double sum_w = 0, sum_wz = 0;
    for (const Neighbor<Scalar>& nb : nbs) {
      const double d2 = double(nb.sq_dist);
      const double w = std::pow(d2, -power / 2);
      const double z = double(f.depth[nb.index]);
      sum_w += w;
      sum_wz += w * (inverse_depth ? 1 / z : z);
    }
    const double z = inverse_depth ? sum_w / sum_wz : sum_wz / sum_w;
    if (!(z > 0) || !std::isfinite(z)) return exact;
    return DepthEstimate<Scalar>{Scalar(z), exact.source, exact.pixel_distance};
  }
};
static_assert(DepthCompletion<KnnInverseDistance, float>);
static_assert(DepthCompletion<KnnInverseDistance, double>);

}  // namespace mvp
