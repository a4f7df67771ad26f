#pragma once
// PNG / JPEG reading and PNG writing for the mvp tool: reading over Debian's libstb (stb_image;
// headers in /usr/include/stb, link `stb`), writing with zlib. Not part of the header-only
// library: the core takes pixels and masks from the caller.
//
// Pixels are row-major, top row first, channels interleaved (grey; grey+alpha; RGB; RGBA), no
// padding between rows. Every error throws mvp::Error naming the file: missing or unreadable
// file, not a regular file or larger than io::FileLimits::image bytes, not a PNG or JPEG
// (io/image_header.hpp), more than max_image_pixels pixels, not decodable, a channel count
// outside 1..4, a pixel buffer that does not match width * height * channels.
//
// Hostile files are refused before any pixel is decoded: the file is read whole (it is capped),
// its header is parsed by mvp's own parser, and its size is checked against max_image_pixels and,
// by callers that know it, against the size the image must have (read_encoded_image, then
// compare, then decode_*). So the memory a file can make the tool allocate is bounded by the
// file cap plus the decoded size of an image of at most max_image_pixels.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "mvp/core/types.hpp"
#include "mvp/io/atomic_file.hpp"
#include "mvp/io/calib.hpp"
#include "mvp/io/image_header.hpp"

namespace mvp::tools {

struct Image8 {
  int width = 0, height = 0, channels = 0;
  std::vector<std::uint8_t> pixels;  // width * height * channels
  ImageSize size() const { return {width, height}; }
};

// 16 bits per channel (16-bit PNGs, such as label images with more than 255 instances).
struct Image16 {
  int width = 0, height = 0, channels = 0;
  std::vector<std::uint16_t> pixels;
  ImageSize size() const { return {width, height}; }
};

// Images larger than this are refused before decoding (the camera limit of io/calib.hpp).
inline constexpr std::uint64_t max_image_pixels = io::max_camera_pixels;

// What the file stores, read from its header only.
struct ImageInfo {
  int width = 0, height = 0;
  int channels = 0;          // stored channels, 1..4
  int bits_per_channel = 8;  // 1, 2, 4, 8 or 16 (PNG); 8 (JPEG)
  ImageSize size() const { return {width, height}; }
};

// An image file in memory with its header parsed; nothing decoded yet. The decode_* functions
// refuse an image of more than max_image_pixels pixels before decoding it.
struct EncodedImage {
  std::filesystem::path path;
  std::string bytes;
  ImageInfo info;
};

ImageInfo read_image_info(const std::filesystem::path& path);
EncodedImage read_encoded_image(const std::filesystem::path& path);
Image8 decode_image(const EncodedImage& image, int channels = 0);
// A label image (see read_label_image).
Image16 decode_label_image(const EncodedImage& image);

// channels = 0 keeps the stored channels; 1..4 converts (RGB -> grey uses stb's luma weights,
// missing alpha is opaque). read_image reduces 16-bit files to 8 bits; read_image16 keeps
// 16-bit values and scales 8-bit ones by 257 (stb's conversion).
Image8 read_image(const std::filesystem::path& path, int channels = 0);
Image16 read_image16(const std::filesystem::path& path, int channels = 0);

// A single-channel 8- or 16-bit label image (an instance map: 0 background, v > 0 one
// instance), values exactly as stored. Throws if the file has more than one channel, since a
// colour conversion would silently merge or invent labels.
Image16 read_label_image(const std::filesystem::path& path);

// Writes an 8-bit PNG, atomically unless mode is direct (the bytes are encoded in memory first,
// so a failed encode never touches the file).
void write_png(const std::filesystem::path& path, const Image8& image,
               io::WriteMode mode = io::WriteMode::atomic);
// Into an open output file, for example one staged in an io::OutputTransaction.
void write_png(io::AtomicFile& out, const Image8& image);

}  // namespace mvp::tools
