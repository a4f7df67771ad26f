#pragma once
// NumPy .npy files (format version 1.0 written; 1.0, 2.0 and 3.0 read) for the five element
// types mvp outputs: float32, float64, int32, int64, uint8, little-endian, C order, any rank.
//
// Layout: "\x93NUMPY", major, minor, the header length (uint16 LE for 1.0, uint32 LE for 2.0 and
// 3.0), then the header: a Python dict literal such as
//   {'descr': '<f4', 'fortran_order': False, 'shape': (M, 14), }
// padded with spaces and ended by '\n' so that the data starts at a multiple of 64 bytes (the
// rule since NumPy 1.9; 16 is the legacy minimum), then the raw elements.
//
// The writer produces the bytes NumPy >= 1.24 writes for the same array (including the spaces
// it reserves after the dict so that the first axis can grow in place), so outputs can be
// compared byte for byte with np.save. Files are written atomically by default (atomic_file.hpp).
// The reader is strict: anything but the documented header, an unsupported descr, Fortran order,
// a truncated file or trailing bytes throws mvp::Error naming the file and the field. All calls
// allocate; this is output code, not the per-sweep hot path.
#include <algorithm>
#include <bit>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <ranges>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "mvp/core/error.hpp"
#include "mvp/io/atomic_file.hpp"
#include "mvp/io/read_file.hpp"

namespace mvp::io {

static_assert(std::endian::native == std::endian::little, "mvp writes little-endian .npy files");

enum class NpyDtype { float32, float64, int32, int64, uint8 };

template <class T>
struct NpyDtypeOf;
template <>
struct NpyDtypeOf<float> : std::integral_constant<NpyDtype, NpyDtype::float32> {};
template <>
struct NpyDtypeOf<double> : std::integral_constant<NpyDtype, NpyDtype::float64> {};
template <>
struct NpyDtypeOf<std::int32_t> : std::integral_constant<NpyDtype, NpyDtype::int32> {};
template <>
struct NpyDtypeOf<std::int64_t> : std::integral_constant<NpyDtype, NpyDtype::int64> {};
template <>
struct NpyDtypeOf<std::uint8_t> : std::integral_constant<NpyDtype, NpyDtype::uint8> {};

// An element type the .npy reader and writer support.
template <class T>
concept NpyElement = requires {
  NpyDtypeOf<T>::value;
};
static_assert(NpyElement<float> && NpyElement<std::uint8_t> && !NpyElement<std::uint16_t>);

// The descr string NumPy writes for the type ('|' for single bytes: no byte order).
constexpr std::string_view npy_descr(NpyDtype dtype) {
  switch (dtype) {
    case NpyDtype::float32:
      return "<f4";
    case NpyDtype::float64:
      return "<f8";
    case NpyDtype::int32:
      return "<i4";
    case NpyDtype::int64:
      return "<i8";
    case NpyDtype::uint8:
      return "|u1";
  }
  return "";
}

constexpr std::size_t npy_item_size(NpyDtype dtype) {
  switch (dtype) {
    case NpyDtype::float32:
      return 4;
    case NpyDtype::float64:
      return 8;
    case NpyDtype::int32:
      return 4;
    case NpyDtype::int64:
      return 8;
    case NpyDtype::uint8:
      return 1;
  }
  return 0;
}

namespace detail {

inline constexpr std::string_view npy_magic{"\x93NUMPY", 6};
// NumPy's ARRAY_ALIGN and GROWTH_AXIS_MAX_DIGITS (numpy/lib/format.py).
inline constexpr std::size_t npy_align = 64;
inline constexpr std::size_t npy_growth_axis_digits = 21;

// Product of the dimensions; false on overflow of size_t.
inline bool npy_element_count(std::span<const std::size_t> shape, std::size_t& count) {
  count = 1;
  for (const std::size_t d : shape) {
    if (d != 0 && count > std::numeric_limits<std::size_t>::max() / d) return false;
    count *= d;
  }
  return true;
}

// Python's repr of the shape tuple: (), (5,), (5, 14).
inline std::string npy_shape_repr(std::span<const std::size_t> shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) s += ", ";
    s += std::to_string(shape[i]);
  }
  if (shape.size() == 1) s += ",";
  return s + ")";
}

}  // namespace detail

