// InstanceMask (core/mask.hpp) and masks_from_label_image (core/mask_builders.hpp) against
// brute-force oracles on full-image bitmaps: containment of every pixel, row-major pixel
// enumeration, pixels_before_row, counts, boxes, runs; empty, 1-pixel and border-touching masks;
// MaskBuilder validation; label images of 8 and 16 bits.
#include <doctest/doctest.h>

#include <algorithm>
#include <cstdint>
#include <map>
#include <random>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "mvp/core/mask.hpp"
#include "mvp/core/mask_builders.hpp"
#include "support/mask_oracles.hpp"

namespace {

// A full-image bitmap, row-major, the oracle representation.
struct Bitmap {
  mvp::ImageSize size;
  std::vector<std::uint8_t> bits;
  bool at(int x, int y) const {
    return bits[static_cast<std::size_t>(y) * static_cast<std::size_t>(size.width) +
                static_cast<std::size_t>(x)] != 0;
  }
};

// Random bitmap: independent pixels with probability p, plus a few filled rectangles so that
// long runs and runs touching the borders occur.
Bitmap random_bitmap(mvp::ImageSize size, double p, std::mt19937& rng) {
  Bitmap b{size, std::vector<std::uint8_t>(static_cast<std::size_t>(size.width * size.height))};
  std::bernoulli_distribution coin(p);
  for (auto& v : b.bits) v = coin(rng) ? 1 : 0;
  std::uniform_int_distribution<int> ux(0, size.width - 1), uy(0, size.height - 1);
  for (int r = 0; r < 3; ++r) {
    int x0 = ux(rng), x1 = ux(rng), y0 = uy(rng), y1 = uy(rng);
    if (x0 > x1) std::swap(x0, x1);
    if (y0 > y1) std::swap(y0, y1);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x)
        b.bits[static_cast<std::size_t>(y * size.width + x)] = coin(rng) ? 1 : 0;
  }
  return b;
}

// The mask pixels in row-major order.
std::vector<std::pair<int, int>> oracle_pixels(const Bitmap& b) {
  std::vector<std::pair<int, int>> px;
  for (int y = 0; y < b.size.height; ++y)
    for (int x = 0; x < b.size.width; ++x)
      if (b.at(x, y)) px.emplace_back(x, y);
  return px;
}

mvp::PixelBox oracle_box(const Bitmap& b) {
  const auto px = oracle_pixels(b);
  if (px.empty()) return {};
  mvp::PixelBox box{px[0].first, px[0].second, px[0].first + 1, px[0].second + 1};
  for (const auto& [x, y] : px) {
    box.x0 = std::min(box.x0, x);
    box.x1 = std::max(box.x1, x + 1);
    box.y0 = std::min(box.y0, y);
    box.y1 = std::max(box.y1, y + 1);
  }
  return box;
}

// Maximal runs [x_begin, x_end) of row y.
std::vector<mvp::PixelRun> oracle_row_runs(const Bitmap& b, int y) {
  std::vector<mvp::PixelRun> runs;
  for (int x = 0; x < b.size.width; ++x) {
    if (!b.at(x, y)) continue;
    const int begin = x;
    while (x < b.size.width && b.at(x, y)) ++x;
    runs.push_back({begin, x});
  }
  return runs;
}

