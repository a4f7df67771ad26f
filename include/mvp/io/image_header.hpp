#pragma once
// The size and layout of a PNG or JPEG file, from its header alone, so that a reader can refuse
// an image before decoding it: a 1 MB PNG can announce 32000 x 32000 pixels (3 GB decoded).
//
// PNG (ISO/IEC 15948): the 8-byte signature, then the IHDR chunk, which must come first:
// length 13, "IHDR", width and height (big-endian uint32, 1..2^31-1), bit depth, colour type,
// compression 0, filter 0, interlace 0 or 1, with a bit depth allowed for the colour type
// (grey 1/2/4/8/16, RGB 8/16, palette 1/2/4/8, grey+alpha 8/16, RGBA 8/16). The chunk CRC is
// not checked here (the decoder does). Channels: grey 1, grey+alpha 2, RGB 3, RGBA 4, palette 3
// (a tRNS chunk, which would add alpha, is not looked for).
//
// JPEG (ITU T.81): SOI (FF D8), then marker segments up to the first frame header SOFn; fill
// bytes (FF FF ...) are skipped, standalone markers (TEM, RST0-7) have no length, every other
// segment has a big-endian length >= 2 that must fit the data. The frame header gives precision,
// height, width and the component count (1 grey, 3 colour; 4 CMYK is refused). Only the codings
// the tool's decoder (stb_image) reads are accepted: baseline (SOF0), extended sequential
// (SOF1) and progressive (SOF2) Huffman with 8-bit samples; arithmetic, lossless and
// hierarchical codings, 12-bit samples and a height of 0 (defined later by a DNL marker) are
// refused, as is a scan (SOS) or end of image before any frame header.
//
// Errors are mvp::Error starting with `source` and naming the field ("x.png: PNG IHDR: bit
// depth 3 is not valid for colour type 2"). No allocation beyond messages; O(header bytes).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "mvp/core/error.hpp"

