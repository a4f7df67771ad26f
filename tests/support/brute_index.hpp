#pragma once
// BruteForceIndex: the PixelIndex contract (index/pixel_index.hpp) by exhaustive scan, the
// oracle that every depth strategy also runs over (test_depth_strategies.cpp) and that
// ImageGrid must equal. Distances are du * du + dv * dv in Scalar, results sorted by
// (sq_dist, index), as the contract states.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include "mvp/core/error.hpp"
#include "mvp/index/neighbor.hpp"
#include "mvp/index/pixel_index.hpp"

namespace mvp::test {

template <class Scalar>
class BruteForceIndex {
 public:
  void build(std::span<const Vec2<Scalar>> points_uv) {
    uv_.assign(points_uv.begin(), points_uv.end());
  }
  std::size_t size() const { return uv_.size(); }

  std::optional<Neighbor<Scalar>> nearest(const Vec2<Scalar>& q, Scalar max_sq_dist) const {
    std::optional<Neighbor<Scalar>> best;
    if (!valid(q, max_sq_dist)) return best;
    for (std::size_t i = 0; i < uv_.size(); ++i) {
      const Neighbor<Scalar> n = at(i, q);
      if (n.sq_dist <= max_sq_dist && (!best || n < *best)) best = n;
    }
    return best;
  }

  std::size_t knn(const Vec2<Scalar>& q, std::size_t k, std::span<Neighbor<Scalar>> out,
                  Scalar max_sq_dist) const {
    if (out.size() < k) detail::fail("BruteForceIndex::knn: out is smaller than k");
    radius(q, max_sq_dist, scratch_, /*sorted=*/false);
    const std::size_t n = std::min(k, scratch_.size());
    std::partial_sort(scratch_.begin(), scratch_.begin() + static_cast<long>(n), scratch_.end());
    std::copy_n(scratch_.begin(), n, out.begin());
    return n;
  }

  void radius(const Vec2<Scalar>& q, Scalar sq_radius, std::vector<Neighbor<Scalar>>& out) const {
    radius(q, sq_radius, out, true);
  }

 private:
  static bool valid(const Vec2<Scalar>& q, Scalar limit) {
    return std::isfinite(q.x()) && std::isfinite(q.y()) && limit >= 0;
  }
  Neighbor<Scalar> at(std::size_t i, const Vec2<Scalar>& q) const {
    const Scalar du = uv_[i].x() - q.x(), dv = uv_[i].y() - q.y();
    return {static_cast<std::uint32_t>(i), du * du + dv * dv};
  }
  void radius(const Vec2<Scalar>& q, Scalar sq_radius, std::vector<Neighbor<Scalar>>& out,
              bool sorted) const {
    out.clear();
    if (!valid(q, sq_radius)) return;
    for (std::size_t i = 0; i < uv_.size(); ++i)
      if (const Neighbor<Scalar> n = at(i, q); n.sq_dist <= sq_radius) out.push_back(n);
    if (sorted) std::sort(out.begin(), out.end());
  }

  std::vector<Vec2<Scalar>> uv_;
  mutable std::vector<Neighbor<Scalar>> scratch_;  // knn's candidates (a test index: one thread)
};

static_assert(PixelIndex<BruteForceIndex<float>, float>);
static_assert(PixelIndex<BruteForceIndex<double>, double>);

}  // namespace mvp::test
