// .npy files (io/npy.hpp): the header parser and the reader of every element type; a parsed
// array always holds exactly the elements its shape announces.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "mvp/io/npy.hpp"

namespace {

template <class T>
void read_as(std::string_view bytes) {
  try {
    const auto a = mvp::io::parse_npy<T>(bytes, "x.npy");
    std::size_t n = 1;
    for (const std::size_t d : a.shape) n *= d;
    if (n != a.data.size()) std::abort();
  } catch (const mvp::Error&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    const mvp::io::NpyHeader h = mvp::io::parse_npy_header(bytes, bytes.size(), "x.npy");
    if (h.data_offset > bytes.size()) std::abort();
  } catch (const mvp::Error&) {
  }
  read_as<float>(bytes);
  read_as<double>(bytes);
  read_as<std::int32_t>(bytes);
  read_as<std::int64_t>(bytes);
  read_as<std::uint8_t>(bytes);
  return 0;
}
