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
// InstanceMask stores row runs, so both directions transpose; they go through bit matrices of
// the mask's bounding box held in a caller-owned CocoRleScratch, which is reused across calls
// (it allocates only when a box is larger than any before). Decoding sets each column's runs as
// bit ranges of a column-major matrix and transposes it into rows in 64 x 64 tiles (tiles
// without a pixel are skipped), so its cost is O(number of counts + box area / 64) word
// operations, never per pixel and never a full image; encoding is O(counts + mask pixels).
//
// Errors (negative counts, counts not summing to height * width, characters outside the
// alphabet, a truncated string, a size beyond 32768 x 32768 or one that differs from the
// expected image size) throw
// mvp::Error; every message starts with the caller's `what` (for example
// "detections.json: CAM_FRONT[3].segmentation") and names the field.
#include <algorithm>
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

// Reusable transposition buffers (bit matrices of the mask's box).
struct CocoRleScratch {
  std::vector<std::uint64_t> bits;     // row-major (encode: column-major)
  std::vector<std::uint64_t> columns;  // decode: column-major, before the transpose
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

// Sets bits [begin, end) of the bit string `words` (bit i is bit i % 64 of word i / 64).
inline void set_bit_range(std::uint64_t* words, std::size_t begin, std::size_t end) {
  if (begin >= end) return;
  const std::size_t first = begin / 64, last = (end - 1) / 64;
  const std::uint64_t head = ~std::uint64_t{0} << (begin % 64);
  const std::uint64_t tail = ~std::uint64_t{0} >> (63 - (end - 1) % 64);
  if (first == last) {
    words[first] |= head & tail;
    return;
  }
  words[first] |= head;
  for (std::size_t w = first + 1; w < last; ++w) words[w] = ~std::uint64_t{0};
  words[last] |= tail;
}

// In-place transpose of a 64 x 64 bit matrix: afterwards bit c of a[r] is what bit r of a[c]
// was. Six rounds of block swaps (32 x 32 blocks, then 16 x 16 inside them, ... 1 x 1), after
// Hacker's Delight, section 7-3.
inline void transpose_64x64(std::uint64_t* a) {
  std::uint64_t m = 0x00000000FFFFFFFFull;
  for (unsigned j = 32; j != 0; j >>= 1, m ^= m << j) {
    for (unsigned k = 0; k < 64; k = ((k | j) + 1) & ~j) {
      const std::uint64_t t = ((a[k] >> j) ^ a[k | j]) & m;
      a[k] ^= t << j;
      a[k | j] ^= t;
    }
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
  const auto h = static_cast<std::int64_t>(size.height);
  MaskBuilder builder(size);
  // Pass 1: bounding box of the 1-runs. A run of linear indices [a, b) covers columns a / h to
  // (b - 1) / h; if it spans several columns it reaches both row 0 and row h - 1.
  std::int64_t x0 = std::numeric_limits<std::int64_t>::max(), x1 = -1;
  std::int64_t y0 = std::numeric_limits<std::int64_t>::max(), y1 = -1;
  std::int64_t pos = 0;
  for (std::size_t i = 0; i < rle.counts.size(); pos += rle.counts[i], ++i) {
    if (i % 2 == 0 || rle.counts[i] == 0) continue;
    const std::int64_t a = pos, b = pos + rle.counts[i] - 1;  // inclusive
    x0 = std::min(x0, a / h);
    x1 = std::max(x1, b / h);
    if (a / h == b / h) {
      y0 = std::min(y0, a % h);
      y1 = std::max(y1, b % h);
    } else {
      y0 = 0;
      y1 = h - 1;
    }
  }
  if (x1 < 0) return std::move(builder).build();
  const auto box_w = static_cast<std::size_t>(x1 - x0 + 1);
  const auto box_h = static_cast<std::size_t>(y1 - y0 + 1);
  const std::size_t col_words = (box_h + 63) / 64;  // per box column, column-major
  const std::size_t row_words = (box_w + 63) / 64;  // per box row, row-major
  // Pass 2: each column's runs as bit ranges; columns padded to whole 64-column tiles.
  scratch.columns.assign(row_words * 64 * col_words, 0);
  pos = 0;
  for (std::size_t i = 0; i < rle.counts.size(); pos += rle.counts[i], ++i) {
    if (i % 2 == 0) continue;
    for (std::int64_t k = pos; k < pos + rle.counts[i];) {
      const std::int64_t x = k / h, y = k % h;
      const std::int64_t y_end = std::min(h, y + (pos + rle.counts[i] - k));
      detail::set_bit_range(scratch.columns.data() + static_cast<std::size_t>(x - x0) * col_words,
                            static_cast<std::size_t>(y - y0), static_cast<std::size_t>(y_end - y0));
      k += y_end - y;
    }
  }
  // Pass 3: transpose into rows, 64 x 64 tiles at a time (rows padded to whole tiles).
  scratch.bits.assign(col_words * 64 * row_words, 0);
  std::uint64_t tile[64];
  for (std::size_t tx = 0; tx < row_words; ++tx) {
    for (std::size_t ty = 0; ty < col_words; ++ty) {
      std::uint64_t any = 0;
      for (std::size_t c = 0; c < 64; ++c) {
        tile[c] = scratch.columns[(tx * 64 + c) * col_words + ty];
        any |= tile[c];
      }
      if (any == 0) continue;
      detail::transpose_64x64(tile);
      for (std::size_t r = 0; r < 64; ++r) scratch.bits[(ty * 64 + r) * row_words + tx] = tile[r];
    }
  }
  // Pass 4: row runs from the bit rows.
  for (std::size_t r = 0; r < box_h; ++r) {
    const std::uint64_t* row = scratch.bits.data() + r * row_words;
    const int y = static_cast<int>(y0) + static_cast<int>(r);
    detail::for_each_bit_run(row, box_w, [&](std::size_t begin, std::size_t end) {
      builder.add_run(y, static_cast<int>(x0) + static_cast<int>(begin),
                      static_cast<int>(x0) + static_cast<int>(end));
    });
  }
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
