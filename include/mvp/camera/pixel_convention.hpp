#pragma once
// Pixel conventions: which continuous image coordinates count as "in the image", which integer
// pixel a coordinate belongs to, and where an integer pixel is unprojected. Both conventions
// assign the coordinate u to column floor(u); they differ in the first column kept and in the
// coordinate a sampled pixel stands for.
//
//   StandardPixels   in image iff 0 <= u < W and 0 <= v < H; pixel (i, j) covers
//                    [i, i+1) x [j, j+1) and is unprojected at its centre (i + 0.5, j + 0.5).
//                    This is the convention of the verified counts in data/.
//   ReferencePixels  the reference implementation (tianweiy/MVP projectionV2): pixel =
//                    (floor(u), floor(v)), kept iff 0 < floor(u) < W and 0 < floor(v) < H,
//                    i.e. 1 <= u < W, 1 <= v < H (row 0 and column 0 are dropped), and an
//                    integer pixel (i, j) is unprojected at (i, j) itself.
//
// Both require depth z > 0 (checked by the projection, not here).
#include <cmath>
#include <concepts>
#include <string_view>
#include <type_traits>

#include "mvp/core/lanes.hpp"
#include "mvp/core/types.hpp"

namespace mvp {

struct StandardPixels {
  static constexpr std::string_view name = "standard";
  static constexpr int first = 0;        // first column/row kept
  static constexpr double centre = 0.5;  // offset of the unprojected point inside a pixel
};

struct ReferencePixels {
  static constexpr std::string_view name = "reference";
  static constexpr int first = 1;
  static constexpr double centre = 0.0;
};

template <class C>
concept PixelConvention = requires {
  { C::name } -> std::convertible_to<std::string_view>;
  { C::first } -> std::convertible_to<int>;
  { C::centre } -> std::convertible_to<double>;
};
static_assert(PixelConvention<StandardPixels>);
static_assert(PixelConvention<ReferencePixels>);

// In-image test of a continuous coordinate under convention C (false for NaN), into `in`. T is a
// Scalar (`in` a bool) or a vector of lanes (core/lanes.hpp; `in` a lane mask).
// width and height are the image's, as Scalar (a loop converts them once).
template <PixelConvention C, class T, class Scalar = lane_scalar_t<T>>
inline void in_image_into(const T& u, const T& v, Scalar width, Scalar height, lane_bool_t<T>& in) {
  // Bitwise & keeps the test branch-free inside the projection loop.
  in = (u >= Scalar(C::first)) & (u < width) & (v >= Scalar(C::first)) & (v < height);
}
template <PixelConvention C, class T>
inline void in_image_into(const T& u, const T& v, ImageSize size, lane_bool_t<T>& in) {
  using Scalar = lane_scalar_t<T>;
  in_image_into<C>(u, v, Scalar(size.width), Scalar(size.height), in);
}
template <PixelConvention C, class Scalar>
inline bool in_image(Scalar u, Scalar v, ImageSize size) {
  bool in;
  in_image_into<C>(u, v, size, in);
  return in;
}
// floor(t) converted to Int. Truncation is floor for t >= 0, and the baseline x86-64 build has
// no rounding instruction (SSE4.1): std::floor is a libm call there, which cost the occlusion
// step's z-buffer 13 % of a sweep (docs/BENCHMARKS.md). Negative t still goes through floor.
template <class Int, class Scalar>
inline Int floor_to(Scalar t) {
  return t >= 0 ? static_cast<Int>(t) : static_cast<Int>(std::floor(t));
}

// The integer pixel of an in-image coordinate: (floor(u), floor(v)).
template <class Scalar>
inline int pixel_of(Scalar u) {
  return floor_to<int>(u);
}

// pixel_of for a coordinate known to be in the image (u >= 0 under both conventions), where
// truncation is floor: the baseline x86-64 build has no rounding instruction (SSE4.1) and calls
// libm's floor, which was 5 % of a sweep's instructions in the generator's frustum build.
template <class Scalar>
inline int pixel_of_in_image(Scalar u) {
  return static_cast<int>(u);
}

// The continuous coordinate an integer pixel is unprojected at.
template <PixelConvention C, class Scalar>
inline Scalar pixel_coordinate(int i) {
  return Scalar(i) + Scalar(C::centre);
}

}  // namespace mvp
