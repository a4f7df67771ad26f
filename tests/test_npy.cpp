// .npy writer and reader: exact header bytes (as NumPy writes them), round trips for every
// element type and shape, strict rejection of malformed files, and a cross-check with NumPy
// itself through tests/npy_reader_check.py.
#include <doctest/doctest.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "mvp/io/npy.hpp"
#include "support/files.hpp"

namespace fs = std::filesystem;
using mvp::io::NpyDtype;

namespace {

using mvp::test::put;
using mvp::test::slurp;
using mvp::test::TempDir;

std::size_t product(const std::vector<std::size_t>& shape) {
  std::size_t n = 1;
  for (std::size_t d : shape) n *= d;
  return n;
}

// The formula shared with npy_reader_check.py: element i of the flat C-order array.
template <class T>
T formula(std::int64_t i) {
  if constexpr (std::is_same_v<T, float>)
    return static_cast<float>(static_cast<double>(i) * 0.37 - 5);
  if constexpr (std::is_same_v<T, double>) return static_cast<double>(i) * 0.37 - 5;
  if constexpr (std::is_same_v<T, std::int32_t>) return static_cast<std::int32_t>(i * 7919 - 1000);
  if constexpr (std::is_same_v<T, std::int64_t>) return i * 3000000007LL - 5;
  if constexpr (std::is_same_v<T, std::uint8_t>) return static_cast<std::uint8_t>((i * 37) % 256);
}

template <class T>
std::vector<T> formula_values(std::size_t n) {
  std::vector<T> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = formula<T>(static_cast<std::int64_t>(i));
  return v;
}

template <class T>
std::string short_descr() {
  return std::string(mvp::io::npy_descr(mvp::io::NpyDtypeOf<T>::value).substr(1));
}

std::string shape_name(const std::vector<std::size_t>& shape) {
  if (shape.empty()) return "scalar";
  std::string s;
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) s += 'x';
    s += std::to_string(shape[i]);
  }
  return s;
}

std::vector<std::size_t> parse_shape(const std::string& s) {
  std::vector<std::size_t> shape;
  if (s == "scalar") return shape;
  std::size_t start = 0;
  while (start <= s.size()) {
    const std::size_t end = std::min(s.find('x', start), s.size());
    shape.push_back(std::stoul(s.substr(start, end - start)));
    start = end + 1;
  }
  return shape;
}

template <class T>
std::vector<T> random_values(std::size_t n, std::mt19937& rng) {
  std::vector<T> v(n);
  if constexpr (std::is_floating_point_v<T>) {
    std::uniform_real_distribution<double> u(-1e6, 1e6);
    for (T& x : v) x = static_cast<T>(u(rng));
  } else {
    std::uniform_int_distribution<long long> u(std::numeric_limits<T>::min(),
                                               std::numeric_limits<T>::max());
    for (T& x : v) x = static_cast<T>(u(rng));
  }
  return v;
}

// Bitwise equality (NaN payloads and -0 included).
template <class T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

std::string message_of_read(const fs::path& p) {
  try {
    (void)mvp::io::read_npy<float>(p);
  } catch (const mvp::Error& e) {
    return e.what();
  }
  return "";
}

