#pragma once
// Bilinear: bilinear interpolation of inverse depth over a quadrilateral of frustum points
// around the sample. For a plane seen by a pinhole camera, 1/z is an affine function of the
// pixel coordinates, and bilinear interpolation of an affine function over any quadrilateral is
// exact, so planes (and, to first order, any smooth surface) are reproduced, where copying the
// nearest depth makes a staircase.
//
// Exact scheme, for a sample q:
//  1. Take the `candidates` nearest frustum points within max_pixel_distance (none -> nullopt;
//     one at distance 0 -> its depth).
//  2. In each quadrant around q (A: du < 0, dv < 0; B: du >= 0, dv < 0; C: du >= 0, dv >= 0;
//     D: du < 0, dv >= 0; v grows downwards) keep the nearest candidate.
//  3. All four present: solve q = (1-s)(1-t) A + s(1-t) B + s t C + (1-s) t D for (s, t) in
//     [0, 1]^2 (the quadratic of inverse bilinear interpolation, in double); then
//     1/z = (1-s)(1-t)/z_A + s(1-t)/z_B + s t/z_C + (1-s) t/z_D.
//  4. Otherwise, or if step 3 has no solution (a folded quadrilateral): barycentric
//     interpolation of 1/z in the first of the triangles ABC, ACD, ABD, BCD (of the corners
//     present) that contains q and is not degenerate.
//  5. Otherwise (q outside every triangle, e.g. at the edge of the frustum): the least-squares
//     affine fit 1/z = a + b du + c dv over all candidates (still exact on a plane), if the
//     candidates are not collinear and the fit gives a depth within [z_min / 2, 2 z_max] of
//     the candidates; else the nearest depth.
// The reported source and pixel distance are those of the nearest candidate.
#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string_view>

#include "mvp/completion/completion.hpp"
#include "mvp/core/error.hpp"

namespace mvp {

struct BilinearDepth : UsesEveryPoint {
  static constexpr std::string_view name = "bilinear";
  int candidates = 16;
  double max_pixel_distance = std::numeric_limits<double>::infinity();

  BilinearDepth() = default;
  explicit BilinearDepth(int candidates_,
                         double max_pixel_distance_ = std::numeric_limits<double>::infinity())
      : candidates(candidates_), max_pixel_distance(max_pixel_distance_) {
    if (candidates < 4) detail::fail("BilinearDepth: candidates = ", candidates, " (need >= 4)");
    detail::check_max_pixel_distance<double>("BilinearDepth", max_pixel_distance);
  }

  template <class Scalar, PixelIndex<Scalar> Index>
  std::optional<DepthEstimate<Scalar>> estimate(const FrustumView<Scalar>& f, const Index& index,
                                                const Vec2<Scalar>& uv,
                                                CompletionScratch<Scalar>& s) const {
    const auto nbs = detail::nearest_k(index, uv, candidates, max_pixel_distance, s);
    if (nbs.empty()) return std::nullopt;
    DepthEstimate<Scalar> out = detail::copy_of(f, nbs[0]);
    if (nbs[0].sq_dist == 0) return out;

    // Corners A, B, C, D (see above); -1 when the quadrant is empty.
    std::array<long, 4> corner{-1, -1, -1, -1};
    for (const Neighbor<Scalar>& nb : nbs) {
      const auto j = nb.index;
      const bool right = f.uv[j].x() >= uv.x(), below = f.uv[j].y() >= uv.y();
      const int quadrant = below ? (right ? 2 : 3) : (right ? 1 : 0);
      if (corner[static_cast<std::size_t>(quadrant)] < 0)
        corner[static_cast<std::size_t>(quadrant)] = static_cast<long>(j);
    }
    const Eigen::Vector2d q = uv.template cast<double>();
    auto pos = [&](long j) {
      return f.uv[static_cast<std::size_t>(j)].template cast<double>().eval();
    };
    auto inv = [&](long j) { return 1.0 / double(f.depth[static_cast<std::size_t>(j)]); };

    std::optional<double> inv_z;
    if (corner[0] >= 0 && corner[1] >= 0 && corner[2] >= 0 && corner[3] >= 0)
      inv_z = quad(q, pos(corner[0]), pos(corner[1]), pos(corner[2]), pos(corner[3]),
                   inv(corner[0]), inv(corner[1]), inv(corner[2]), inv(corner[3]));
    static constexpr int triangles[4][3] = {{0, 1, 2}, {0, 2, 3}, {0, 1, 3}, {1, 2, 3}};
    for (int t = 0; t < 4 && !inv_z; ++t) {
      const long a = corner[static_cast<std::size_t>(triangles[t][0])];
      const long b = corner[static_cast<std::size_t>(triangles[t][1])];
      const long c = corner[static_cast<std::size_t>(triangles[t][2])];
      if (a < 0 || b < 0 || c < 0) continue;
      inv_z = triangle(q, pos(a), pos(b), pos(c), inv(a), inv(b), inv(c));
    }
    if (!inv_z) inv_z = affine_fit(f, nbs, q);
    if (inv_z && *inv_z > 0 && std::isfinite(*inv_z)) out.depth = Scalar(1.0 / *inv_z);
    return out;
  }

