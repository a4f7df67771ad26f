#pragma once
// Image<T>: a dense single-channel image owned by the synthetic scene, row-major without padding:
// pixel (x, y) (column x, row y, (0, 0) the top-left pixel) is pixels[y * width + x].
#include <cstddef>
#include <vector>

#include "mvp/core/types.hpp"

namespace mvp::sim {

template <class T>
struct Image {
  ImageSize size;
  std::vector<T> pixels;

  Image() = default;
  Image(ImageSize size_, T fill)
      : size(size_),
        pixels(static_cast<std::size_t>(size_.width) * static_cast<std::size_t>(size_.height),
               fill) {}

  std::size_t index(int x, int y) const {
    return static_cast<std::size_t>(y) * static_cast<std::size_t>(size.width) +
           static_cast<std::size_t>(x);
  }
  T& operator()(int x, int y) { return pixels[index(x, y)]; }
  const T& operator()(int x, int y) const { return pixels[index(x, y)]; }
  const T* data() const { return pixels.data(); }
  std::size_t stride() const { return static_cast<std::size_t>(size.width); }  // in elements
  friend bool operator==(const Image&, const Image&) = default;
};

}  // namespace mvp::sim
