#pragma once
// COCO run-length encoding of binary masks, to and from mvp::InstanceMask.
//
// COCO RLE (pycocotools maskApi) is column-major: the image is read down column 0, then down
// column 1, ..., and `counts` alternates runs of 0 and 1 pixels, starting with a (possibly
// empty) run of 0s; the counts sum to height * width. `size` is [height, width]. Two spellings
// of `counts` exist:
//   * uncompressed: a list of integers (CocoRle::counts);
//   * compressed: the string pycocotools writes. Each count (from the 4th on, the difference to
//     the count two places earlier, which is usually small) is split into 5-bit groups, least
//     significant first, as a two's-complement number: a group gets bit 0x20 when more groups
//     follow, and the last group's bit 0x10 is its sign. Each group is written as the character
//     48 + group, so the alphabet is '0' (48) to 'o' (111).
//
// InstanceMask stores row runs, so both directions transpose, with buffers held in a
// caller-owned CocoRleScratch that is reused across calls (it allocates only when a mask needs
// more than any before). Decoding goes straight to row runs: it walks the columns in order, and
// the rows where a column's runs differ from the previous column's (the XOR of their sorted
// boundaries) open or close a row run; one counting sort by row then gives the row-major order.
// Its cost is O(counts + rows toggled), about the mask's outline: never per pixel of the mask's
// area, never a full image. Encoding goes through a column-major bit matrix of the mask's box,
// O(counts + mask pixels).
//
// Errors (negative counts, counts not summing to height * width, characters outside the
// alphabet, a truncated string, a size beyond 32768 x 32768 or one that differs from the
// expected image size) throw
// mvp::Error; every message starts with the caller's `what` (for example
// "detections.json: CAM_FRONT[3].segmentation") and names the field.
#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mvp/core/error.hpp"
#include "mvp/core/mask.hpp"
#include "mvp/core/types.hpp"

