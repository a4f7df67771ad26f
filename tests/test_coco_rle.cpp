// COCO RLE (io/coco_rle.hpp): hand-worked strings for tiny masks, random round trips against a
// brute-force column-major encoder and an independent string decoder written here, error
// messages, and (only where /usr/bin/python3 has pycocotools) a cross-check with pycocotools.
#include <doctest/doctest.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "mvp/core/mask.hpp"
#include "mvp/io/coco_rle.hpp"
#include "mvp/io/coco_rle_json.hpp"
#include "mvp/io/npy.hpp"

namespace fs = std::filesystem;
using mvp::io::CocoRle;

namespace {

using Counts = std::vector<std::int64_t>;

// Full-image bitmap, row-major.
struct Bitmap {
  mvp::ImageSize size;
  std::vector<std::uint8_t> bits;
  std::uint8_t at(int x, int y) const {
    return bits[static_cast<std::size_t>(y) * static_cast<std::size_t>(size.width) +
                static_cast<std::size_t>(x)];
  }
};

Bitmap bitmap_with(mvp::ImageSize size, const std::vector<std::pair<int, int>>& px) {
  Bitmap b{size, std::vector<std::uint8_t>(static_cast<std::size_t>(size.width * size.height))};
  for (const auto& [x, y] : px) b.bits[static_cast<std::size_t>(y * size.width + x)] = 1;
  return b;
}

Bitmap random_bitmap(mvp::ImageSize size, double p, std::mt19937& rng) {
  Bitmap b = bitmap_with(size, {});
  std::bernoulli_distribution coin(p);
  for (auto& v : b.bits) v = coin(rng) ? 1 : 0;
  // A filled rectangle (possibly full height) so that runs cross column boundaries.
  std::uniform_int_distribution<int> ux(0, size.width - 1), uy(0, size.height - 1);
  int x0 = ux(rng), x1 = ux(rng), y0 = coin(rng) ? 0 : uy(rng),
      y1 = coin(rng) ? size.height - 1 : uy(rng);
  if (x0 > x1) std::swap(x0, x1);
  if (y0 > y1) std::swap(y0, y1);
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) b.bits[static_cast<std::size_t>(y * size.width + x)] = 1;
  return b;
}

mvp::InstanceMask mask_of(const Bitmap& b) {
  return mvp::InstanceMask::from_binary(b.bits.data(), b.size,
                                        static_cast<std::size_t>(b.size.width));
}

// Brute force, as pycocotools encodes: scan down each column, left to right; a new count at each
// change of value, starting from value 0; the last run is always emitted.
Counts oracle_counts(const Bitmap& b) {
  Counts counts;
  std::uint8_t cur = 0;
  std::int64_t run = 0;
  for (int x = 0; x < b.size.width; ++x)
    for (int y = 0; y < b.size.height; ++y) {
      if (b.at(x, y) != cur) {
        counts.push_back(run);
        run = 0;
        cur = b.at(x, y);
      }
      ++run;
    }
  counts.push_back(run);
  return counts;
}

// Independent string decoder: collect each value's 6-bit characters, weigh the 5 payload bits by
// powers of 32, subtract 32^k when the last character's bit 0x10 (the sign) is set, then undo the
// difference to the count two places back.
Counts oracle_decompress(const std::string& s) {
  Counts counts;
  std::size_t p = 0;
  while (p < s.size()) {
    std::int64_t value = 0, weight = 1;
    int c = 0;
    do {
      c = s[p++] - '0';
      value += (c % 32) * weight;
      weight *= 32;
    } while (c >= 32);
    if (c % 32 >= 16) value -= weight;
    if (counts.size() > 2) value += counts[counts.size() - 2];
    counts.push_back(value);
  }
  return counts;
}

std::string decode_error(const CocoRle& rle, const std::string& what = "dets[4].segmentation") {
  mvp::io::CocoRleScratch scratch;
  try {
    (void)mvp::io::coco_rle_decode(rle, what, scratch);
  } catch (const mvp::Error& e) {
    return e.what();
  }
  return "";
}