// Every property of `m` against the bitmap it should represent.
void check_mask_matches(const mvp::InstanceMask& m, const Bitmap& b) {
  const auto px = oracle_pixels(b);
  CHECK(m.image_size() == b.size);
  REQUIRE(m.num_pixels() == px.size());
  CHECK(m.empty() == px.empty());
  CHECK(m.box() == oracle_box(b));
  int wrong = 0;
  for (int y = -1; y <= b.size.height; ++y)
    for (int x = -1; x <= b.size.width; ++x) {
      const bool inside = x >= 0 && y >= 0 && x < b.size.width && y < b.size.height;
      if (m.contains(x, y) != (inside && b.at(x, y))) ++wrong;
    }
  CHECK(wrong == 0);
  for (std::size_t k = 0; k < px.size(); ++k)
    if (m.pixel(k) != px[k]) {
      FAIL_CHECK("pixel(" << k << ") = (" << m.pixel(k).first << ", " << m.pixel(k).second
                          << "), expected (" << px[k].first << ", " << px[k].second << ")");
      break;
    }
  CHECK_THROWS_AS((void)m.pixel(px.size()), mvp::Error);
  for (int y = -1; y <= b.size.height + 1; ++y) {
    const auto above = static_cast<std::size_t>(
        std::count_if(px.begin(), px.end(), [y](const auto& p) { return p.second < y; }));
    CHECK(m.pixels_before_row(y) == above);
  }
  std::vector<std::pair<int, int>> visited;
  m.for_each_pixel([&](int x, int y) { visited.emplace_back(x, y); });
  CHECK(visited == px);
  std::vector<mvp::PixelRun> all_runs;
  for (int y = -1; y <= b.size.height; ++y) {
    const auto runs = m.row_runs(y);
    const std::vector<mvp::PixelRun> got(runs.begin(), runs.end());
    const bool inside = y >= 0 && y < b.size.height;
    CHECK(got == (inside ? oracle_row_runs(b, y) : std::vector<mvp::PixelRun>{}));
    all_runs.insert(all_runs.end(), got.begin(), got.end());
  }
  CHECK(std::vector<mvp::PixelRun>(m.runs().begin(), m.runs().end()) == all_runs);
}

mvp::InstanceMask mask_of(const Bitmap& b) {
  return mvp::InstanceMask::from_binary(b.bits.data(), b.size,
                                        static_cast<std::size_t>(b.size.width));
}

Bitmap bitmap_with(mvp::ImageSize size, const std::vector<std::pair<int, int>>& px) {
  Bitmap b{size, std::vector<std::uint8_t>(static_cast<std::size_t>(size.width * size.height))};
  for (const auto& [x, y] : px) b.bits[static_cast<std::size_t>(y * size.width + x)] = 1;
  return b;
}