// The complete version-1.0 header (magic to '\n') for a C-order array of the given descr
// (npy_descr(dtype) for mvp's element types; "|O" for the pickled object arrays of
// npy_dict.hpp); its size is a multiple of 64. Throws if the header would not fit the 16-bit
// length field (thousands of dimensions).
inline std::string npy_header(std::string_view descr, std::span<const std::size_t> shape) {
  std::string dict = "{'descr': '";
  dict += descr;
  dict += "', 'fortran_order': False, 'shape': ";
  dict += detail::npy_shape_repr(shape);
  dict += ", }";
  if (!shape.empty()) {
    const std::size_t digits = std::to_string(shape.front()).size();
    dict.append(detail::npy_growth_axis_digits - std::min(digits, detail::npy_growth_axis_digits),
                ' ');
  }
  const std::size_t prefix = detail::npy_magic.size() + 2 + 2;  // magic, version, uint16 length
  // NumPy always pads by 1..64 bytes (64 when already aligned), then ends with '\n'.
  const std::size_t pad = detail::npy_align - (prefix + dict.size() + 1) % detail::npy_align;
  const std::size_t header_len = dict.size() + pad + 1;
  if (header_len > 0xFFFF)
    mvp::detail::fail("npy_header: header of ", header_len, " bytes for ", shape.size(),
                      " dimensions does not fit format version 1.0");
  std::string out;
  out.reserve(prefix + header_len);
  out += detail::npy_magic;
  out += '\x01';
  out += '\x00';
  out += static_cast<char>(header_len & 0xFF);
  out += static_cast<char>(header_len >> 8);
  out += dict;
  out.append(pad, ' ');
  out += '\n';
  return out;
}

inline std::string npy_header(NpyDtype dtype, std::span<const std::size_t> shape) {
  return npy_header(npy_descr(dtype), shape);
}

// Writes a C-order array of the given shape into an open output file (for example one staged
// in an OutputTransaction). data.size() must equal the product of the shape.
template <std::ranges::contiguous_range R>
requires NpyElement<std::ranges::range_value_t<R>>
void write_npy(AtomicFile& out, const std::vector<std::size_t>& shape, const R& data) {
  using T = std::ranges::range_value_t<R>;
  std::size_t count = 0;
  if (!detail::npy_element_count(shape, count))
    mvp::detail::fail(out.target().string(), ": shape ", detail::npy_shape_repr(shape),
                      " overflows the element count");
  const auto size = static_cast<std::size_t>(std::ranges::size(data));
  if (count != size)
    mvp::detail::fail(out.target().string(), ": shape ", detail::npy_shape_repr(shape), " holds ",
                      count, " elements but data has ", size);
  out.write(npy_header(NpyDtypeOf<T>::value, shape));
  out.write(std::ranges::data(data), size * sizeof(T));
}

// Writes `path` (atomically unless mode is direct).
template <std::ranges::contiguous_range R>
requires NpyElement<std::ranges::range_value_t<R>>
void write_npy(const std::filesystem::path& path, const std::vector<std::size_t>& shape,
               const R& data, WriteMode mode = WriteMode::atomic) {
  AtomicFile out(path, mode);
  write_npy(out, shape, data);
  out.commit();
}

struct NpyHeader {
  int major_version = 1, minor_version = 0;
  NpyDtype dtype = NpyDtype::float32;
  std::vector<std::size_t> shape;
  std::size_t data_offset = 0;  // bytes before the first element
  std::size_t num_elements() const {
    std::size_t n = 1;
    for (const std::size_t d : shape) n *= d;
    return n;
  }
};

namespace detail {

// Recursive-descent parser of the header dict: exactly the keys descr, fortran_order and shape
// (any order, each once), Python string, bool and tuple-of-int literals, optional trailing
// comma, then only spaces and the final '\n'.
class NpyHeaderParser {
 public:
  NpyHeaderParser(std::string_view text, const std::string& source)
      : text_(text), source_(source) {}

