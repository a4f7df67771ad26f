#pragma once
// InstanceMask: a compact binary instance mask of one detection. Stored as horizontal runs
// inside the mask's bounding box: for each box row, the runs [x_begin, x_end) of mask pixels,
// plus the prefix count of pixels before each row. Memory grows with the mask's outline, not
// with its area or with the image; containment is a bounding-box test plus a scan of the few
// runs of one row, and the k-th pixel (row-major order: by v, then by u) is found by a binary
// search over rows, which is what samplers need to draw without replacement.
//
// Pixel (x, y) is column x, row y of the image, (0, 0) the top-left pixel.
#include <algorithm>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "mvp/core/compiler.hpp"
#include "mvp/core/error.hpp"
#include "mvp/core/types.hpp"

namespace mvp {

// Half-open pixel rectangle [x0, x1) x [y0, y1).
struct PixelBox {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
  bool empty() const { return x1 <= x0 || y1 <= y0; }
  bool contains(int x, int y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
  friend bool operator==(const PixelBox&, const PixelBox&) = default;
};

struct PixelRun {
  std::int32_t x_begin, x_end;  // [x_begin, x_end), image columns
  friend bool operator==(const PixelRun&, const PixelRun&) = default;
};

class MaskBuilder;

class InstanceMask {
 public:
  InstanceMask() = default;

  // From a full-image binary mask: pixel (x, y) is in the mask iff data[y * stride + x] != 0.
  template <class T>
  static InstanceMask from_binary(const T* data, ImageSize size, std::size_t stride);

  ImageSize image_size() const { return image_size_; }
  // Tight bounding box of the mask pixels (empty box for an empty mask).
  PixelBox box() const { return box_; }
  std::size_t num_pixels() const { return row_pixels_.empty() ? 0 : row_pixels_.back(); }
  bool empty() const { return num_pixels() == 0; }
  std::span<const PixelRun> runs() const { return runs_; }
  // Runs of image row y (empty outside the box).
  std::span<const PixelRun> row_runs(int y) const {
    if (y < box_.y0 || y >= box_.y1) return {};
    const auto r = static_cast<std::size_t>(y - box_.y0);
    return std::span<const PixelRun>(runs_).subspan(row_start_[r],
                                                    row_start_[r + 1] - row_start_[r]);
  }

  bool contains(int x, int y) const { return box_.contains(x, y) && row_holds(x, y); }

  // How deep pixel (x, y) lies inside the mask: the smallest d >= 1 such that the pixel d steps
  // away along its row or its column is not a mask pixel, capped at `cap`; 0 for a pixel
  // outside the mask. The image edge does not count as the mask's border (an object cut by
  // it continues beyond), so a mask filling the image has every pixel at `cap`.
  int inset(int x, int y, int cap) const {
    if (!box_.contains(x, y)) return 0;
    int best = cap;
    bool inside = false;
    for (const PixelRun& run : row_runs(y)) {
      if (x >= run.x_end) continue;
      if (x < run.x_begin) break;
      inside = true;
      if (run.x_begin > 0) best = std::min(best, x - run.x_begin + 1);
      if (run.x_end < image_size_.width) best = std::min(best, run.x_end - x);
      break;
    }
    if (!inside) return 0;
    // Rows above and below: x lies inside the box's columns, so only the row's runs decide
    // (through contains(), called out of line, an object sweep took 1.03x longer).
    const auto holds = [&](int row) {
      return row >= box_.y0 && row < box_.y1 && row_holds(x, row);
    };
    for (int d = 1; d < best; ++d)
      if ((y - d >= 0 && !holds(y - d)) || (y + d < image_size_.height && !holds(y + d))) return d;
    return best;
  }

  // The k-th mask pixel in row-major order (k < num_pixels()), as (x, y).
  std::pair<int, int> pixel(std::size_t k) const {
    // row_pixels_[r] = pixels in rows before r; find the last r with row_pixels_[r] <= k. The
    // search starts at the row where k would lie if all rows were equally wide and walks from
    // there: masks are mostly blobs, whose rows change width slowly, so a few steps find it.
    // After 4 steps without the row it falls back to a binary search over the side left, so a
    // mask of very unequal rows costs one more binary search, never a walk over its height.
    // (Inside a sweep the row sums are cold: the binary search alone touched ~log2(height)
    // cache lines per sample, the walk one or two; docs/BENCHMARKS.md.)
    const std::size_t n = num_pixels();
    if (k >= n) detail::fail("InstanceMask::pixel: index ", k, " out of range ", n);
    const std::size_t rows = row_pixels_.size() - 1;
    std::size_t r = std::min(rows - 1, static_cast<std::size_t>(double(k) * row_scale_));
    auto found = [&] { return row_pixels_[r] <= k && k < row_pixels_[r + 1]; };
    for (int step = 0; step < 4 && !found(); ++step) r = row_pixels_[r] > k ? r - 1 : r + 1;
    if (!found()) {
      const auto begin = row_pixels_.begin(), at = begin + static_cast<std::ptrdiff_t>(r);
      const auto it = row_pixels_[r] > k ? std::upper_bound(begin, at, k)
                                         : std::upper_bound(at + 1, row_pixels_.end(), k);
      r = static_cast<std::size_t>(it - begin) - 1;
    }
    std::size_t rest = k - row_pixels_[r];
    const int y = box_.y0 + static_cast<int>(r);
    for (const PixelRun& run : row_runs(y)) {
      const auto len = static_cast<std::size_t>(run.x_end - run.x_begin);
      if (rest < len) return {run.x_begin + static_cast<int>(rest), y};
      rest -= len;
    }
    detail::fail("InstanceMask::pixel: index ", k, " out of range ", num_pixels());
  }