// A file with a hand-written header dict (padded to 64 like NumPy) and `data_bytes` zero bytes.
std::string npy_with_dict(const std::string& dict, std::size_t data_bytes, int major = 1) {
  const std::size_t prefix = major == 1 ? 10 : 12;
  std::string header = dict;
  while ((prefix + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string out("\x93NUMPY", 6);
  out += static_cast<char>(major);
  out += '\0';
  const std::size_t len = header.size();
  for (std::size_t i = 0; i < prefix - 8; ++i) out += static_cast<char>((len >> (8 * i)) & 0xFF);
  return out + header + std::string(data_bytes, '\0');
}

}  // namespace

TEST_CASE("npy_header is byte-identical to the header NumPy 1.24 writes") {
  // Printed by NumPy 1.24.2: np.save(buf, a); buf.getvalue()[:128]. 'v' = 118 = header length.
  const std::string dict_0x14 = "{'descr': '<f4', 'fortran_order': False, 'shape': (0, 14), }";
  const std::string expected_0x14 = std::string("\x93NUMPY\x01\x00v\x00", 10) + dict_0x14 +
                                    std::string(128 - 10 - dict_0x14.size() - 1, ' ') + "\n";
  CHECK(mvp::io::npy_header(NpyDtype::float32, std::vector<std::size_t>{0, 14}) == expected_0x14);

  const std::string dict_3 = "{'descr': '<i8', 'fortran_order': False, 'shape': (3,), }";
  CHECK(mvp::io::npy_header(NpyDtype::int64, std::vector<std::size_t>{3}) ==
        std::string("\x93NUMPY\x01\x00v\x00", 10) + dict_3 +
            std::string(128 - 10 - dict_3.size() - 1, ' ') + "\n");

  const std::string dict_scalar = "{'descr': '|u1', 'fortran_order': False, 'shape': (), }";
  CHECK(mvp::io::npy_header(NpyDtype::uint8, std::vector<std::size_t>{}) ==
        std::string("\x93NUMPY\x01\x00v\x00", 10) + dict_scalar +
            std::string(128 - 10 - dict_scalar.size() - 1, ' ') + "\n");

  for (const NpyDtype t :
       {NpyDtype::float32, NpyDtype::float64, NpyDtype::int32, NpyDtype::int64, NpyDtype::uint8})
    for (const std::vector<std::size_t>& shape :
         {std::vector<std::size_t>{}, {0}, {123456789012}, {5, 14}, {1, 2, 3, 4, 5, 6, 7}}) {
      const std::string h = mvp::io::npy_header(t, shape);
      CHECK(h.size() % 64 == 0);
      CHECK(h.back() == '\n');
      CHECK(static_cast<std::size_t>(static_cast<unsigned char>(h[8]) +
                                     256 * static_cast<unsigned char>(h[9])) == h.size() - 10);
    }
}

TEST_CASE_TEMPLATE("write_npy / read_npy round-trip every shape", T, float, double, std::int32_t,
                   std::int64_t, std::uint8_t) {
  TempDir dir("npy_roundtrip");
  std::mt19937 rng(7);
  const std::vector<std::vector<std::size_t>> shapes = {
      {}, {0}, {1}, {13}, {0, 14}, {14, 0}, {5, 14}, {2, 3, 4}, {1, 1, 1, 1, 2}};
  for (const auto& shape : shapes) {
    CAPTURE(shape_name(shape));
    const std::vector<T> values = random_values<T>(product(shape), rng);
    const fs::path p = dir.path() / ("a_" + shape_name(shape) + ".npy");
    mvp::io::write_npy(p, shape, values);
    const mvp::io::NpyArray<T> back = mvp::io::read_npy<T>(p);
    CHECK(back.shape == shape);
    CHECK(same_bytes(back.data, values));
    const std::string bytes = slurp(p);
    const mvp::io::NpyHeader h = mvp::io::read_npy_header(p);
    CHECK(h.data_offset % 64 == 0);
    CHECK(bytes.size() == h.data_offset + values.size() * sizeof(T));
    CHECK(h.major_version == 1);
  }
  // Nothing but the written files (no temporaries).
  CHECK(static_cast<std::size_t>(std::distance(fs::directory_iterator(dir.path()),
                                               fs::directory_iterator())) == shapes.size());
}

TEST_CASE_TEMPLATE("write_npy keeps special floating-point values bit for bit", T, float, double) {
  TempDir dir("npy_special");
  const std::vector<T> v = {
      std::numeric_limits<T>::quiet_NaN(),  -std::numeric_limits<T>::infinity(),
      std::numeric_limits<T>::infinity(),   T(-0.0),
      std::numeric_limits<T>::denorm_min(), std::numeric_limits<T>::max(),
      std::numeric_limits<T>::lowest()};
  const fs::path p = dir.path() / "special.npy";
  mvp::io::write_npy(p, {v.size()}, v, mvp::io::WriteMode::direct);
  CHECK(same_bytes(mvp::io::read_npy<T>(p).data, v));
}

TEST_CASE("write_npy rejects data that does not match the shape, naming the file") {
  TempDir dir("npy_bad_shape");
  const fs::path p = dir.path() / "bad.npy";
  const std::vector<float> v(41);
  try {
    mvp::io::write_npy(p, {3, 14}, v);
    FAIL("no error");
  } catch (const mvp::Error& e) {
    const std::string msg = e.what();
    CHECK(msg.find(p.string()) != std::string::npos);
    CHECK(msg.find("(3, 14) holds 42 elements but data has 41") != std::string::npos);
  }
  CHECK(fs::is_empty(dir.path()));  // no file, no temporary
}

TEST_CASE("read_npy accepts the header variants NumPy can write") {
  TempDir dir("npy_variants");
  const fs::path p = dir.path() / "v.npy";
  const std::vector<float> v = formula_values<float>(6);
  std::string data(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float));
  auto read_back = [&](const std::string& file) {
    put(p, file);
    return mvp::io::read_npy<float>(p);
  };
  SUBCASE("format 2.0 and 3.0 (4-byte header length)") {
    for (const int major : {2, 3}) {
      std::string f =
          npy_with_dict("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", 0, major);
      const auto a = read_back(f + data);
      CHECK(a.shape == std::vector<std::size_t>{2, 3});
      CHECK(same_bytes(a.data, v));
      CHECK(mvp::io::read_npy_header(p).major_version == major);
    }
  }
  SUBCASE("other key order, double quotes, no trailing comma, legacy 16-byte alignment") {
    std::string dict = "{\"shape\": (6,), \"fortran_order\": False, \"descr\": \"<f4\"}";
    std::string header = dict;
    while ((10 + header.size() + 1) % 16 != 0) header += ' ';
    header += '\n';
    std::string f("\x93NUMPY\x01\x00", 8);
    f += static_cast<char>(header.size());
    f += '\0';
    const auto a = read_back(f + header + data);
    CHECK(a.shape == std::vector<std::size_t>{6});
    CHECK(same_bytes(a.data, v));
  }
  SUBCASE("'<u1' for bytes") {
    put(p, npy_with_dict("{'descr': '<u1', 'fortran_order': False, 'shape': (4,), }", 4));
    CHECK(mvp::io::read_npy<std::uint8_t>(p).data.size() == 4);
  }
}