  void parse(NpyHeader& h) {
    bool seen_descr = false, seen_order = false, seen_shape = false;
    skip_space();
    expect('{', "header");
    for (;;) {
      skip_space();
      if (peek() == '}') break;
      const std::string key = string_literal("header key");
      skip_space();
      expect(':', key);
      skip_space();
      if (key == "descr") {
        once(seen_descr, key);
        h.dtype = descr(string_literal(key));
      } else if (key == "fortran_order") {
        once(seen_order, key);
        if (boolean(key)) fail(key, "True is not supported (only C-order arrays)");
      } else if (key == "shape") {
        once(seen_shape, key);
        h.shape = shape();
      } else {
        fail(key, "unexpected key");
      }
      skip_space();
      if (peek() == ',') {
        ++pos_;
        continue;
      }
      if (peek() != '}') fail(key, "expected ',' or '}' after the value");
    }
    ++pos_;
    if (!seen_descr) fail("descr", "missing");
    if (!seen_order) fail("fortran_order", "missing");
    if (!seen_shape) fail("shape", "missing");
    while (pos_ < text_.size() && text_[pos_] == ' ') ++pos_;
    if (pos_ + 1 != text_.size() || text_[pos_] != '\n')
      fail("header", "expected spaces and a final newline after the dict");
  }

 private:
  [[noreturn]] void fail(std::string_view field, std::string_view what) const {
    mvp::detail::fail(source_, ": npy header field '", field, "': ", what, " (at byte ", pos_,
                      " of the header)");
  }
  char peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }
  void skip_space() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t')) ++pos_;
  }
  void expect(char c, std::string_view field) {
    if (peek() != c) fail(field, std::string("expected '") + c + "'");
    ++pos_;
  }
  void once(bool& seen, std::string_view key) {
    if (seen) fail(key, "duplicate key");
    seen = true;
  }
  std::string string_literal(std::string_view field) {
    const char quote = peek();
    if (quote != '\'' && quote != '"') fail(field, "expected a quoted string");
    const std::size_t begin = ++pos_;
    while (pos_ < text_.size() && text_[pos_] != quote) {
      if (text_[pos_] == '\\' || text_[pos_] == '\n') fail(field, "unsupported string literal");
      ++pos_;
    }
    if (pos_ >= text_.size()) fail(field, "unterminated string");
    return std::string(text_.substr(begin, pos_++ - begin));
  }
  bool boolean(std::string_view field) {
    for (const std::string_view word : {std::string_view("True"), std::string_view("False")})
      if (text_.substr(pos_, word.size()) == word) {
        pos_ += word.size();
        return word == "True";
      }
    fail(field, "expected True or False");
  }
  NpyDtype descr(const std::string& d) {
    for (const NpyDtype t :
         {NpyDtype::float32, NpyDtype::float64, NpyDtype::int32, NpyDtype::int64, NpyDtype::uint8})
      if (d == npy_descr(t)) return t;
    if (d == "<u1") return NpyDtype::uint8;  // byte order of a single byte is meaningless
    fail("descr", "'" + d + "' is not supported (need <f4, <f8, <i4, <i8 or |u1)");
  }
  std::vector<std::size_t> shape() {
    std::vector<std::size_t> dims;
    expect('(', "shape");
    bool trailing_comma = false;
    for (;;) {
      skip_space();
      if (peek() == ')') break;
      if (!std::isdigit(static_cast<unsigned char>(peek())))
        fail("shape", "expected a non-negative integer");
      std::size_t v = 0;
      while (std::isdigit(static_cast<unsigned char>(peek()))) {
        const auto digit = static_cast<std::size_t>(peek() - '0');
        if (v > (std::numeric_limits<std::size_t>::max() - digit) / 10)
          fail("shape", "dimension overflows");
        v = v * 10 + digit;
        ++pos_;
      }
      dims.push_back(v);
      skip_space();
      trailing_comma = false;
      if (peek() == ',') {
        ++pos_;
        trailing_comma = true;
        continue;
      }
      if (peek() != ')') fail("shape", "expected ',' or ')'");
    }
    // Python: (5) is the integer 5, not a tuple; NumPy writes (5,).
    if (dims.size() == 1 && !trailing_comma) fail("shape", "(n) is not a tuple; expected (n,)");
    ++pos_;
    return dims;
  }

  std::string_view text_;
  const std::string& source_;
  std::size_t pos_ = 0;
};

}  // namespace detail

