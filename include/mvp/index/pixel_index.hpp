#pragma once
// The PixelIndex concept: a nearest-neighbour index over 2D pixel coordinates, the one thing
// depth-completion strategies query (after small_gicp's factors, which query any tree through
// one traits interface). ImageGrid (image_grid.hpp) is mvp's; tests run every strategy over a
// brute-force index too (tests/support/brute_index.hpp).
//
// Contract, for an index I over Scalar:
//   idx.build(points_uv)                     (re)builds over a span of Vec2<Scalar> pixel
//                                            coordinates; result indices are positions in it;
//                                            the index copies what it needs
//   idx.size()                               points indexed
//   idx.nearest(q, max_sq_dist)              the nearest point with sq_dist <= max_sq_dist
//                                            (pixels^2), as optional<Neighbor<Scalar>>
//   idx.knn(q, k, out, max_sq_dist)          the min(k, size()) nearest such points written to
//                                            out[0, n), returns n; out.size() >= k
//   idx.radius(q, sq_radius, out_vector)     every point with sq_dist <= sq_radius, replacing
//                                            the vector's contents
// Results are exact and ordered as index/neighbor.hpp defines: by sq_dist computed in Scalar as
// du * du + dv * dv, then by index (ties, duplicated points included, go to the lowest index).
// A non-finite query, a negative or NaN limit, or an empty index give no result. Queries are
// const and may run concurrently; build() may not run concurrently with anything on the index.
#include <concepts>
#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include "mvp/core/types.hpp"
#include "mvp/index/neighbor.hpp"

namespace mvp {

template <class I, class Scalar>
concept PixelIndex = requires(I& mutable_index, const I& index, std::span<const Vec2<Scalar>> pts,
                              const Vec2<Scalar>& q, std::size_t k, std::span<Neighbor<Scalar>> out,
                              Scalar sq_dist, std::vector<Neighbor<Scalar>>& all) {
  mutable_index.build(pts);
  { index.size() } -> std::convertible_to<std::size_t>;
  { index.nearest(q, sq_dist) } -> std::same_as<std::optional<Neighbor<Scalar>>>;
  { index.knn(q, k, out, sq_dist) } -> std::same_as<std::size_t>;
  index.radius(q, sq_dist, all);
};

}  // namespace mvp