  // Number of mask pixels in the rows above image row y (0 above the box, num_pixels() below).
  std::size_t pixels_before_row(int y) const {
    if (y <= box_.y0) return 0;
    if (y >= box_.y1) return num_pixels();
    return row_pixels_[static_cast<std::size_t>(y - box_.y0)];
  }

  // Calls f(x, y) for every mask pixel in row-major order.
  template <class F>
  void for_each_pixel(F&& f) const {
    for (int y = box_.y0; y < box_.y1; ++y)
      for (const PixelRun& run : row_runs(y))
        for (int x = run.x_begin; x < run.x_end; ++x) f(x, y);
  }

  friend bool operator==(const InstanceMask& a, const InstanceMask& b) {
    return a.image_size_ == b.image_size_ && a.box_ == b.box_ && a.runs_ == b.runs_ &&
           a.row_start_ == b.row_start_;
  }

 private:
  friend class MaskBuilder;
  // Whether row y, inside the box, has a run that holds column x.
  MVP_ALWAYS_INLINE bool row_holds(int x, int y) const {
    const auto r = static_cast<std::size_t>(y - box_.y0);
    const PixelRun* run = runs_.data() + row_start_[r];
    const PixelRun* const end = runs_.data() + row_start_[r + 1];
    while (run != end && x >= run->x_end) ++run;
    return run != end && x >= run->x_begin;
  }
  ImageSize image_size_;
  PixelBox box_;
  std::vector<PixelRun> runs_;
  std::vector<std::uint32_t> row_start_;  // box height + 1 offsets into runs_
  std::vector<std::size_t> row_pixels_;   // box height + 1 prefix pixel counts
  double row_scale_ = 0;                  // box height / pixels: pixel()'s first guess
};

// Incremental construction, row by row in increasing y; runs of a row in increasing x, not
// overlapping. Used by every factory below.
class MaskBuilder {
 public:
  explicit MaskBuilder(ImageSize image_size) : image_size_(image_size) {}
  // Room for `runs` runs before build() (no effect on the result).
  void reserve(std::size_t runs) { runs_.reserve(runs); }
  void add_run(int y, int x_begin, int x_end) {
    if (x_begin >= x_end) return;
    const ImageSize s = image_size_;
    if (y < 0 || y >= s.height || x_begin < 0 || x_end > s.width)
      detail::fail("InstanceMask: run y = ", y, " x = [", x_begin, ", ", x_end, ") is outside the ",
                   s.width, "x", s.height, " image");
    if (y < last_y_ || (y == last_y_ && x_begin < last_x_end_))
      detail::fail("InstanceMask: runs must come in row-major order without overlap (y = ", y,
                   ", x_begin = ", x_begin, ")");
    if (y == last_y_ && x_begin == last_x_end_ && !runs_.empty()) {
      runs_.back().second.x_end = x_end;  // merge touching runs
    } else {
      runs_.push_back({y, PixelRun{x_begin, x_end}});
    }
    last_y_ = y;
    last_x_end_ = x_end;
  }
  InstanceMask build() &&;

 private:
  ImageSize image_size_;
  std::vector<std::pair<int, PixelRun>> runs_;
  int last_y_ = -1, last_x_end_ = 0;
};

inline InstanceMask MaskBuilder::build() && {
  InstanceMask m;
  m.image_size_ = image_size_;
  if (runs_.empty()) {
    m.row_pixels_ = {0};
    m.row_start_ = {0};
    return m;
  }
  int x0 = runs_.front().second.x_begin, x1 = runs_.front().second.x_end;
  for (const auto& [y, run] : runs_) {
    x0 = std::min(x0, run.x_begin);
    x1 = std::max(x1, run.x_end);
  }
  m.box_ = PixelBox{x0, runs_.front().first, x1, runs_.back().first + 1};
  const auto rows = static_cast<std::size_t>(m.box_.height());
  m.row_start_.assign(rows + 1, 0);
  m.row_pixels_.assign(rows + 1, 0);
  m.runs_.reserve(runs_.size());
  for (const auto& [y, run] : runs_) {
    const auto r = static_cast<std::size_t>(y - m.box_.y0);
    m.row_start_[r + 1]++;
    m.row_pixels_[r + 1] += static_cast<std::size_t>(run.x_end - run.x_begin);
    m.runs_.push_back(run);
  }
  for (std::size_t r = 0; r < rows; ++r) {
    m.row_start_[r + 1] += m.row_start_[r];
    m.row_pixels_[r + 1] += m.row_pixels_[r];
  }
  if (m.row_pixels_.back() > 0) m.row_scale_ = double(rows) / double(m.row_pixels_.back());
  return m;
}

template <class T>
InstanceMask InstanceMask::from_binary(const T* data, ImageSize size, std::size_t stride) {
  MaskBuilder b(size);
  for (int y = 0; y < size.height; ++y) {
    const T* row = data + static_cast<std::size_t>(y) * stride;
    int x = 0;
    while (x < size.width) {
      while (x < size.width && row[x] == T(0)) ++x;
      const int begin = x;
      while (x < size.width && row[x] != T(0)) ++x;
      b.add_run(y, begin, x);
    }
  }
  return std::move(b).build();
}

}  // namespace mvp
