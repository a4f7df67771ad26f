#pragma once
// Neighbor: one result of a nearest / k-nearest / within-radius query of a spatial index.
// Every index of mvp reports its results in the order defined here, so that results are
// deterministic whatever the index's internal layout: by squared distance, then by point index
// (equal distances, duplicated points included, go to the lowest index).
#include <cstdint>

namespace mvp {

template <class Scalar>
struct Neighbor {
  std::uint32_t index;  // position of the point in the array the index was built from
  Scalar sq_dist;       // squared Euclidean distance to the query (pixels^2 for image indexes)

  friend bool operator==(const Neighbor&, const Neighbor&) = default;
  // The result order: (sq_dist, index) lexicographically.
  friend bool operator<(const Neighbor& a, const Neighbor& b) {
    return a.sq_dist < b.sq_dist || (a.sq_dist == b.sq_dist && a.index < b.index);
  }
};

}  // namespace mvp
