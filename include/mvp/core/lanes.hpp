#pragma once
// Lanes<Scalar>: blocks of 8 Scalar values held as one GCC/Clang vector (vector_size), so that
// arithmetic written once for a scalar T also runs on 8 lanes: GCC compiles it to packed
// instructions (one AVX2 register for float in an MVP_CLONES copy, two SSE2 registers in the
// baseline copy). Each lane computes exactly what the scalar expression computes (IEEE
// operations lane by lane, no reassociation, no FMA without -mfma), so a batch path built on
// Lanes gives the same bits as the scalar path; tests/test_projection.cpp checks it.
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <utility>

#include "mvp/core/compiler.hpp"

namespace mvp {

template <class Scalar>
struct Lanes {
  static constexpr int count = 8;
  using Vector [[gnu::vector_size(count * sizeof(Scalar))]] = Scalar;
  // The result of a comparison of Vectors: all ones (-1) in a true lane, 0 in a false one
  // (lanes of int for float; for double, GCC's long and Clang's long long).
  using Mask = decltype(std::declval<Vector>() < std::declval<Vector>());
  using Floats [[gnu::vector_size(count * sizeof(float))]] = float;

  // 8 floats at p (any alignment), as Scalar. (Vectors are passed by reference and returned
  // through arguments: GCC warns, -Wpsabi, that a 32-byte vector by value has another ABI in
  // AVX code than in SSE code.)
  MVP_ALWAYS_INLINE static void load(const float* p, Vector& out) {
    Floats f;
    std::memcpy(&f, p, sizeof f);
    if constexpr (std::is_same_v<Scalar, float>)
      out = f;
    else
      out = __builtin_convertvector(f, Vector);
  }
  // True when any lane of m is set.
  MVP_ALWAYS_INLINE static bool any(const Mask& m) {
    std::uint64_t w[sizeof(Mask) / 8];
    std::memcpy(w, &m, sizeof w);
    std::uint64_t acc = 0;
    for (const std::uint64_t x : w) acc |= x;
    return acc != 0;
  }
};

// The element type of a scalar or of a vector of lanes (for code written once for both).
template <class T>
struct LaneScalar {
  using type = std::remove_cvref_t<decltype(std::declval<T>()[0])>;
};
template <class T>
requires std::is_arithmetic_v<T>
struct LaneScalar<T> {
  using type = T;
};
template <class T>
using lane_scalar_t = typename LaneScalar<T>::type;

// The result of comparing two T: bool for a scalar, the lane mask for a vector.
template <class T>
using lane_bool_t = std::conditional_t<std::is_arithmetic_v<T>, bool,
                                       decltype(std::declval<T>() < std::declval<T>())>;

}  // namespace mvp