namespace mvp::io {

struct CocoRle {
  ImageSize size;  // COCO's "size": [size.height, size.width]
  // Run lengths, column-major, starting with 0-pixels. Signed so that values parsed from JSON
  // can be validated rather than wrapped.
  std::vector<std::int64_t> counts;
  friend bool operator==(const CocoRle&, const CocoRle&) = default;
};

// Reusable buffers of coco_rle_decode and coco_rle_encode.
struct CocoRleScratch {
  std::vector<std::uint64_t> bits;  // encode: the box's bit matrix, column-major
  // decode:
  std::vector<std::int32_t> open;       // per image row: its open run's start, or -1
  bool open_dirty = false;              // a decode stopped by an exception left `open` unreset
  std::vector<std::int32_t> prev, cur;  // sorted run boundaries of two columns
  std::vector<std::array<std::int32_t, 3>> closed;  // (row, x_begin, x_end), by closing column
  std::vector<std::uint32_t> row_start;             // counting sort of `closed` by row
  std::vector<std::array<std::int32_t, 2>> sorted;  // (x_begin, x_end), row-major
};

// The compressed counts string of pycocotools' rleToString.
inline std::string coco_rle_compress(std::span<const std::int64_t> counts, std::string_view what) {
  std::string s;
  s.reserve(counts.size() * 2);
  for (std::size_t i = 0; i < counts.size(); ++i) {
    if (counts[i] < 0) mvp::detail::fail(what, ": counts[", i, "] = ", counts[i], " is negative");
    std::int64_t x = i > 2 ? counts[i] - counts[i - 2] : counts[i];
    for (bool more = true; more;) {
      auto group = static_cast<int>(x & 0x1f);
      x >>= 5;  // arithmetic shift (C++20): the sign is kept
      // Stop once the remaining bits are all copies of this group's sign bit.
      more = (group & 0x10) ? x != -1 : x != 0;
      if (more) group |= 0x20;
      s += static_cast<char>('0' + group);
    }
  }
  return s;
}

// Inverse of coco_rle_compress (pycocotools' rleFrString). Throws on characters outside
// '0'..'o', on a string that ends inside a value, on values beyond 60 bits, on negative counts
// and on more than `max_counts` counts (a mask of height * width pixels has at most
// height * width + 1, so that a long string cannot allocate more than its mask could need).
inline std::vector<std::int64_t> coco_rle_decompress(
    std::string_view s, std::string_view what,
    std::size_t max_counts = std::numeric_limits<std::size_t>::max()) {
  std::vector<std::int64_t> counts;
  std::size_t p = 0;
  while (p < s.size()) {
    if (counts.size() >= max_counts)
      mvp::detail::fail(what, ": counts string holds more than ", max_counts,
                        " counts (height * width + 1)");
    const std::size_t start = p;
    std::uint64_t x = 0;
    int shift = 0;
    for (bool more = true; more; shift += 5) {
      if (p >= s.size())
        mvp::detail::fail(what, ": counts string ends inside the value that starts at character ",
                          start);
      const char c = s[p];
      if (c < '0' || c > 'o')
        mvp::detail::fail(what, ": counts string has character '", c, "' (code ",
                          static_cast<int>(static_cast<unsigned char>(c)), ") at position ", p,
                          " outside '0'..'o'");
      if (shift > 55)
        mvp::detail::fail(what, ": counts string value at character ", start,
                          " is longer than 12 characters");
      const auto group = static_cast<std::uint64_t>(c - '0');
      x |= (group & 0x1f) << shift;
      more = (group & 0x20) != 0;
      ++p;
      if (!more && (group & 0x10)) x |= ~std::uint64_t{0} << (shift + 5);  // sign-extend
    }
    auto v = static_cast<std::int64_t>(x);
    const std::size_t i = counts.size();
    if (i > 2) v += counts[i - 2];
    if (v < 0)
      mvp::detail::fail(what, ": counts[", i, "] = ", v, " is negative (decoded from character ",
                        start, ")");
    counts.push_back(v);
  }
  return counts;
}

// Masks are at most as large as the largest camera image (Camera's 32768 x 32768), so that
// decoding never needs more than 128 MiB of scratch, whatever the counts say.
inline constexpr int coco_rle_max_side = 32768;

namespace detail {

// Calls f(begin, end) for each maximal run of 1 bits among bits [0, n) of `bits` (bit i is bit
// i % 64 of word i / 64; bits at n and beyond must be 0). Whole 0 or 1 words cost one step.
template <class F>
void for_each_bit_run(const std::uint64_t* bits, std::size_t n, F&& f) {
  std::size_t i = 0;
  while (i < n) {
    while (i < n) {
      const std::uint64_t w = bits[i / 64] >> (i % 64);
      if (w != 0) {
        i += static_cast<std::size_t>(std::countr_zero(w));
        break;
      }
      i = (i / 64 + 1) * 64;
    }
    if (i >= n) return;
    const std::size_t begin = i;
    while (i < n) {
      const std::size_t shift = i % 64;
      const auto ones = static_cast<std::size_t>(std::countr_one(bits[i / 64] >> shift));
      i += ones;
      if (shift + ones < 64) break;
    }
    i = std::min(i, n);
    f(begin, i);
  }
}

inline void check_coco_counts(const CocoRle& rle, std::string_view what) {
  if (rle.size.width < 0 || rle.size.height < 0)
    mvp::detail::fail(what, ": size = [", rle.size.height, ", ", rle.size.width, "] is negative");
  if (rle.size.width > coco_rle_max_side || rle.size.height > coco_rle_max_side)
    mvp::detail::fail(what, ": size = [", rle.size.height, ", ", rle.size.width,
                      "] exceeds the largest image, ", coco_rle_max_side, " x ", coco_rle_max_side);
  const auto total = static_cast<std::int64_t>(rle.size.width) * rle.size.height;
  std::int64_t sum = 0;
  for (std::size_t i = 0; i < rle.counts.size(); ++i) {
    const std::int64_t c = rle.counts[i];
    if (c < 0) mvp::detail::fail(what, ": counts[", i, "] = ", c, " is negative");
    if (c > total - sum)
      mvp::detail::fail(what, ": counts exceed height * width = ", total, " at counts[", i, "]");
    sum += c;
  }
  if (sum != total)
    mvp::detail::fail(what, ": counts sum to ", sum,
                      ", expected height * width = ", rle.size.height, " * ", rle.size.width, " = ",
                      total);
}

}  // namespace detail

// Decodes column-major runs into an InstanceMask of image size rle.size.
inline InstanceMask coco_rle_decode(const CocoRle& rle, std::string_view what,
                                    CocoRleScratch& scratch) {
  detail::check_coco_counts(rle, what);
  const ImageSize size = rle.size;
  const std::int32_t h = size.height;
  MaskBuilder builder(size);
  if (size.width == 0 || h == 0) return std::move(builder).build();
  // scratch.open is -1 for every row between calls (each call closes all the runs it opens);
  // only a call cut short by an exception leaves it dirty.
  if (scratch.open_dirty || scratch.open.size() < static_cast<std::size_t>(h))
    scratch.open.assign(std::max(scratch.open.size(), static_cast<std::size_t>(h)), -1);
  scratch.open_dirty = true;
  scratch.prev.clear();
  scratch.cur.clear();
  scratch.closed.clear();
  std::int32_t y_lo = h, y_hi = 0;  // rows of the pieces seen: [y_lo, y_hi)
  // Boundaries are row numbers: a column's 1-runs [b0, b1), [b2, b3), ... as b0 < b1 < b2 ...
  // (runs that touch inside a column are merged, so every boundary is a change). When column
  // x ends, the rows in the XOR of its boundaries and the previous column's changed: each
  // opens a row run at x (not open before) or closes its run at x (open before).
  // The XOR's boundaries come out of the merge in increasing order, pairing up into the
  // changed row ranges [first, second).
  auto end_column = [&](std::int32_t x) {
    const std::vector<std::int32_t>& p = scratch.prev;
    const std::vector<std::int32_t>& c = scratch.cur;
    std::int32_t changed_from = -1;  // the unpaired boundary, or -1
    auto boundary = [&](std::int32_t b) {
      if (changed_from < 0) {
        changed_from = b;
        return;
      }
      for (std::int32_t y = changed_from; y < b; ++y) {
        std::int32_t& start = scratch.open[static_cast<std::size_t>(y)];
        if (start < 0) {
          start = x;
        } else {
          scratch.closed.push_back({y, start, x});
          start = -1;
        }
      }
      changed_from = -1;
    };
    std::size_t i = 0, j = 0;
    while (i < p.size() || j < c.size()) {
      if (j == c.size() || (i < p.size() && p[i] < c[j])) {
        boundary(p[i++]);
      } else if (i == p.size() || c[j] < p[i]) {
        boundary(c[j++]);
      } else {
        ++i;  // the same boundary in both columns: no change there
        ++j;
      }
    }
    std::swap(scratch.prev, scratch.cur);
    scratch.cur.clear();
  };
  // The 1-runs, split into their pieces per column, arrive in increasing (column, row). The
  // position (x, y) advances without a division per count (most counts stay within a column
  // or reach the next one).
  std::int64_t x = 0, y = 0;  // where the next count starts: column x, row y
  std::int32_t column = 0;    // the column being gathered in scratch.cur
  for (std::size_t i = 0; i < rle.counts.size(); ++i) {
    std::int64_t rest = rle.counts[i];
    if (i % 2 == 0 || rest == 0) {
      y += rest;
      if (y >= 2 * std::int64_t{h}) {
        x += y / h;
        y %= h;
      } else if (y >= h) {
        ++x;
        y -= h;
      }
      continue;
    }
    while (rest > 0) {
      const std::int64_t take = std::min<std::int64_t>(rest, h - y);
      const auto xc = static_cast<std::int32_t>(x);
      const auto y0 = static_cast<std::int32_t>(y), y1 = static_cast<std::int32_t>(y + take);
      if (xc != column) {
        end_column(column);
        if (xc > column + 1) end_column(column + 1);  // an empty column between: all close
        column = xc;
      }
      if (!scratch.cur.empty() && scratch.cur.back() == y0)
        scratch.cur.back() = y1;  // touches the previous run of this column
      else
        scratch.cur.insert(scratch.cur.end(), {y0, y1});
      y_lo = std::min(y_lo, y0);
      y_hi = std::max(y_hi, y1);
      rest -= take;
      y += take;
      if (y == h) {
        y = 0;
        ++x;
      }
    }
  }
  end_column(column);
  if (!scratch.prev.empty()) end_column(column + 1);  // close the last column's runs
  scratch.open_dirty = false;
  if (scratch.closed.empty()) return std::move(builder).build();
  // Row-major order: a stable counting sort by row (over the mask's rows only) keeps each
  // row's runs in closing order, which is increasing x.
  const auto rows = static_cast<std::size_t>(y_hi - y_lo);
  scratch.row_start.assign(rows + 1, 0);
  for (const auto& r : scratch.closed)
    scratch.row_start[static_cast<std::size_t>(r[0] - y_lo) + 1]++;
  for (std::size_t r = 0; r < rows; ++r) scratch.row_start[r + 1] += scratch.row_start[r];
  scratch.sorted.resize(scratch.closed.size());
  for (const auto& r : scratch.closed)
    scratch.sorted[scratch.row_start[static_cast<std::size_t>(r[0] - y_lo)]++] = {r[1], r[2]};
  builder.reserve(scratch.closed.size());
  std::size_t k = 0;
  for (std::size_t r = 0; r < rows; ++r)
    for (const std::size_t row_end = scratch.row_start[r]; k < row_end; ++k)
      builder.add_run(y_lo + static_cast<std::int32_t>(r), scratch.sorted[k][0],
                      scratch.sorted[k][1]);
  return std::move(builder).build();
}

// As above, and rle.size must equal `image_size` (the camera's image).
inline InstanceMask coco_rle_decode(const CocoRle& rle, ImageSize image_size, std::string_view what,
                                    CocoRleScratch& scratch) {
  if (rle.size != image_size)
    mvp::detail::fail(what, ": size = [", rle.size.height, ", ", rle.size.width,
                      "] (height, width) differs from the image, [", image_size.height, ", ",
                      image_size.width, "]");
  return coco_rle_decode(rle, what, scratch);
}

// Column-major runs of `mask`, as pycocotools' encode writes them: the last count is the final
// run (of 0s or 1s) and is never empty, except for a 0-pixel image, which gives [0].
inline CocoRle coco_rle_encode(const InstanceMask& mask, CocoRleScratch& scratch) {
  CocoRle rle;
  rle.size = mask.image_size();
  const auto h = static_cast<std::int64_t>(rle.size.height);
  const std::int64_t total = h * rle.size.width;
  std::int64_t pos = 0;  // linear index after the last emitted run
  if (!mask.empty()) {
    const PixelBox box = mask.box();
    const auto box_w = static_cast<std::size_t>(box.width());
    const auto box_h = static_cast<std::size_t>(box.height());
    const std::size_t words = (box_h + 63) / 64;  // per box column
    scratch.bits.assign(words * box_w, 0);
    for (int y = box.y0; y < box.y1; ++y) {
      const auto by = static_cast<std::size_t>(y - box.y0);
      const std::uint64_t bit = std::uint64_t{1} << (by % 64);
      for (const PixelRun& run : mask.row_runs(y))
        for (int x = run.x_begin; x < run.x_end; ++x)
          scratch.bits[static_cast<std::size_t>(x - box.x0) * words + by / 64] |= bit;
    }
    std::int64_t run_begin = -1, run_end = -1;  // pending 1-run, merged across columns
    auto flush = [&] {
      if (run_begin < 0) return;
      rle.counts.push_back(run_begin - pos);
      rle.counts.push_back(run_end - run_begin);
      pos = run_end;
    };
    for (std::size_t c = 0; c < box_w; ++c) {
      const std::uint64_t* col = scratch.bits.data() + c * words;
      const std::int64_t base = (box.x0 + static_cast<std::int64_t>(c)) * h + box.y0;
      detail::for_each_bit_run(col, box_h, [&](std::size_t begin, std::size_t end) {
        const std::int64_t a = base + static_cast<std::int64_t>(begin);
        const std::int64_t b = base + static_cast<std::int64_t>(end);
        if (a == run_end) {
          run_end = b;  // continues the run from the bottom of the previous column
        } else {
          flush();
          run_begin = a;
          run_end = b;
        }
      });
    }
    flush();
  }
  if (pos < total || rle.counts.empty()) rle.counts.push_back(total - pos);
  return rle;
}

}  // namespace mvp::io
