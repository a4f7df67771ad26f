// stb_image and stb_image_write are compiled into Debian's libstb: only their declarations are
// included here (no STB_IMAGE_IMPLEMENTATION).
#include "app/image_io.hpp"

#include <stb_image.h>
#include <zlib.h>

#include <limits>
#include <memory>
#include <string>

#include "mvp/core/error.hpp"
#include "mvp/io/read_file.hpp"

namespace mvp::tools {
namespace {

const stbi_uc* as_stb(const std::string& bytes) {
  return reinterpret_cast<const stbi_uc*>(bytes.data());
}

void check_requested_channels(const std::filesystem::path& path, int channels) {
  if (channels < 0 || channels > 4)
    mvp::detail::fail(path.string(), ": requested channels = ", channels,
                      " (need 0 to keep the stored channels, or 1..4)");
}

[[noreturn]] void fail_decode(const std::filesystem::path& path) {
  const char* reason = stbi_failure_reason();
  mvp::detail::fail(path.string(), ": not a decodable PNG/JPEG image (",
                    reason ? reason : "unknown reason", ")");
}

struct StbFree {
  void operator()(void* p) const { stbi_image_free(p); }
};

template <class Image, class Load>
Image decode(const EncodedImage& e, int channels, Load&& load_fn) {
  check_requested_channels(e.path, channels);
  const auto pixels = std::uint64_t(e.info.width) * std::uint64_t(e.info.height);
  if (pixels > max_image_pixels)
    mvp::detail::fail(e.path.string(), ": image of ", e.info.width, "x", e.info.height,
                      " pixels exceeds the limit of ", max_image_pixels, " pixels");
  int w = 0, h = 0, stored = 0;
  using Pixel = typename decltype(Image::pixels)::value_type;
  const std::unique_ptr<Pixel, StbFree> data(
      load_fn(as_stb(e.bytes), static_cast<int>(e.bytes.size()), &w, &h, &stored, channels));
  if (!data) fail_decode(e.path);
  Image img;
  img.width = w;
  img.height = h;
  img.channels = channels == 0 ? stored : channels;
  // The header was checked before decoding; a decoder that disagrees with it is not trusted.
  if (w != e.info.width || h != e.info.height || img.channels < 1 || img.channels > 4)
    mvp::detail::fail(e.path.string(), ": decoded ", w, "x", h, " image with ", img.channels,
                      " channels, the header says ", e.info.width, "x", e.info.height);
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h) *
                        static_cast<std::size_t>(img.channels);
  img.pixels.assign(data.get(), data.get() + n);
  return img;
}

void check_image(const std::string& name, const Image8& image) {
  if (image.channels < 1 || image.channels > 4)
    mvp::detail::fail(name, ": cannot write a PNG with channels = ", image.channels,
                      " (need 1..4)");
  if (image.width <= 0 || image.height <= 0)
    mvp::detail::fail(name, ": cannot write a PNG of ", image.width, "x", image.height, " pixels");
  const std::size_t n = static_cast<std::size_t>(image.width) *
                        static_cast<std::size_t>(image.height) *
                        static_cast<std::size_t>(image.channels);
  if (image.pixels.size() != n)
    mvp::detail::fail(name, ": pixel buffer has ", image.pixels.size(), " bytes, expected ",
                      image.width, " * ", image.height, " * ", image.channels, " = ", n);
  if (static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.channels) >
      static_cast<std::size_t>(std::numeric_limits<int>::max()))
    mvp::detail::fail(name, ": image row of ", image.width, " pixels is too wide");
}

// PNG encoding with zlib at level 1 and the "sub" filter on every row: about 3x faster than
// stb_image_write (which filters adaptively at level 8) for the tool's pictures, and no larger.
void append_be32(std::string& out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8)
    out.push_back(static_cast<char>((v >> shift) & 0xff));
}

void append_chunk(std::string& out, const char* type, const std::string& data) {
  append_be32(out, static_cast<std::uint32_t>(data.size()));
  const std::size_t start = out.size();
  out.append(type, 4);
  out.append(data);
  const auto* bytes = reinterpret_cast<const Bytef*>(out.data() + start);
  append_be32(out,
              static_cast<std::uint32_t>(crc32(0L, bytes, static_cast<uInt>(out.size() - start))));
}

