#pragma once
// AnyModel<Scalar>: a camera model that holds any model of CameraModels<Scalar> (a std::variant,
// after basalt's GenericCamera and COLMAP's run-time model switch), so that one generator serves
// a rig that mixes models, e.g. pinhole front cameras with a fisheye rear camera. It meets
// CameraModel itself: project() and unproject() dispatch on the held model.
//
// Cost: the batch projection (camera/projection.hpp) dispatches once per camera and then runs
// the held model's own loop, so a sweep projects as fast as with the concrete model; the
// per-sample unprojection of the generator dispatches per call (docs/BENCHMARKS.md measures
// both against a pinhole-only rig). A rig of one model should still use that model's type.
#include <optional>
#include <span>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>

#include "mvp/camera/camera_model.hpp"
#include "mvp/camera/models.hpp"
#include "mvp/core/types.hpp"

namespace mvp {

template <class Scalar_>
class AnyModel {
 public:
  using Scalar = Scalar_;
  using Models = CameraModels<Scalar>;
  using Variant = typename Models::template apply<std::variant>;
  static constexpr std::string_view name = "any";

  // Implicit from any listed model, so that Camera<AnyModel<S>>{Pinhole<S>(...), ...} works.
  template <class M>
  requires std::is_constructible_v<Variant, M> &&
      (!std::is_same_v<std::decay_t<M>, AnyModel>)AnyModel(M&& model)
      : model_(std::forward<M>(model)) {}  // NOLINT(google-explicit-constructor)

  // The model named `model_name` (camera/models.hpp), e.g. from calib.json.
  static AnyModel from_name(std::string_view model_name, Scalar fx, Scalar fy, Scalar cx, Scalar cy,
                            std::span<const Scalar> distortion) {
    return with_camera_model<Scalar>(model_name, fx, fy, cx, cy, distortion,
                                     [](auto model) { return AnyModel(std::move(model)); });
  }

  std::optional<Vec2<Scalar>> project(const Vec3<Scalar>& p_cam) const {
    return std::visit([&](const auto& m) { return m.project(p_cam); }, model_);
  }
  std::optional<Vec3<Scalar>> unproject(const Vec2<Scalar>& uv, Scalar depth) const {
    return std::visit([&](const auto& m) { return m.unproject(uv, depth); }, model_);
  }

  // f(model) with the held model's concrete type.
  template <class F>
  decltype(auto) visit(F&& f) const {
    return std::visit(std::forward<F>(f), model_);
  }
  // The held model's name ("pinhole", "opencv", "fisheye").
  std::string_view model_name() const {
    return visit([](const auto& m) { return std::decay_t<decltype(m)>::name; });
  }
  // The held model if it is an M, else null.
  template <class M>
  const M* get_if() const {
    return std::get_if<M>(&model_);
  }

  template <class Scalar2>
  AnyModel<Scalar2> cast() const {
    return visit([](const auto& m) { return AnyModel<Scalar2>(m.template cast<Scalar2>()); });
  }

 private:
  Variant model_;
};

using AnyModelf = AnyModel<float>;
using AnyModeld = AnyModel<double>;
static_assert(CameraModel<AnyModelf>);
static_assert(CameraModel<AnyModeld>);

// True for AnyModel<S>: code that can run a concrete model's loop dispatches once (projection).
template <class M>
inline constexpr bool is_any_model_v = false;
template <class Scalar>
inline constexpr bool is_any_model_v<AnyModel<Scalar>> = true;

}  // namespace mvp
