// stb_image and stb_image_write are compiled into Debian's libstb: only their declarations are
// included here (no STB_IMAGE_IMPLEMENTATION).
#include "image_io.hpp"

#include <stb_image.h>
#include <stb_image_write.h>

#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <string>

#include "mvp/core/error.hpp"

namespace mvp::tools {
namespace {

std::string read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) mvp::detail::fail(path.string(), ": cannot open image file");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) mvp::detail::fail(path.string(), ": read failed");
  if (bytes.empty()) mvp::detail::fail(path.string(), ": image file is empty");
  if (bytes.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    mvp::detail::fail(path.string(), ": image file of ", bytes.size(), " bytes is too large");
  return bytes;
}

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
Image decode(const std::filesystem::path& path, const std::string& bytes, int channels,
             Load&& load_fn) {
  check_requested_channels(path, channels);
  int w = 0, h = 0, stored = 0;
  using Pixel = typename decltype(Image::pixels)::value_type;
  const std::unique_ptr<Pixel, StbFree> data(
      load_fn(as_stb(bytes), static_cast<int>(bytes.size()), &w, &h, &stored, channels));
  if (!data) fail_decode(path);
  Image img;
  img.width = w;
  img.height = h;
  img.channels = channels == 0 ? stored : channels;
  if (w <= 0 || h <= 0 || img.channels < 1 || img.channels > 4)
    mvp::detail::fail(path.string(), ": decoded ", w, "x", h, " image with ", img.channels,
                      " channels");
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h) *
                        static_cast<std::size_t>(img.channels);
  img.pixels.assign(data.get(), data.get() + n);
  return img;
}

ImageInfo info_of(const std::filesystem::path& path, const std::string& bytes) {
  ImageInfo info;
  const int len = static_cast<int>(bytes.size());
  if (!stbi_info_from_memory(as_stb(bytes), len, &info.width, &info.height, &info.channels))
    fail_decode(path);
  info.bits_per_channel = stbi_is_16_bit_from_memory(as_stb(bytes), len) ? 16 : 8;
  return info;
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

void append_bytes(void* context, void* data, int size) {
  static_cast<std::string*>(context)->append(static_cast<const char*>(data),
                                             static_cast<std::size_t>(size));
}

std::string encode_png(const std::string& name, const Image8& image) {
  check_image(name, image);
  std::string png;
  if (stbi_write_png_to_func(append_bytes, &png, image.width, image.height, image.channels,
                             image.pixels.data(), image.width * image.channels) == 0)
    mvp::detail::fail(name, ": PNG encoding failed");
  return png;
}

}  // namespace

ImageInfo read_image_info(const std::filesystem::path& path) {
  return info_of(path, read_bytes(path));
}

Image8 read_image(const std::filesystem::path& path, int channels) {
  return decode<Image8>(path, read_bytes(path), channels, stbi_load_from_memory);
}

Image16 read_image16(const std::filesystem::path& path, int channels) {
  return decode<Image16>(path, read_bytes(path), channels, stbi_load_16_from_memory);
}

Image16 read_label_image(const std::filesystem::path& path) {
  const std::string bytes = read_bytes(path);
  const ImageInfo info = info_of(path, bytes);
  if (info.channels != 1)
    mvp::detail::fail(path.string(), ": a label image needs 1 channel, the file has ",
                      info.channels);
  if (info.bits_per_channel == 16) return decode<Image16>(path, bytes, 1, stbi_load_16_from_memory);
  const Image8 img8 = decode<Image8>(path, bytes, 1, stbi_load_from_memory);
  Image16 img{img8.width, img8.height, 1, {}};
  img.pixels.assign(img8.pixels.begin(), img8.pixels.end());
  return img;
}

void write_png(const std::filesystem::path& path, const Image8& image, io::WriteMode mode) {
  const std::string png = encode_png(path.string(), image);
  io::write_file(path, png, mode);
}

void write_png(io::AtomicFile& out, const Image8& image) {
  out.write(encode_png(out.target().string(), image));
}

}  // namespace mvp::tools