std::string decompress_error(const std::string& s) {
  try {
    (void)mvp::io::coco_rle_decompress(s, "dets[4].segmentation");
  } catch (const mvp::Error& e) {
    return e.what();
  }
  return "";
}

// One hand-worked case: the mask (pixels as (x, y)), its counts and its compressed string.
struct HandCase {
  mvp::ImageSize size;
  std::vector<std::pair<int, int>> pixels;
  Counts counts;
  std::string compressed;
};

std::vector<HandCase> hand_cases() {
  std::vector<HandCase> cases;
  // h = 3, w = 2; linear index x * 3 + y. Pixels (0,1), (0,2), (1,0) are indices 1, 2, 3:
  // counts [1, 3, 2]. The first three counts are written as they are; each is < 16, one
  // character 48 + c: "132".
  cases.push_back({{2, 3}, {{0, 1}, {0, 2}, {1, 0}}, {1, 3, 2}, "132"});
  // h = 4, w = 5. Ones at indices 0..4 (column 0, and (1,0)) and 15..17 ((3,3), (4,0), (4,1)):
  // counts [0, 5, 10, 3, 2]. '0', '5', ':' (48 + 10); then differences to two places back:
  // 3 - 5 = -2: low 5 bits 30 (0b11110), rest -1 and bit 0x10 set -> last group: 48 + 30 = 'N';
  // 2 - 10 = -8: low 5 bits 24 (0b11000), rest -1, sign bit set -> 48 + 24 = 'H'.
  cases.push_back({{5, 4},
                   {{0, 0}, {0, 1}, {0, 2}, {0, 3}, {1, 0}, {3, 3}, {4, 0}, {4, 1}},
                   {0, 5, 10, 3, 2},
                   "05:NH"});
  // h = 10, w = 10. Ones at 16..19 = (1,6)..(1,9): counts [16, 4, 80].
  // 16: group 16 has bit 0x10 set but the value is positive, so a 0 group must follow:
  //     (16 | 0x20) + 48 = '`', then '0'. 4: '4'.
  // 80 = 2 * 32 + 16: group 16 (+0x20) -> '`', then group 2 -> '2'.
  cases.push_back({{10, 10}, {{1, 6}, {1, 7}, {1, 8}, {1, 9}}, {16, 4, 80}, "`04`2"});
  // h = 40, w = 40, 1600 pixels. Ones at 1000..1099 (columns 25, 26 whole, column 27 rows
  // 0..19) and 1500..1502 (column 37 rows 20..22): counts [1000, 100, 400, 3, 97].
  // 1000 = 31 * 32 + 8: groups 8 (+0x20) 'X', 31 (+0x20, its 0x10 bit would read as a sign)
  //        'o', 0 '0'.
  // 100 = 3 * 32 + 4: 'T' (4 + 0x20 + 48), '3'.
  // 400 = 12 * 32 + 16: '`' (16 + 0x20 + 48), '<' (12 + 48).
  // 3 - 100 = -97 = -4 * 32 + 31: group 31 (+0x20) 'o'; rest -4: group 28 (0b11100), rest -1,
  //        sign set -> 'L'.
  // 97 - 400 = -303 = -10 * 32 + 17: 'a' (17 + 0x20 + 48); rest -10: group 22, rest -1 -> 'F'.
  std::vector<std::pair<int, int>> px;
  for (int x = 25; x <= 26; ++x)
    for (int y = 0; y < 40; ++y) px.emplace_back(x, y);
  for (int y = 0; y < 20; ++y) px.emplace_back(27, y);
  for (int y = 20; y <= 22; ++y) px.emplace_back(37, y);
  cases.push_back({{40, 40}, px, {1000, 100, 400, 3, 97}, "Xo0T3`<oLaF"});
  // Empty 3x2 mask: one run of 6 zeros: "6". Full 3x2 mask: [0, 6]: "06".
  cases.push_back({{2, 3}, {}, {6}, "6"});
  cases.push_back({{2, 3}, {{0, 0}, {1, 0}, {0, 1}, {1, 1}, {0, 2}, {1, 2}}, {0, 6}, "06"});
  return cases;
}

}  // namespace

