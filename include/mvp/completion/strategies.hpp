#pragma once
// The depth-completion strategies of mvp, listed once (core/type_list.hpp). The tool's --depth
// names, help text and error message, `mvp eval-depth`'s default set, the strategy tests and
// the generator benchmarks all derive from DepthStrategies, in this order. A new strategy is its
// header plus one entry here (docs/DESIGN.md, "How to add").
//
// make_depth_strategy<C>(options) builds a listed strategy with its default parameters and the
// run-time options that every strategy shares: a strategy with a `max_pixel_distance` member
// gets the option's value (validated), one with a depth model (`model.border_px`) the mask
// border, and a wrapper with an `inner` strategy (Foreground, ObjectDepth) passes the options
// on to it. A strategy whose defaults are not what the tool should run
// specialises nothing: it changes its defaults.
#include <cmath>
#include <limits>
#include <optional>

#include "mvp/completion/bilinear.hpp"
#include "mvp/completion/completion.hpp"
#include "mvp/completion/foreground.hpp"
#include "mvp/completion/knn_idw.hpp"
#include "mvp/completion/nearest.hpp"
#include "mvp/completion/object.hpp"
#include "mvp/core/type_list.hpp"

namespace mvp {

using ForegroundBilinear = Foreground<BilinearDepth>;

using DepthStrategies = TypeList<NearestDepth, KnnInverseDistance, BilinearDepth, ForegroundNearest,
                                 ForegroundBilinear, ObjectNearest>;

struct StrategyOptions {
  // Pixels; no virtual point for a sample whose depth source is farther (+inf: no limit).
  double max_pixel_distance = std::numeric_limits<double>::infinity();
  // Pixels the masks may bleed over their objects, for strategies with a depth model that
  // discounts the mask's border band (ObjectDepth); unset: the strategy's default.
  std::optional<int> mask_border_px = std::nullopt;
};

template <class C>
C make_depth_strategy(const StrategyOptions& options) {
  C c{};
  if constexpr (requires { c.max_pixel_distance; }) {
    detail::check_max_pixel_distance<double>(C::name.data(), options.max_pixel_distance);
    c.max_pixel_distance = options.max_pixel_distance;
  }
  if constexpr (requires { c.model.border_px; })
    if (options.mask_border_px) {
      c.model.border_px = *options.mask_border_px;
      c.model.validate();
    }
  if constexpr (requires { c.inner; }) c.inner = make_depth_strategy<decltype(c.inner)>(options);
  return c;
}

namespace detail {
template <class... Cs>
constexpr bool all_strategies(TypeList<Cs...>) {
  return ((DepthCompletion<Cs, float> && DepthCompletion<Cs, double>)&&...);
}
}  // namespace detail
static_assert(detail::all_strategies(DepthStrategies{}));
static_assert(ForegroundBilinear::name == "foreground_bilinear");

}  // namespace mvp