namespace mvp::io {

enum class ImageFormat { png, jpeg };

struct ImageHeader {
  ImageFormat format = ImageFormat::png;
  std::uint32_t width = 0, height = 0;
  int channels = 0;          // 1..4, as stored (before any conversion)
  int bits_per_channel = 8;  // PNG 1, 2, 4, 8 or 16; JPEG 8
  std::uint64_t pixels() const { return std::uint64_t{width} * height; }
};

namespace detail {

inline std::uint32_t be16(std::string_view b, std::size_t at) {
  return (std::uint32_t{static_cast<unsigned char>(b[at])} << 8) |
         static_cast<unsigned char>(b[at + 1]);
}
inline std::uint32_t be32(std::string_view b, std::size_t at) {
  return (be16(b, at) << 16) | be16(b, at + 2);
}

inline ImageHeader parse_png_header(std::string_view b, std::string_view source) {
  auto fail = [&](auto&&... what) { mvp::detail::fail(source, ": PNG IHDR: ", what...); };
  if (b.size() < 8 + 8 + 13) fail("file truncated (", b.size(), " bytes)");
  if (be32(b, 8) != 13 || b.substr(12, 4) != "IHDR")
    fail("the first chunk must be IHDR of 13 bytes");
  ImageHeader h;
  h.format = ImageFormat::png;
  h.width = be32(b, 16);
  h.height = be32(b, 20);
  if (h.width == 0 || h.width > 0x7fffffffu) fail("width ", h.width, " (need 1..2^31-1)");
  if (h.height == 0 || h.height > 0x7fffffffu) fail("height ", h.height, " (need 1..2^31-1)");
  const int depth = static_cast<unsigned char>(b[24]);
  const int colour = static_cast<unsigned char>(b[25]);
  const bool one_to_16 = depth == 1 || depth == 2 || depth == 4 || depth == 8 || depth == 16;
  bool ok = false;
  switch (colour) {
    case 0:
      ok = one_to_16;
      h.channels = 1;
      break;
    case 2:
      ok = depth == 8 || depth == 16;
      h.channels = 3;
      break;
    case 3:
      ok = one_to_16 && depth != 16;
      h.channels = 3;
      break;
    case 4:
      ok = depth == 8 || depth == 16;
      h.channels = 2;
      break;
    case 6:
      ok = depth == 8 || depth == 16;
      h.channels = 4;
      break;
    default:
      fail("colour type ", colour, " (need 0, 2, 3, 4 or 6)");
  }
  if (!ok) fail("bit depth ", depth, " is not valid for colour type ", colour);
  h.bits_per_channel = depth;
  if (b[26] != 0) fail("compression method ", static_cast<int>(static_cast<unsigned char>(b[26])));
  if (b[27] != 0) fail("filter method ", static_cast<int>(static_cast<unsigned char>(b[27])));
  if (b[28] != 0 && b[28] != 1)
    fail("interlace method ", static_cast<int>(static_cast<unsigned char>(b[28])));
  return h;
}

inline ImageHeader parse_jpeg_header(std::string_view b, std::string_view source) {
  auto fail = [&](auto&&... what) { mvp::detail::fail(source, ": JPEG header: ", what...); };
  std::size_t p = 2;  // after SOI
  for (;;) {
    if (p >= b.size()) fail("no frame header (SOF) before the end of the file");
    if (static_cast<unsigned char>(b[p]) != 0xff)
      fail("expected a marker at byte ", p, ", found 0x", std::hex,
           static_cast<int>(static_cast<unsigned char>(b[p])));
    while (p < b.size() && static_cast<unsigned char>(b[p]) == 0xff) ++p;  // fill bytes
    if (p >= b.size()) fail("file ends inside a marker");
    const int marker = static_cast<unsigned char>(b[p++]);
    if (marker == 0x01 || (marker >= 0xd0 && marker <= 0xd7)) continue;  // standalone
    if (marker == 0xd8) fail("a second start of image at byte ", p - 2);
    if (marker == 0xd9) fail("end of image before any frame header (SOF)");
    if (marker == 0xda) fail("a scan (SOS) before any frame header (SOF)");
    if (marker == 0x00) fail("an escaped 0xff outside entropy-coded data at byte ", p - 2);
    if (p + 2 > b.size()) fail("file ends inside the length of marker 0x", std::hex, marker);
    const std::size_t len = be16(b, p);
    if (len < 2 || p + len > b.size())
      fail("segment of marker 0x", std::hex, marker, std::dec, " at byte ", p - 2, " has length ",
           len, ", the file has ", b.size() - p, " bytes left");
    const bool is_sof =
        marker >= 0xc0 && marker <= 0xcf && marker != 0xc4 && marker != 0xc8 && marker != 0xcc;
    if (!is_sof) {
      p += len;
      continue;
    }
    if (marker > 0xc2)
      fail("coding SOF", marker - 0xc0,
           " is not supported (only baseline, extended sequential and progressive Huffman)");
    if (len < 8) fail("frame header of ", len, " bytes (need at least 8)");
    ImageHeader h;
    h.format = ImageFormat::jpeg;
    const int precision = static_cast<unsigned char>(b[p + 2]);
    h.height = be16(b, p + 3);
    h.width = be16(b, p + 5);
    h.channels = static_cast<unsigned char>(b[p + 7]);
    if (precision != 8) fail("sample precision ", precision, " bits (only 8)");
    if (h.height == 0) fail("height 0 (a height defined by a DNL marker is not supported)");
    if (h.width == 0) fail("width 0");
    if (h.channels != 1 && h.channels != 3)
      fail(h.channels, " components (only 1, grey, or 3, colour)");
    if (len < 8 + 3 * static_cast<std::size_t>(h.channels))
      fail("frame header of ", len, " bytes is too short for ", h.channels, " components");
    return h;
  }
}

}  // namespace detail

// Parses the header at the start of `bytes` (the whole file, or at least its header).
inline ImageHeader parse_image_header(std::string_view bytes, std::string_view source) {
  static constexpr std::string_view png_signature{"\x89PNG\r\n\x1a\n", 8};
  if (bytes.substr(0, 8) == png_signature) return detail::parse_png_header(bytes, source);
  if (bytes.size() >= 2 && static_cast<unsigned char>(bytes[0]) == 0xff &&
      static_cast<unsigned char>(bytes[1]) == 0xd8)
    return detail::parse_jpeg_header(bytes, source);
  mvp::detail::fail(source, ": not a PNG or JPEG file (",
                    bytes.empty() ? "empty" : "unknown signature", ")");
}

}  // namespace mvp::io