TEST_CASE("COCO RLE: hand-worked masks, counts and compressed strings") {
  mvp::io::CocoRleScratch scratch;
  for (const HandCase& c : hand_cases()) {
    CAPTURE(c.compressed);
    const Bitmap b = bitmap_with(c.size, c.pixels);
    const mvp::InstanceMask mask = mask_of(b);
    REQUIRE(mask.num_pixels() == c.pixels.size());
    const CocoRle rle = mvp::io::coco_rle_encode(mask, scratch);
    CHECK(rle.size == c.size);
    CHECK(rle.counts == c.counts);
    CHECK(mvp::io::coco_rle_compress(c.counts, "case") == c.compressed);
    CHECK(mvp::io::coco_rle_decompress(c.compressed, "case") == c.counts);
    const mvp::InstanceMask decoded = mvp::io::coco_rle_decode({c.size, c.counts}, "case", scratch);
    CHECK(decoded == mask);
    for (const auto& [x, y] : c.pixels) CHECK(decoded.contains(x, y));
  }
  // Details of the 40x40 case: box and boundaries of the column-crossing run.
  const HandCase big = hand_cases()[3];
  const auto m = mvp::io::coco_rle_decode({big.size, big.counts}, "case", scratch);
  CHECK(m.num_pixels() == 103);
  CHECK(m.box() == mvp::PixelBox{25, 0, 38, 40});
  CHECK(m.contains(27, 19));
  CHECK(!m.contains(27, 20));
  CHECK(m.contains(37, 22));
  CHECK(!m.contains(37, 23));
  CHECK(!m.contains(24, 0));
}

TEST_CASE("COCO RLE round trips random masks against a brute-force encoder") {
  mvp::io::CocoRleScratch scratch;  // shared by every call: masks grow and shrink
  for (const unsigned seed : {21u, 22u, 23u}) {
    std::mt19937 rng(seed);
    for (const mvp::ImageSize size : {mvp::ImageSize{1, 1},
                                      {1, 9},
                                      {9, 1},
                                      {7, 5},
                                      {64, 64},
                                      {65, 130},
                                      {200, 70},
                                      {129, 191},
                                      {300, 64}}) {
      for (const double p : {0.0, 0.05, 0.5, 0.97}) {
        CAPTURE(seed);
        CAPTURE(size.width);
        CAPTURE(size.height);
        CAPTURE(p);
        const Bitmap b = p == 0.0 ? bitmap_with(size, {}) : random_bitmap(size, p, rng);
        const mvp::InstanceMask mask = mask_of(b);
        const Counts want = oracle_counts(b);
        const CocoRle rle = mvp::io::coco_rle_encode(mask, scratch);
        CHECK(rle.size == size);
        CHECK(rle.counts == want);
        // decode(uncompressed) == decode(compressed) == the original mask.
        const std::string s = mvp::io::coco_rle_compress(want, "random");
        CHECK(oracle_decompress(s) == want);
        CHECK(mvp::io::coco_rle_decompress(s, "random") == want);
        const auto from_counts = mvp::io::coco_rle_decode({size, want}, size, "random", scratch);
        const auto from_string = mvp::io::coco_rle_decode(
            {size, mvp::io::coco_rle_decompress(s, "random")}, "random", scratch);
        CHECK(from_counts == mask);
        CHECK(from_string == mask);
      }
    }
  }
}

