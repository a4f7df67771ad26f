#pragma once
// Per-Scalar tolerances, written once (Sophus-style) so that float and double code paths use
// thresholds that fit their precision.
#include <limits>

namespace mvp {

template <class Scalar>
struct Tolerance;

template <>
struct Tolerance<float> {
  // Max |R^T R - I| and |det R - 1| accepted for a rotation. Calibration files store float32
  // matrices (nuScenes: ~1e-7 off orthonormal) that are then composed in float.
  static constexpr float rigid = 1e-4f;
  // Convergence threshold of iterative undistortion, in normalized image coordinates.
  static constexpr float undistort = 1e-6f;
  static constexpr float epsilon = std::numeric_limits<float>::epsilon();
};

template <>
struct Tolerance<double> {
  // Loose enough for float32-rounded calibration read as double (observed 2e-7), tight enough
  // to reject any real scale or shear.
  static constexpr double rigid = 1e-6;
  static constexpr double undistort = 1e-12;
  static constexpr double epsilon = std::numeric_limits<double>::epsilon();
};

}  // namespace mvp
