#pragma once
// The camera models of mvp, listed once (core/type_list.hpp). AnyModel (any_model.hpp), the
// "model" names that calib.json accepts, the tool's and the Python module's model choice and
// the tests that run over every model all derive from this list. A new model is its header
// (meeting CameraModel, with the by-name constructor of camera_model.hpp) plus one entry here;
// the tests and the projection benchmark then ask for its cases (docs/DESIGN.md, "How to add").
#include <optional>
#include <span>
#include <string_view>
#include <type_traits>

#include "mvp/camera/camera_model.hpp"
#include "mvp/camera/fisheye.hpp"
#include "mvp/camera/opencv.hpp"
#include "mvp/camera/pinhole.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/type_list.hpp"

namespace mvp {

template <class Scalar>
using CameraModels = TypeList<Pinhole<Scalar>, OpenCvRadTan<Scalar>, Fisheye<Scalar>>;

// Builds the model named `name` from pixels fx, fy, cx, cy and the model's distortion
// coefficients and hands it to f (f(model) for the concrete type); throws mvp::Error for an
// unknown name (listing the known ones) or coefficients the model does not take.
template <class Scalar, class F>
auto with_camera_model(std::string_view name, Scalar fx, Scalar fy, Scalar cx, Scalar cy,
                       std::span<const Scalar> distortion, F&& f) {
  using Result = decltype(f(Pinhole<Scalar>(fx, fy, cx, cy)));
  if constexpr (std::is_void_v<Result>) {
    if (!visit_by_name<CameraModels<Scalar>>(name,
                                             [&]<class M>() { f(M(fx, fy, cx, cy, distortion)); }))
      detail::fail("camera model '", name, "' is unknown (", joined_names<CameraModels<Scalar>>(),
                   ")");
  } else {
    std::optional<Result> out;
    if (!visit_by_name<CameraModels<Scalar>>(
            name, [&]<class M>() { out.emplace(f(M(fx, fy, cx, cy, distortion))); }))
      detail::fail("camera model '", name, "' is unknown (", joined_names<CameraModels<Scalar>>(),
                   ")");
    return std::move(*out);
  }
}

}  // namespace mvp