TEST_CASE("COCO RLE string coding of large and arbitrary counts") {
  std::mt19937_64 rng(31);
  for (const std::int64_t limit :
       {std::int64_t{40}, std::int64_t{5000}, std::int64_t{1} << 31, std::int64_t{1} << 40}) {
    std::uniform_int_distribution<std::int64_t> u(0, limit);
    for (int trial = 0; trial < 50; ++trial) {
      Counts counts(static_cast<std::size_t>(trial % 9));
      for (auto& c : counts) c = u(rng);
      const std::string s = mvp::io::coco_rle_compress(counts, "x");
      CHECK(oracle_decompress(s) == counts);
      CHECK(mvp::io::coco_rle_decompress(s, "x") == counts);
      for (const char ch : s) CHECK((ch >= '0' && ch <= 'o'));
    }
  }
  CHECK(mvp::io::coco_rle_compress(Counts{}, "x").empty());
  CHECK(mvp::io::coco_rle_decompress("", "x").empty());
}

TEST_CASE("COCO RLE decode accepts zero-length runs and leading foreground") {
  mvp::io::CocoRleScratch scratch;
  // 2x3 image (w = 2, h = 3): [0, 2, 0, 0, 4] = two 1s (column 0 rows 0, 1) then 4 zeros.
  const auto m = mvp::io::coco_rle_decode({{2, 3}, {0, 2, 0, 0, 4}}, "x", scratch);
  CHECK(m == mask_of(bitmap_with({2, 3}, {{0, 0}, {0, 1}})));
  CHECK(mvp::io::coco_rle_decode({{2, 3}, {0, 0, 6}}, "x", scratch).empty());
  // A 0-pixel image.
  const CocoRle none = mvp::io::coco_rle_encode(
      mvp::InstanceMask::from_binary(static_cast<const std::uint8_t*>(nullptr), {0, 0}, 0),
      scratch);
  CHECK(none.counts == Counts{0});
  CHECK(mvp::io::coco_rle_decode(none, "x", scratch).empty());
}

TEST_CASE("COCO RLE errors name the detection and the field") {
  const std::string what = "dets[4].segmentation";
  CHECK(decode_error({{2, 3}, {1, 3, 2}}).empty());
  const std::string sum = decode_error({{2, 3}, {1, 3, 1}});
  CHECK(sum.rfind(what, 0) == 0);
  CHECK(sum.find("counts sum to 5, expected height * width = 3 * 2 = 6") != std::string::npos);
  CHECK(decode_error({{2, 3}, {4, 3}}).find("counts exceed height * width = 6 at counts[1]") !=
        std::string::npos);
  CHECK(decode_error({{2, 3}, {1, -3, 8}}).find("counts[1] = -3 is negative") != std::string::npos);
  CHECK(decode_error({{2, -3}, {}}).find("size = [-3, 2] is negative") != std::string::npos);

  mvp::io::CocoRleScratch scratch;
  try {
    (void)mvp::io::coco_rle_decode({{2, 3}, {1, 3, 2}}, mvp::ImageSize{3, 2}, what, scratch);
    FAIL("no error");
  } catch (const mvp::Error& e) {
    const std::string msg = e.what();
    CHECK(msg.rfind(what, 0) == 0);
    CHECK(msg.find("size = [3, 2] (height, width) differs from the image, [2, 3]") !=
          std::string::npos);
  }

  const std::string bad_char = decompress_error("12p3");
  CHECK(bad_char.rfind(what, 0) == 0);
  CHECK(bad_char.find("character 'p' (code 112) at position 2") != std::string::npos);
  CHECK(decompress_error("12 3").find("at position 2") != std::string::npos);
  CHECK(decompress_error("1/").find("code 47") != std::string::npos);
  // '`' = 48 + 48: continuation bit set, and the string ends.
  CHECK(decompress_error("12`").find("ends inside the value that starts at character 2") !=
        std::string::npos);
  CHECK(decompress_error(std::string(13, '`') + "0").find("longer than 12 characters") !=
        std::string::npos);
  // 'O' = 48 + 31: -1 as the first count.
  CHECK(decompress_error("O").find("counts[0] = -1 is negative") != std::string::npos);
  // [5, 1, 2] then delta -9 (48 + 23 = 'G') from counts[1] = 1 gives -8.
  CHECK(decompress_error("512G").find("counts[3] = -8 is negative") != std::string::npos);
  CHECK_THROWS_WITH_AS((void)mvp::io::coco_rle_compress(Counts{3, -1}, what),
                       doctest::Contains("counts[1] = -1 is negative"), mvp::Error);
}