TEST_CASE("read_npy rejects malformed files with errors naming the file and the field") {
  TempDir dir("npy_malformed");
  const fs::path p = dir.path() / "m.npy";
  const std::string good_dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }";
  auto check = [&](const std::string& bytes, const std::string& field) {
    put(p, bytes);
    const std::string msg = message_of_read(p);
    CAPTURE(msg);
    CHECK(msg.find(p.string()) != std::string::npos);
    CHECK(msg.find(field) != std::string::npos);
  };
  put(p, npy_with_dict(good_dict, 8));  // the unmodified file is valid
  CHECK(message_of_read(p).empty());

  check("", "magic");
  check("PK\x03\x04 not npy at all", "magic");
  std::string v4 = npy_with_dict(good_dict, 8);
  v4[6] = 4;
  check(v4, "version");
  std::string minor = npy_with_dict(good_dict, 8);
  minor[7] = 1;
  check(minor, "version");
  check(std::string("\x93NUMPY\x02\x00\x10", 9), "header length");
  std::string long_len = npy_with_dict(good_dict, 8);
  long_len[9] = '\x7f';
  check(long_len, "header length");
  check(npy_with_dict("{'descr': '>f4', 'fortran_order': False, 'shape': (2,), }", 8),
        "'descr': '>f4' is not supported");
  check(npy_with_dict("{'descr': '<f2', 'fortran_order': False, 'shape': (2,), }", 4), "'descr'");
  check(npy_with_dict("{'descr': '<f4', 'fortran_order': True, 'shape': (2,), }", 8),
        "'fortran_order': True is not supported");
  check(npy_with_dict("{'descr': '<f4', 'fortran_order': Maybe, 'shape': (2,), }", 8),
        "'fortran_order'");
  check(npy_with_dict("{'descr': '<f4', 'shape': (2,), }", 8), "'fortran_order': missing");
  check(npy_with_dict("{'fortran_order': False, 'shape': (2,), }", 8), "'descr': missing");
  check(npy_with_dict("{'descr': '<f4', 'fortran_order': False, }", 8), "'shape': missing");
  check(
      npy_with_dict("{'descr': '<f4', 'descr': '<f4', 'fortran_order': False, 'shape': (2,), }", 8),
      "'descr': duplicate");
  check(npy_with_dict("{'descr': '<f4', 'fortran_order': False, 'shape': (2,), 'extra': 1, }", 8),
        "'extra': unexpected key");
  check(npy_with_dict("{'descr': '<f4', 'fortran_order': False, 'shape': (2), }", 8),
        "'shape': (n) is not a tuple");
  check(npy_with_dict("{'descr': '<f4', 'fortran_order': False, 'shape': (-2,), }", 8), "'shape'");
  check(npy_with_dict("{'descr': '<f4', 'fortran_order': False, 'shape': (2.5,), }", 8), "'shape'");
  check(npy_with_dict(
            "{'descr': '<f4', 'fortran_order': False, 'shape': (99999999999999999999999,), }", 8),
        "'shape': dimension overflows");
  check(npy_with_dict("{'descr': '<f4', 'fortran_order': False, 'shape': (2,), } junk", 8),
        "'header'");
  check(npy_with_dict("{'descr': '<f4 , 'fortran_order': False, 'shape': (2,), }", 8), "'");
  check(npy_with_dict(good_dict, 7), "data");  // truncated
  check(npy_with_dict(good_dict, 9), "data");  // trailing byte
  std::string no_newline = npy_with_dict(good_dict, 0);
  no_newline.back() = ' ';
  check(no_newline + std::string(8, '\0'), "'header'");
  // Right file, wrong element type.
  put(p, npy_with_dict("{'descr': '<f8', 'fortran_order': False, 'shape': (1,), }", 8));
  const std::string msg = message_of_read(p);
  CHECK(msg.find("descr: '<f8', expected '<f4'") != std::string::npos);
  CHECK_THROWS_AS(mvp::io::read_npy<float>(dir.path() / "missing.npy"), mvp::Error);
}