std::string builder_error(mvp::ImageSize size, const std::vector<std::tuple<int, int, int>>& runs) {
  try {
    mvp::MaskBuilder builder(size);
    for (const auto& [y, x0, x1] : runs) builder.add_run(y, x0, x1);
  } catch (const mvp::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("InstanceMask::from_binary matches the bitmap on random masks") {
  for (const unsigned seed : {1u, 2u, 3u, 4u}) {
    std::mt19937 rng(seed);
    for (const mvp::ImageSize size :
         {mvp::ImageSize{1, 1}, {1, 17}, {23, 1}, {8, 5}, {64, 3}, {65, 40}, {130, 70}}) {
      for (const double p : {0.02, 0.3, 0.7, 0.98}) {
        CAPTURE(seed);
        CAPTURE(size.width);
        CAPTURE(size.height);
        CAPTURE(p);
        const Bitmap b = random_bitmap(size, p, rng);
        check_mask_matches(mask_of(b), b);
      }
    }
  }
}

// pixel(k) guesses k's row as if all rows were equally wide, walks at most 4 rows from there
// and then falls back to a binary search above or below the guess: masks whose row widths differ
// wildly (a wide row over many 1-pixel rows, the reverse, empty rows in between, one column)
// make every path run.
TEST_CASE("InstanceMask::pixel finds every pixel in masks of very unequal rows") {
  const mvp::ImageSize size{400, 300};
  auto make = [&](auto&& inside) {
    Bitmap b{size, std::vector<std::uint8_t>(static_cast<std::size_t>(size.width * size.height))};
    for (int y = 0; y < size.height; ++y)
      for (int x = 0; x < size.width; ++x)
        b.bits[static_cast<std::size_t>(y * size.width + x)] = inside(x, y) ? 1 : 0;
    return b;
  };
  const std::vector<Bitmap> cases = {
      make([](int x, int y) { return y == 10 || (y > 10 && y < 250 && x == 7); }),  // wide on top
      make(
          [](int x, int y) { return y == 249 || (y > 10 && y < 250 && x == 7); }),  // at the bottom
      make([](int x, int y) { return (y == 20 || y == 280) && x < 390; }),  // empty rows between
      make([](int x, int y) { return x == 3 && y % 3 == 0; }),              // a dotted column
      make([](int x, int y) { return y < 150 ? x < 2 : x < 300; }),         // narrow, then wide
      make([](int x, int y) { return (x + y) % 97 < 90 - y / 4; }),         // shrinking rows
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    CAPTURE(i);
    check_mask_matches(
        mvp::InstanceMask::from_binary(cases[i].bits.data(), size, std::size_t(size.width)),
        cases[i]);
  }
}

TEST_CASE("InstanceMask::inset is the capped cross distance to the nearest non-mask pixel") {
  // Oracle, from the definition (support/mask_oracles.hpp), over the bitmap.
  auto oracle = [](const Bitmap& b, int x, int y, int cap) {
    return mvp::test::brute_inset([&](int px, int py) { return b.at(px, py); }, b.size, x, y, cap);
  };
  std::mt19937 rng(9);
  for (const mvp::ImageSize size : {mvp::ImageSize{1, 1}, {9, 1}, {30, 20}, {65, 40}}) {
    for (const double p : {0.3, 0.8, 0.98, 1.0}) {
      const Bitmap b = random_bitmap(size, p, rng);
      const auto mask = mask_of(b);
      for (const int cap : {1, 4, 8})
        for (int y = 0; y < size.height; ++y)
          for (int x = 0; x < size.width; ++x) {
            CAPTURE(x);
            CAPTURE(y);
            CAPTURE(cap);
            CHECK(mask.inset(x, y, cap) == oracle(b, x, y, cap));
          }
      CHECK(mask.inset(-1, 0, 4) == 0);
      CHECK(mask.inset(size.width, 0, 4) == 0);
    }
  }
  // A full-image mask: the image edge is not a border, every pixel is at the cap.
  const Bitmap full{{6, 5}, std::vector<std::uint8_t>(30, 1)};
  CHECK(mask_of(full).inset(0, 0, 8) == 8);
  // A 7 x 7 square in a larger image: 1 on its rim, 4 in its centre.
  Bitmap sq{{20, 20}, std::vector<std::uint8_t>(400, 0)};
  for (int y = 5; y < 12; ++y)
    for (int x = 5; x < 12; ++x) sq.bits[std::size_t(y * 20 + x)] = 1;
  CHECK(mask_of(sq).inset(5, 8, 8) == 1);
  CHECK(mask_of(sq).inset(8, 8, 8) == 4);
}

TEST_CASE("InstanceMask::from_binary honours the stride and any non-zero element type") {
  std::mt19937 rng(5);
  const mvp::ImageSize size{37, 21};
  const Bitmap b = random_bitmap(size, 0.4, rng);
  const std::size_t stride = 50;
  // Padding columns hold non-zero junk that must be ignored.
  std::vector<float> f(stride * 21, -3.5f);
  std::vector<int> i(stride * 21, 9);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      const std::size_t k = static_cast<std::size_t>(y) * stride + static_cast<std::size_t>(x);
      f[k] = b.at(x, y) ? 0.25f : 0.0f;
      i[k] = b.at(x, y) ? -1 : 0;
    }
  const auto mf = mvp::InstanceMask::from_binary(f.data(), size, stride);
  const auto mi = mvp::InstanceMask::from_binary(i.data(), size, stride);
  check_mask_matches(mf, b);
  CHECK(mf == mi);
  CHECK(mf == mask_of(b));
}

TEST_CASE("InstanceMask edge cases: empty, one pixel, full image, borders") {
  const mvp::ImageSize size{9, 6};
  SUBCASE("empty mask") {
    const Bitmap b = bitmap_with(size, {});
    const auto m = mask_of(b);
    check_mask_matches(m, b);
    CHECK(m.box().empty());
    CHECK(m.runs().empty());
    CHECK(m == std::move(mvp::MaskBuilder(size)).build());
  }
  SUBCASE("default-constructed mask") {
    const mvp::InstanceMask m;
    CHECK(m.empty());
    CHECK(m.num_pixels() == 0);
    CHECK(!m.contains(0, 0));
  }
  SUBCASE("one pixel at every corner and in the middle") {
    for (const auto& p : std::vector<std::pair<int, int>>{{0, 0}, {8, 0}, {0, 5}, {8, 5}, {4, 3}}) {
      const Bitmap b = bitmap_with(size, {p});
      const auto m = mask_of(b);
      check_mask_matches(m, b);
      CHECK(m.box() == mvp::PixelBox{p.first, p.second, p.first + 1, p.second + 1});
      CHECK(m.pixel(0) == p);
    }
  }
  SUBCASE("full image") {
    Bitmap b = bitmap_with(size, {});
    std::fill(b.bits.begin(), b.bits.end(), 1);
    const auto m = mask_of(b);
    check_mask_matches(m, b);
    CHECK(m.box() == mvp::PixelBox{0, 0, 9, 6});
    CHECK(m.runs().size() == 6);
    CHECK(m.pixel(53) == std::pair<int, int>{8, 5});
  }
  SUBCASE("the four corners only: box is the whole image, empty rows inside") {
    const Bitmap b = bitmap_with(size, {{0, 0}, {8, 0}, {0, 5}, {8, 5}});
    const auto m = mask_of(b);
    check_mask_matches(m, b);
    CHECK(m.pixel(2) == std::pair<int, int>{0, 5});
    for (int y = 1; y < 5; ++y) CHECK(m.row_runs(y).empty());
  }
}

TEST_CASE("MaskBuilder merges touching runs, drops empty ones and equals from_binary") {
  const mvp::ImageSize size{10, 4};
  mvp::MaskBuilder builder(size);
  builder.add_run(0, 2, 4);
  builder.add_run(0, 4, 6);  // touches: merged into [2, 6)
  builder.add_run(0, 7, 7);  // empty: ignored
  builder.add_run(0, 8, 10);
  builder.add_run(1, 0, 1);  // next row starts at x = 0 (< previous x_end): allowed
  builder.add_run(3, 5, 9);  // row 2 empty
  const auto m = std::move(builder).build();
  const Bitmap b = bitmap_with(
      size,
      {{2, 0}, {3, 0}, {4, 0}, {5, 0}, {8, 0}, {9, 0}, {0, 1}, {5, 3}, {6, 3}, {7, 3}, {8, 3}});
  check_mask_matches(m, b);
  CHECK(m.row_runs(0).size() == 2);
  CHECK(m.row_runs(0)[0] == mvp::PixelRun{2, 6});
  CHECK(m == mask_of(b));
}

TEST_CASE("MaskBuilder rejects runs outside the image or out of order, naming the run") {
  const mvp::ImageSize size{10, 4};
  CHECK(builder_error(size, {{0, 0, 10}, {3, 0, 10}}).empty());
  CHECK(builder_error(size, {{-1, 0, 1}}).find("y = -1") != std::string::npos);
  CHECK(builder_error(size, {{4, 0, 1}}).find("outside the 10x4 image") != std::string::npos);
  CHECK(builder_error(size, {{0, -1, 1}}).find("x = [-1, 1)") != std::string::npos);
  CHECK(builder_error(size, {{0, 5, 11}}).find("outside") != std::string::npos);
  CHECK(builder_error(size, {{2, 0, 1}, {1, 0, 1}}).find("row-major") != std::string::npos);
  CHECK(builder_error(size, {{1, 0, 5}, {1, 4, 6}}).find("without overlap") != std::string::npos);
  CHECK(builder_error(size, {{1, 3, 5}, {1, 0, 2}}).find("x_begin = 0") != std::string::npos);
}

TEST_CASE("InstanceMask equality distinguishes image size and pixels") {
  const Bitmap a = bitmap_with({5, 5}, {{1, 1}, {2, 1}});
  const Bitmap b = bitmap_with({6, 5}, {{1, 1}, {2, 1}});
  const Bitmap c = bitmap_with({5, 5}, {{1, 1}, {3, 1}});
  CHECK(mask_of(a) == mask_of(a));
  CHECK(!(mask_of(a) == mask_of(b)));
  CHECK(!(mask_of(a) == mask_of(c)));
}

namespace {

// Random label image: blobs (rectangles) of random labels painted over each other, plus
// scattered single pixels, so labels interleave within rows.
template <class T>
std::vector<T> random_labels(mvp::ImageSize size, std::size_t stride, const std::vector<T>& palette,
                             std::mt19937& rng) {
  std::vector<T> img(stride * static_cast<std::size_t>(size.height), T(0));
  for (std::size_t k = 0; k < img.size(); ++k)
    if (k % stride >= static_cast<std::size_t>(size.width)) img[k] = T(77);  // padding junk
  std::uniform_int_distribution<int> ux(0, size.width - 1), uy(0, size.height - 1);
  std::uniform_int_distribution<std::size_t> up(0, palette.size() - 1);
  for (int r = 0; r < 12; ++r) {
    int x0 = ux(rng), x1 = ux(rng), y0 = uy(rng), y1 = uy(rng);
    if (x0 > x1) std::swap(x0, x1);
    if (y0 > y1) std::swap(y0, y1);
    const T v = palette[up(rng)];
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x)
        img[static_cast<std::size_t>(y) * stride + static_cast<std::size_t>(x)] = v;
  }
  for (int s = 0; s < 40; ++s)
    img[static_cast<std::size_t>(uy(rng)) * stride + static_cast<std::size_t>(ux(rng))] =
        palette[up(rng)];
  return img;
}

}  // namespace