namespace {

// Run where pycocotools exists: it encodes each mask (written as .npy by mvp) and must produce
// the string mvp produced, and decode that string back to the mask.
constexpr const char* pycocotools_check = R"(
import sys, os, numpy as np
from pycocotools import mask as cm
d = sys.argv[1]
n = 0
for line in open(os.path.join(d, 'expected.txt')):
    name, s = line.split()
    m = np.load(os.path.join(d, name))
    rle = cm.encode(np.asfortranarray(m))
    got = rle['counts'].decode('ascii')
    if got != s or list(rle['size']) != list(m.shape):
        sys.exit('%s: pycocotools %r %r, mvp %r' % (name, rle['size'], got, s))
    back = cm.decode({'size': list(m.shape), 'counts': s.encode('ascii')})
    if not np.array_equal(back, m):
        sys.exit('%s: pycocotools decodes the mvp string to another mask' % name)
    n += 1
print('pycocotools agrees on %d masks' % n)
)";

}  // namespace

TEST_CASE("COCO RLE strings agree with pycocotools (only where it is installed)") {
  if (std::system("/usr/bin/python3 -c 'import numpy, pycocotools.mask' >/dev/null 2>&1") != 0) {
    MESSAGE(
        "pycocotools not installed for /usr/bin/python3: cross-check skipped (the hand-worked "
        "and round-trip tests above still run)");
    return;
  }
  const fs::path dir = fs::temp_directory_path() / ("mvp_test_coco_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  mvp::io::CocoRleScratch scratch;
  std::ofstream expected(dir / "expected.txt");
  std::mt19937 rng(41);
  int k = 0;
  for (const mvp::ImageSize size : {mvp::ImageSize{7, 5}, {64, 64}, {200, 70}})
    for (const double p : {0.05, 0.5, 0.97}) {
      const Bitmap b = random_bitmap(size, p, rng);
      const std::string name = std::to_string(k++) + ".npy";
      mvp::io::write_npy(
          dir / name, {static_cast<std::size_t>(size.height), static_cast<std::size_t>(size.width)},
          b.bits);
      const CocoRle rle = mvp::io::coco_rle_encode(mask_of(b), scratch);
      expected << name << ' ' << mvp::io::coco_rle_compress(rle.counts, name) << '\n';
    }
  expected.close();
  {
    std::ofstream script(dir / "check.py");
    script << pycocotools_check;
  }
  const std::string cmd =
      "/usr/bin/python3 '" + (dir / "check.py").string() + "' '" + dir.string() + "'";
  CHECK(std::system(cmd.c_str()) == 0);
  fs::remove_all(dir);
}

TEST_CASE("coco_rle_from_json: the JSON entry, every value range-checked before narrowing") {
  const auto from = [](const std::string& text) {
    return mvp::io::coco_rle_from_json(nlohmann::json::parse(text), "d.json[2].segmentation");
  };
  const auto error = [&](const std::string& text) {
    try {
      (void)from(text);
    } catch (const mvp::Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const CocoRle list = from(R"({"size": [2, 3], "counts": [1, 3, 2]})");
  CHECK(list.size == mvp::ImageSize{3, 2});
  CHECK(list.counts == Counts{1, 3, 2});
  CHECK(from(R"({"size": [2, 3], "counts": ")" + mvp::io::coco_rle_compress(list.counts, "x") +
             R"("})") == list);
  const std::string w = "d.json[2].segmentation";
  CHECK(error(R"({"size": [4294967671, 1242], "counts": [0]})") ==
        w + ".size[0]: 4294967671 (need an integer in 0..2^31-1)");
  CHECK(error(R"({"size": [375, -1], "counts": [0]})") ==
        w + ".size[1]: -1 (need an integer in 0..2^31-1)");
  CHECK(error(R"({"size": [375, 1.5], "counts": [0]})") ==
        w + ".size[1]: 1.5 (need an integer in 0..2^31-1)");
  CHECK(error(R"({"size": [375], "counts": [0]})") == w + ".size: expected [height, width]");
  CHECK(error(R"({"size": [1, 1]})") == w + ".counts: missing");
  CHECK(error(R"({"size": [1, 1], "counts": {}})") ==
        w + ".counts: expected a string or a list of integers");
  CHECK(error(R"({"size": [1, 1], "counts": [0, "1"]})") ==
        w + ".counts[1]: \"1\" (need an integer)");
  CHECK(error(R"({"size": [1, 1], "counts": [18446744073709551615]})") ==
        w + ".counts[0]: 18446744073709551615 (need an integer)");
  CHECK(error(R"({"size": [1, 1], "counts": [0, 0, 1]})") ==
        w + ".counts: 3 counts, more than height * width + 1 = 2");
  // A long string cannot decode to more counts than the mask could need.
  CHECK(error(R"({"size": [1, 1], "counts": "000"})") ==
        w + ".counts: counts string holds more than 2 counts (height * width + 1)");
  CHECK(error("[1]") == w + ": expected {\"size\": [height, width], \"counts\": ...}");
}

TEST_CASE("COCO RLE decoding of structured masks, against the brute-force encoder") {
  // Patterns where consecutive columns differ in every row (vertical stripes, checkerboards),
  // in none (horizontal stripes), at single rows (diagonals), at the image's edges (borders,
  // corners, full), and empty columns between runs: the decoder's column XOR and the closing
  // of runs at the last column are exercised, not only the random densities above.
  using Pattern = bool (*)(int x, int y, int w, int h);
  const std::vector<std::pair<const char*, Pattern>> patterns = {
      {"horizontal stripes", [](int, int y, int, int) { return y % 2 == 0; }},
      {"vertical stripes", [](int x, int, int, int) { return x % 2 == 1; }},
      {"checkerboard", [](int x, int y, int, int) { return (x + y) % 2 == 0; }},
      {"full", [](int, int, int, int) { return true; }},
      {"corners",
       [](int x, int y, int w, int h) { return (x == 0 || x == w - 1) && (y == 0 || y == h - 1); }},
      {"border",
       [](int x, int y, int w, int h) { return x == 0 || y == 0 || x == w - 1 || y == h - 1; }},
      {"diagonal", [](int x, int y, int, int h) { return y == x % h; }},
      {"columns 3 apart", [](int x, int, int, int) { return x % 3 == 0; }},
      {"last column", [](int x, int, int w, int) { return x == w - 1; }},
      {"disc",
       [](int x, int y, int w, int h) {
         const double dx = x - w / 2.0, dy = y - h / 2.0;
         return dx * dx + dy * dy < 0.2 * w * h;
       }},
  };
  mvp::io::CocoRleScratch scratch;
  for (const mvp::ImageSize size :
       {mvp::ImageSize{1, 1}, {1, 4}, {4, 1}, {2, 2}, {64, 65}, {97, 33}, {33, 97}}) {
    for (const auto& [name, inside] : patterns) {
      CAPTURE(name);
      CAPTURE(size.width);
      CAPTURE(size.height);
      std::vector<std::pair<int, int>> px;
      for (int y = 0; y < size.height; ++y)
        for (int x = 0; x < size.width; ++x)
          if (inside(x, y, size.width, size.height)) px.emplace_back(x, y);
      const Bitmap b = bitmap_with(size, px);
      const Counts counts = oracle_counts(b);
      CHECK(mvp::io::coco_rle_decode({size, counts}, "pattern", scratch) == mask_of(b));
      CHECK(mvp::io::coco_rle_encode(mask_of(b), scratch).counts == counts);
    }
  }
}