namespace {

// Writes the C++ side of the NumPy cross-check; returns the number of files.
template <class T>
int write_formula_files(const fs::path& dir) {
  int n = 0;
  for (const std::vector<std::size_t>& shape :
       {std::vector<std::size_t>{}, {0}, {7}, {0, 14}, {3, 14}, {2, 3, 4}}) {
    mvp::io::write_npy(dir / ("cpp_" + short_descr<T>() + "_" + shape_name(shape) + ".npy"), shape,
                       formula_values<T>(product(shape)));
    ++n;
  }
  return n;
}

// Reads one py_<descr>_<shape>_v<major>.npy written by NumPy and checks it against the formula.
template <class T>
void check_formula_file(const fs::path& p, const std::vector<std::size_t>& shape, int major) {
  const mvp::io::NpyArray<T> a = mvp::io::read_npy<T>(p);
  CHECK(a.shape == shape);
  CHECK(same_bytes(a.data, formula_values<T>(product(shape))));
  CHECK(mvp::io::read_npy_header(p).major_version == major);
}

}  // namespace

TEST_CASE("NumPy reads what write_npy writes, and read_npy reads what NumPy writes") {
  if (std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") != 0)
    FAIL("this test needs /usr/bin/python3 with numpy (Debian: apt-get install python3-numpy)");
  TempDir dir("npy_numpy");
  int written = 0;
  written += write_formula_files<float>(dir.path());
  written += write_formula_files<double>(dir.path());
  written += write_formula_files<std::int32_t>(dir.path());
  written += write_formula_files<std::int64_t>(dir.path());
  written += write_formula_files<std::uint8_t>(dir.path());
  const fs::path script = fs::path(__FILE__).parent_path() / "npy_reader_check.py";
  REQUIRE(fs::exists(script));
  const std::string cmd = "/usr/bin/python3 '" + script.string() + "' '" + dir.path().string() +
                          "' " + std::to_string(written);
  REQUIRE(std::system(cmd.c_str()) == 0);

  int read = 0, versions_seen = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) {
    const std::string name = e.path().filename().string();
    if (name.rfind("py_", 0) != 0) continue;
    CAPTURE(name);
    // py_<descr>_<shape>_v<major>.npy
    const std::string stem = e.path().stem().string().substr(3);
    const std::string descr = stem.substr(0, 2);
    const std::size_t v = stem.rfind("_v");
    const std::vector<std::size_t> shape = parse_shape(stem.substr(3, v - 3));
    const int major = std::stoi(stem.substr(v + 2));
    versions_seen |= 1 << major;
    if (descr == "f4")
      check_formula_file<float>(e.path(), shape, major);
    else if (descr == "f8")
      check_formula_file<double>(e.path(), shape, major);
    else if (descr == "i4")
      check_formula_file<std::int32_t>(e.path(), shape, major);
    else if (descr == "i8")
      check_formula_file<std::int64_t>(e.path(), shape, major);
    else if (descr == "u1")
      check_formula_file<std::uint8_t>(e.path(), shape, major);
    else
      FAIL("unexpected file " << name);
    ++read;
  }
  CHECK(read == 33);  // 5 dtypes x 6 shapes in format 1.0, plus three 2.0/3.0 files
  CHECK(versions_seen == ((1 << 1) | (1 << 2) | (1 << 3)));
}
