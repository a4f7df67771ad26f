#pragma once
// The "segmentation" entry of a COCO-style detection result in JSON, {"size": [height, width],
// "counts": "<compressed string>" | [run, run, ...]} (coco_rle.hpp), read into a CocoRle with
// every value range-checked before it is narrowed: a size that is not two integers in
// 0..2^31-1 (2^32 + 375 must not wrap to 375), counts that are not integers or do not fit
// int64, more counts than height * width + 1. Sums and signs are checked by coco_rle_decode.
// Errors are mvp::Error starting with `what` ("d.json[3].segmentation") and naming the field.
// Needs nlohmann_json (target mvp::io).
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "mvp/core/error.hpp"
#include "mvp/io/coco_rle.hpp"

namespace mvp::io {

template <class Json>
CocoRle coco_rle_from_json(const Json& seg, std::string_view what) {
  if (!seg.is_object())
    mvp::detail::fail(what, ": expected {\"size\": [height, width], \"counts\": ...}");
  const auto size_it = seg.find("size");
  if (size_it == seg.end() || !size_it->is_array() || size_it->size() != 2)
    mvp::detail::fail(what, ".size: expected [height, width]");
  std::int64_t hw[2] = {0, 0};
  for (std::size_t i = 0; i < 2; ++i) {
    const Json& v = (*size_it)[i];
    const bool in_range =
        (v.is_number_unsigned() && v.template get<std::uint64_t>() <= 0x7fffffffu) ||
        (v.is_number_integer() && !v.is_number_unsigned() && v.template get<std::int64_t>() >= 0 &&
         v.template get<std::int64_t>() <= 0x7fffffff);
    if (!in_range)
      mvp::detail::fail(what, ".size[", i, "]: ", v.dump(), " (need an integer in 0..2^31-1)");
    hw[i] = v.template get<std::int64_t>();
  }
  CocoRle rle;
  rle.size = {static_cast<int>(hw[1]), static_cast<int>(hw[0])};
  const auto max_counts = static_cast<std::size_t>(hw[0] * hw[1] + 1);
  const auto counts_it = seg.find("counts");
  if (counts_it == seg.end()) mvp::detail::fail(what, ".counts: missing");
  const std::string cw = std::string(what) + ".counts";
  if (counts_it->is_string()) {
    rle.counts =
        coco_rle_decompress(counts_it->template get_ref<const std::string&>(), cw, max_counts);
  } else if (counts_it->is_array()) {
    if (counts_it->size() > max_counts)
      mvp::detail::fail(cw, ": ", counts_it->size(),
                        " counts, more than height * width + 1 = ", max_counts);
    rle.counts.reserve(counts_it->size());
    for (std::size_t i = 0; i < counts_it->size(); ++i) {
      const Json& v = (*counts_it)[i];
      if (!v.is_number_integer() ||
          (v.is_number_unsigned() &&
           v.template get<std::uint64_t>() >
               static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())))
        mvp::detail::fail(cw, "[", i, "]: ", v.dump(), " (need an integer)");
      rle.counts.push_back(v.template get<std::int64_t>());
    }
  } else {
    mvp::detail::fail(cw, ": expected a string or a list of integers");
  }
  return rle;
}

}  // namespace mvp::io
