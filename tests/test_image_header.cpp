// io::parse_image_header: PNG and JPEG sizes from the header alone, checked against hand-made
// headers (from the PNG and JPEG specifications) and the real images in data/; every malformed
// header is an error naming the file and the field.
#include "mvp/io/image_header.hpp"

#include <doctest/doctest.h>

#include <string>

#include "mvp/io/read_file.hpp"
#include "support/data.hpp"
#include "support/files.hpp"

using mvp::io::ImageFormat;
using mvp::io::parse_image_header;
using mvp::test::error_message;

namespace {

std::string be32(std::uint32_t v) {
  return {char(v >> 24), char(v >> 16), char(v >> 8), char(v)};
}

// Signature and IHDR (CRC bytes left zero: the header parser does not check them).
std::string png(std::uint32_t w, std::uint32_t h, int depth, int colour, int interlace = 0) {
  std::string s("\x89PNG\r\n\x1a\n", 8);
  s += be32(13) + "IHDR" + be32(w) + be32(h);
  s += {char(depth), char(colour), 0, 0, char(interlace)};
  return s + be32(0);
}

// SOI, an APP0 segment, then a frame header SOF<n> of `components` components.
std::string jpeg(int sof, int w, int h, int components = 3, int precision = 8) {
  std::string s = "\xff\xd8";
  s += "\xff\xe0";
  s += std::string{0, 16} + "JFIF" + std::string(10, '\0');  // length 16: 2 + 4 + 10
  s += "\xff";
  s += char(0xc0 + sof);
  const int len = 8 + 3 * components;
  s += {char(len >> 8), char(len),    char(precision), char(h >> 8),
        char(h),        char(w >> 8), char(w),         char(components)};
  for (int c = 0; c < components; ++c) s += {char(c + 1), 0x11, 0};
  return s;
}

std::string header_error(const std::string& bytes) {
  return error_message([&] { (void)parse_image_header(bytes, "x.img"); });
}

}  // namespace

TEST_CASE("PNG headers: size, channels and bit depth of every colour type") {
  struct Case {
    int colour, depth, channels;
  };
  for (const Case c : {Case{0, 1, 1}, Case{0, 16, 1}, Case{2, 8, 3}, Case{2, 16, 3}, Case{3, 4, 3},
                       Case{4, 8, 2}, Case{6, 16, 4}}) {
    const auto h = parse_image_header(png(1242, 375, c.depth, c.colour), "x.png");
    CHECK(h.format == ImageFormat::png);
    CHECK(h.width == 1242);
    CHECK(h.height == 375);
    CHECK(h.channels == c.channels);
    CHECK(h.bits_per_channel == c.depth);
  }
  // The 995 KB bomb of the issue announces 32000 x 32000 in its first 33 bytes.
  CHECK(parse_image_header(png(32000, 32000, 8, 0), "bomb.png").pixels() == 1024000000u);
}

TEST_CASE("JPEG headers: baseline, extended and progressive; fill bytes and standalone markers") {
  for (const int sof : {0, 1, 2}) {
    const auto h = parse_image_header(jpeg(sof, 1600, 900), "x.jpg");
    CHECK(h.format == ImageFormat::jpeg);
    CHECK(h.width == 1600);
    CHECK(h.height == 900);
    CHECK(h.channels == 3);
  }
  // Fill bytes before a marker, and a standalone RST marker, are skipped.
  std::string j = jpeg(0, 64, 48, 1);
  j.insert(2, "\xff\xff\xff\xd0");
  const auto h = parse_image_header(j, "x.jpg");
  CHECK(h.width == 64);
  CHECK(h.height == 48);
  CHECK(h.channels == 1);
}

