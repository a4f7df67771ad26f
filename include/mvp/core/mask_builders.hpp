#pragma once
// Masks from a full-image label image (an instance map such as masks_derived/<cam>.png): every
// distinct value v > 0 becomes one InstanceMask, 0 is background. One pass over the image: each
// maximal horizontal run of equal non-zero values is appended to the builder of its label, so
// the cost is O(pixels + runs), whatever the number of labels. (A full-image binary mask is
// InstanceMask::from_binary in mask.hpp.)
//
// Allocates the returned masks and a label -> builder table of 2^bits entries (256 or 65536);
// meant for loading detections, not for the per-sweep hot path.
#include <algorithm>
#include <concepts>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "mvp/core/error.hpp"
#include "mvp/core/mask.hpp"
#include "mvp/core/types.hpp"

namespace mvp {

// Pixel types of label images: 8- or 16-bit unsigned (PNG's integer depths).
template <class T>
concept LabelPixel = std::same_as<T, std::uint8_t> || std::same_as<T, std::uint16_t>;
static_assert(LabelPixel<std::uint8_t> && LabelPixel<std::uint16_t> && !LabelPixel<int>);

struct LabeledMask {
  std::uint32_t label = 0;  // the pixel value in the label image (> 0)
  InstanceMask mask;
};

// Pixel (x, y) has label data[y * stride + x] (stride in elements, >= width). Returns one mask
// per label present, in increasing label order; absent labels produce nothing.
template <LabelPixel T>
std::vector<LabeledMask> masks_from_label_image(const T* data, ImageSize size, std::size_t stride) {
  if (size.width < 0 || size.height < 0)
    detail::fail("masks_from_label_image: image size ", size.width, "x", size.height,
                 " is negative");
  if (stride < static_cast<std::size_t>(size.width))
    detail::fail("masks_from_label_image: stride = ", stride, " < width = ", size.width);
  if (data == nullptr && size.width > 0 && size.height > 0)
    detail::fail("masks_from_label_image: data is null for a ", size.width, "x", size.height,
                 " image");
  constexpr std::size_t num_values = std::size_t{std::numeric_limits<T>::max()} + 1;
  std::vector<std::int32_t> slot(num_values, -1);  // label -> index into builders
  std::vector<std::pair<std::uint32_t, MaskBuilder>> builders;
  for (int y = 0; y < size.height; ++y) {
    const T* row = data + static_cast<std::size_t>(y) * stride;
    int x = 0;
    while (x < size.width) {
      const T v = row[x];
      const int begin = x;
      while (x < size.width && row[x] == v) ++x;
      if (v == T(0)) continue;
      std::int32_t& s = slot[v];
      if (s < 0) {
        s = static_cast<std::int32_t>(builders.size());
        builders.emplace_back(std::uint32_t{v}, MaskBuilder(size));
      }
      builders[static_cast<std::size_t>(s)].second.add_run(y, begin, x);
    }
  }
  std::sort(builders.begin(), builders.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<LabeledMask> out;
  out.reserve(builders.size());
  for (auto& [label, builder] : builders) out.push_back({label, std::move(builder).build()});
  return out;
}

}  // namespace mvp