std::string encode_png(const std::string& name, const Image8& image) {
  check_image(name, image);
  const auto w = static_cast<std::size_t>(image.width), h = static_cast<std::size_t>(image.height);
  const auto c = static_cast<std::size_t>(image.channels);
  const std::size_t row = w * c;
  // Filter type 1 (sub): each byte minus the byte one pixel to its left.
  std::string raw(h * (row + 1), '\0');
  for (std::size_t y = 0; y < h; ++y) {
    const std::uint8_t* src = image.pixels.data() + y * row;
    auto* dst = reinterpret_cast<std::uint8_t*>(raw.data()) + y * (row + 1);
    dst[0] = 1;
    for (std::size_t i = 0; i < row; ++i)
      dst[1 + i] = static_cast<std::uint8_t>(src[i] - (i >= c ? src[i - c] : 0));
  }
  uLongf packed_size = compressBound(static_cast<uLong>(raw.size()));
  std::string packed(packed_size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(packed.data()), &packed_size,
                reinterpret_cast<const Bytef*>(raw.data()), static_cast<uLong>(raw.size()),
                1) != Z_OK)
    mvp::detail::fail(name, ": PNG compression failed");
  packed.resize(packed_size);
  static constexpr std::uint8_t colour_type[5] = {0, 0, 4, 2, 6};  // grey, grey+alpha, RGB, RGBA
  std::string ihdr;
  append_be32(ihdr, static_cast<std::uint32_t>(w));
  append_be32(ihdr, static_cast<std::uint32_t>(h));
  ihdr.push_back(8);  // bits per channel
  ihdr.push_back(static_cast<char>(colour_type[c]));
  ihdr.append(3, '\0');  // deflate, adaptive filtering, no interlace
  std::string png("\x89PNG\r\n\x1a\n", 8);
  append_chunk(png, "IHDR", ihdr);
  append_chunk(png, "IDAT", packed);
  append_chunk(png, "IEND", std::string());
  return png;
}

}  // namespace

EncodedImage read_encoded_image(const std::filesystem::path& path) {
  EncodedImage e;
  e.path = path;
  e.bytes = io::read_file(path, io::FileLimits::image, "image file");
  const io::ImageHeader h = io::parse_image_header(e.bytes, path.string());
  // Sides of at most 2^31 - 1 (the header parser checks), so they fit int.
  e.info = {static_cast<int>(h.width), static_cast<int>(h.height), h.channels, h.bits_per_channel};
  if (e.bytes.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    mvp::detail::fail(path.string(), ": image file of ", e.bytes.size(), " bytes is too large");
  return e;
}

ImageInfo read_image_info(const std::filesystem::path& path) {
  return read_encoded_image(path).info;
}

Image8 decode_image(const EncodedImage& e, int channels) {
  return decode<Image8>(e, channels, stbi_load_from_memory);
}

Image8 read_image(const std::filesystem::path& path, int channels) {
  return decode_image(read_encoded_image(path), channels);
}

Image16 read_image16(const std::filesystem::path& path, int channels) {
  return decode<Image16>(read_encoded_image(path), channels, stbi_load_16_from_memory);
}

Image16 decode_label_image(const EncodedImage& e) {
  if (e.info.channels != 1)
    mvp::detail::fail(e.path.string(), ": a label image needs 1 channel, the file has ",
                      e.info.channels);
  // stb scales 1-, 2- and 4-bit grey to 0..255, which would change the labels.
  if (e.info.bits_per_channel != 8 && e.info.bits_per_channel != 16)
    mvp::detail::fail(e.path.string(),
                      ": a label image needs 8 or 16 bits per pixel, the file has ",
                      e.info.bits_per_channel);
  if (e.info.bits_per_channel == 16) return decode<Image16>(e, 1, stbi_load_16_from_memory);
  const Image8 img8 = decode<Image8>(e, 1, stbi_load_from_memory);
  Image16 img{img8.width, img8.height, 1, {}};
  img.pixels.assign(img8.pixels.begin(), img8.pixels.end());
  return img;
}

Image16 read_label_image(const std::filesystem::path& path) {
  return decode_label_image(read_encoded_image(path));
}

void write_png(const std::filesystem::path& path, const Image8& image, io::WriteMode mode) {
  const std::string png = encode_png(path.string(), image);
  io::write_file(path, png, mode);
}

void write_png(io::AtomicFile& out, const Image8& image) {
  out.write(encode_png(out.target().string(), image));
}

}  // namespace mvp::tools