// Parses the header at the start of `bytes` (the whole file, or at least its header) and checks
// that `file_size` bytes hold exactly the data it announces. `source` names the file in errors.
inline NpyHeader parse_npy_header(std::string_view bytes, std::size_t file_size,
                                  const std::string& source) {
  auto fail = [&](std::string_view field, auto&&... what) {
    mvp::detail::fail(source, ": npy ", field, ": ", what...);
  };
  if (bytes.size() < 8 || bytes.substr(0, 6) != detail::npy_magic)
    fail("magic", "not a .npy file (expected \\x93NUMPY)");
  NpyHeader h;
  h.major_version = static_cast<unsigned char>(bytes[6]);
  h.minor_version = static_cast<unsigned char>(bytes[7]);
  if (h.major_version < 1 || h.major_version > 3 || h.minor_version != 0)
    fail("version", h.major_version, ".", h.minor_version, " is not supported (need 1.0 to 3.0)");
  const std::size_t len_bytes = h.major_version == 1 ? 2 : 4;
  if (bytes.size() < 8 + len_bytes) fail("header length", "file truncated");
  std::size_t header_len = 0;
  for (std::size_t i = 0; i < len_bytes; ++i)
    header_len |= std::size_t{static_cast<unsigned char>(bytes[8 + i])} << (8 * i);
  h.data_offset = 8 + len_bytes + header_len;
  if (bytes.size() < h.data_offset)
    fail("header length", header_len, " bytes exceed the file (", bytes.size(), " bytes)");
  detail::NpyHeaderParser(bytes.substr(8 + len_bytes, header_len), source).parse(h);
  std::size_t count = 0;
  if (!detail::npy_element_count(h.shape, count) ||
      count > std::numeric_limits<std::size_t>::max() / npy_item_size(h.dtype))
    fail("shape", detail::npy_shape_repr(h.shape), " overflows the element count");
  const std::size_t data_bytes = count * npy_item_size(h.dtype);
  if (file_size < h.data_offset || file_size - h.data_offset != data_bytes)
    fail("data", "shape ", detail::npy_shape_repr(h.shape), " of ", npy_descr(h.dtype), " needs ",
         data_bytes, " bytes after the header, the file has ",
         file_size < h.data_offset ? 0 : file_size - h.data_offset);
  return h;
}

template <NpyElement T>
struct NpyArray {
  std::vector<std::size_t> shape;
  std::vector<T> data;  // C order
};

// The readers take regular files of at most `max_bytes` bytes (read_file.hpp).
inline NpyHeader read_npy_header(const std::filesystem::path& path,
                                 std::uint64_t max_bytes = FileLimits::npy) {
  const std::string bytes = read_file(path, max_bytes, ".npy file");
  return parse_npy_header(bytes, bytes.size(), path.string());
}

// The array in `bytes` (a whole .npy file); its descr must match T exactly (no conversion).
// `source` names the file in errors.
template <NpyElement T>
NpyArray<T> parse_npy(std::string_view bytes, const std::string& source) {
  const NpyHeader h = parse_npy_header(bytes, bytes.size(), source);
  if (h.dtype != NpyDtypeOf<T>::value)
    mvp::detail::fail(source, ": npy descr: '", npy_descr(h.dtype), "', expected '",
                      npy_descr(NpyDtypeOf<T>::value), "'");
  NpyArray<T> a;
  a.shape = h.shape;
  a.data.resize(h.num_elements());
  if (!a.data.empty())
    std::memcpy(a.data.data(), bytes.data() + h.data_offset, a.data.size() * sizeof(T));
  return a;
}

// Reads `path` (see parse_npy).
template <NpyElement T>
NpyArray<T> read_npy(const std::filesystem::path& path, std::uint64_t max_bytes = FileLimits::npy) {
  return parse_npy<T>(read_file(path, max_bytes, ".npy file"), path.string());
}

}  // namespace mvp::io