TEST_CASE_TEMPLATE("masks_from_label_image gives one mask per label, in increasing label order", T,
                   std::uint8_t, std::uint16_t) {
  std::vector<T> palette = {T(0), T(1), T(2), T(7), T(200), T(255)};
  if constexpr (sizeof(T) == 2) palette.insert(palette.end(), {T(256), T(1000), T(65535)});
  for (const unsigned seed : {11u, 12u, 13u}) {
    std::mt19937 rng(seed);
    const mvp::ImageSize size{71, 33};
    const std::size_t stride = 80;
    const std::vector<T> img = random_labels(size, stride, palette, rng);
    // Oracle: one bitmap per label present, by brute force.
    std::map<std::uint32_t, Bitmap> expected;
    for (int y = 0; y < size.height; ++y)
      for (int x = 0; x < size.width; ++x) {
        const T v = img[static_cast<std::size_t>(y) * stride + static_cast<std::size_t>(x)];
        if (v == T(0)) continue;
        auto [it, inserted] = expected.try_emplace(v);
        if (inserted) it->second = bitmap_with(size, {});
        it->second.bits[static_cast<std::size_t>(y * size.width + x)] = 1;
      }
    const auto masks = mvp::masks_from_label_image(img.data(), size, stride);
    REQUIRE(masks.size() == expected.size());
    std::size_t i = 0;
    for (const auto& [label, bitmap] : expected) {
      CAPTURE(label);
      CHECK(masks[i].label == label);
      check_mask_matches(masks[i].mask, bitmap);
      ++i;
    }
  }
}

TEST_CASE("masks_from_label_image: background only, empty image, bad arguments") {
  const std::vector<std::uint8_t> zeros(12, 0);
  CHECK(mvp::masks_from_label_image(zeros.data(), {4, 3}, 4).empty());
  CHECK(mvp::masks_from_label_image(static_cast<const std::uint8_t*>(nullptr), {0, 0}, 0).empty());
  CHECK_THROWS_WITH_AS(mvp::masks_from_label_image(zeros.data(), {4, 3}, 3),
                       doctest::Contains("stride = 3 < width = 4"), mvp::Error);
  CHECK_THROWS_WITH_AS(
      mvp::masks_from_label_image(static_cast<const std::uint16_t*>(nullptr), {4, 3}, 4),
      doctest::Contains("null"), mvp::Error);
  // A label filling the whole image, touching every border.
  const std::vector<std::uint16_t> full(12, 4000);
  const auto masks = mvp::masks_from_label_image(full.data(), {4, 3}, 4);
  REQUIRE(masks.size() == 1);
  CHECK(masks[0].label == 4000);
  CHECK(masks[0].mask.num_pixels() == 12);
  CHECK(masks[0].mask.box() == mvp::PixelBox{0, 0, 4, 3});
}
