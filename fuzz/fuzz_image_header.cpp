// PNG and JPEG headers (io/image_header.hpp): any bytes give a header within the documented
// ranges or an mvp::Error, reading nothing past the end.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "mvp/io/image_header.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    const mvp::io::ImageHeader h = mvp::io::parse_image_header(bytes, "x.img");
    if (h.width == 0 || h.height == 0 || h.channels < 1 || h.channels > 4) std::abort();
  } catch (const mvp::Error&) {
  }
  return 0;
}