 private:
  static double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() * b.y() - a.y() * b.x();
  }

  // Inverse bilinear interpolation; nullopt without a solution in [0, 1]^2.
  static std::optional<double> quad(const Eigen::Vector2d& q, const Eigen::Vector2d& a,
                                    const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                                    const Eigen::Vector2d& d, double fa, double fb, double fc,
                                    double fd) {
    const Eigen::Vector2d e = b - a, g = a - b + c - d, h = q - a, k = d - a;
    const double k2 = cross(g, k), k1 = cross(e, k) + cross(h, g), k0 = cross(h, e);
    const double scale = std::max({std::abs(k1), std::abs(k0), 1e-300});
    constexpr double tol = 1e-9;
    std::array<double, 2> roots{};
    std::size_t num_roots = 0;
    if (std::abs(k2) <= 1e-12 * scale) {
      if (std::abs(k1) <= 1e-300) return std::nullopt;
      roots[num_roots++] = -k0 / k1;
    } else {
      const double disc = k1 * k1 - 4 * k0 * k2;
      if (disc < 0) return std::nullopt;
      const double w = std::sqrt(disc);
      roots[num_roots++] = (-k1 - w) / (2 * k2);
      roots[num_roots++] = (-k1 + w) / (2 * k2);
    }
    for (std::size_t r = 0; r < num_roots; ++r) {
      const double t = roots[r];
      if (!(t >= -tol && t <= 1 + tol)) continue;
      const Eigen::Vector2d den = e + t * g, num = h - t * k;
      const double sp =
          std::abs(den.x()) >= std::abs(den.y()) ? num.x() / den.x() : num.y() / den.y();
      if (!(sp >= -tol && sp <= 1 + tol)) continue;
      return (1 - sp) * (1 - t) * fa + sp * (1 - t) * fb + sp * t * fc + (1 - sp) * t * fd;
    }
    return std::nullopt;
  }

  // Least-squares plane through (du, dv, 1/z) of the candidates, evaluated at q.
  template <class Scalar>
  static std::optional<double> affine_fit(const FrustumView<Scalar>& f,
                                          std::span<const Neighbor<Scalar>> nb,
                                          const Eigen::Vector2d& q) {
    if (nb.size() < 3) return std::nullopt;
    Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
    Eigen::Vector3d atb = Eigen::Vector3d::Zero();
    double z_min = std::numeric_limits<double>::infinity(), z_max = 0, scale = 0;
    for (const auto& n : nb) {
      const Eigen::Vector2d d = f.uv[n.index].template cast<double>() - q;
      const double z = double(f.depth[n.index]);
      const Eigen::Vector3d row(1, d.x(), d.y());
      ata += row * row.transpose();
      atb += row / z;
      z_min = std::min(z_min, z);
      z_max = std::max(z_max, z);
      scale = std::max(scale, d.squaredNorm());
    }
    // Collinear or coincident candidates leave the fit undetermined.
    const double det = ata.determinant();
    if (!(std::abs(det) > 1e-9 * double(nb.size()) * scale * scale * double(nb.size()) * 1e-3))
      return std::nullopt;
    const Eigen::Vector3d coef = ata.ldlt().solve(atb);
    const double inv_z = coef.x();  // evaluated at du = dv = 0
    if (!(inv_z > 0)) return std::nullopt;
    const double z = 1 / inv_z;
    if (!(z >= z_min / 2 && z <= 2 * z_max)) return std::nullopt;
    return inv_z;
  }

  // Barycentric interpolation; nullopt if q is outside or the triangle is degenerate.
  static std::optional<double> triangle(const Eigen::Vector2d& q, const Eigen::Vector2d& a,
                                        const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                                        double fa, double fb, double fc) {
    const double area = cross(b - a, c - a);
    if (std::abs(area) <= 1e-12 * ((b - a).squaredNorm() + (c - a).squaredNorm()))
      return std::nullopt;
    const double wa = cross(b - q, c - q) / area, wb = cross(c - q, a - q) / area;
    const double wc = 1 - wa - wb;
    constexpr double tol = -1e-9;
    if (wa < tol || wb < tol || wc < tol) return std::nullopt;
    return wa * fa + wb * fb + wc * fc;
  }
};
static_assert(DepthCompletion<BilinearDepth, float>);
static_assert(DepthCompletion<BilinearDepth, double>);

}  // namespace mvp