TEST_CASE("image headers of the real frames in data/ give their calib.json sizes") {
  const auto kitti = mvp::io::read_file(mvp::test::kitti_frame("000008") / "image_2.png",
                                        mvp::io::FileLimits::image, "image");
  const auto k = parse_image_header(kitti, "image_2.png");
  CHECK(k.width == 1242);
  CHECK(k.height == 375);
  CHECK(k.channels == 3);
  const auto k0 = parse_image_header(
      mvp::io::read_file(mvp::test::kitti_frame("000000") / "image_2.png", 1 << 24, "image"), "i");
  CHECK(k0.width == 1224);
  CHECK(k0.height == 370);
  const auto nus = parse_image_header(
      mvp::io::read_file(mvp::test::nuscenes_frame() / "CAM_FRONT.jpg", 1 << 24, "image"), "c");
  CHECK(nus.format == ImageFormat::jpeg);
  CHECK(nus.width == 1600);
  CHECK(nus.height == 900);
  const auto mask = parse_image_header(
      mvp::io::read_file(mvp::test::nuscenes_frame() / "masks_derived" / "CAM_BACK.png", 1 << 24,
                         "image"),
      "m");
  CHECK(mask.channels == 1);
  CHECK(mask.bits_per_channel == 8);
}

TEST_CASE("malformed image headers are errors naming the file and the field") {
  CHECK(header_error("") == "x.img: not a PNG or JPEG file (empty)");
  CHECK(header_error("GIF89a....") == "x.img: not a PNG or JPEG file (unknown signature)");
  CHECK(header_error(png(10, 10, 8, 0).substr(0, 20)) ==
        "x.img: PNG IHDR: file truncated (20 bytes)");
  CHECK(header_error(png(0, 10, 8, 0)) == "x.img: PNG IHDR: width 0 (need 1..2^31-1)");
  CHECK(header_error(png(10, 0x80000000u, 8, 0)) ==
        "x.img: PNG IHDR: height 2147483648 (need 1..2^31-1)");
  CHECK(header_error(png(10, 10, 3, 2)) ==
        "x.img: PNG IHDR: bit depth 3 is not valid for colour type 2");
  CHECK(header_error(png(10, 10, 16, 3)) ==
        "x.img: PNG IHDR: bit depth 16 is not valid for colour type 3");
  CHECK(header_error(png(10, 10, 8, 5)) == "x.img: PNG IHDR: colour type 5 (need 0, 2, 3, 4 or 6)");
  CHECK(header_error(png(10, 10, 8, 0, 2)) == "x.img: PNG IHDR: interlace method 2");
  std::string not_ihdr = png(10, 10, 8, 0);
  not_ihdr[12] = 'X';
  CHECK(header_error(not_ihdr) == "x.img: PNG IHDR: the first chunk must be IHDR of 13 bytes");

  CHECK(header_error("\xff\xd8") ==
        "x.img: JPEG header: no frame header (SOF) before the end of the file");
  CHECK(header_error(jpeg(3, 10, 10)).find("coding SOF3 is not supported") != std::string::npos);
  CHECK(header_error(jpeg(9, 10, 10)).find("coding SOF9 is not supported") != std::string::npos);
  CHECK(header_error(jpeg(0, 10, 0)) ==
        "x.img: JPEG header: height 0 (a height defined by a DNL marker is not supported)");
  CHECK(header_error(jpeg(0, 10, 10, 4)) ==
        "x.img: JPEG header: 4 components (only 1, grey, or 3, colour)");
  CHECK(header_error(jpeg(0, 10, 10, 3, 12)) ==
        "x.img: JPEG header: sample precision 12 bits (only 8)");
  CHECK(header_error(std::string("\xff\xd8\xff\xda\x00\x02", 6)) ==
        "x.img: JPEG header: a scan (SOS) before any frame header (SOF)");
  CHECK(header_error(std::string("\xff\xd8\xff\xe0\x40\x00", 6)).find("has length 16384") !=
        std::string::npos);
  CHECK(header_error(std::string("\xff\xd8\xff\xe0\x00\x01", 6)).find("has length 1") !=
        std::string::npos);
  CHECK(header_error(jpeg(0, 10, 10).substr(0, 24)).find("JPEG header: ") != std::string::npos);
}
