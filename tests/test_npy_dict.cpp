// The reference's *.pkl.npy files (io/npy_dict.hpp): our writer's bytes equal np.save's for the
// same dicts (every element type, empty arrays, one and many keys, long shapes and data), our
// reader reads them back and reads NumPy's own files (pickle protocols 2 to 4, the reference's
// float64 empties), and refuses hostile or unsupported pickles with a message naming the file.
// NumPy's side is tests/npy_dict_check.py, run with /usr/bin/python3.
#include <doctest/doctest.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mvp/io/npy_dict.hpp"
#include "support/files.hpp"
#include "support/run_tool.hpp"

namespace fs = std::filesystem;
using mvp::io::NpyDictEntry;
using mvp::io::NpyDtype;

namespace {

using mvp::test::TempDir;

// The formula shared with npy_dict_check.py: element i of the flat C-order array.
template <class T>
T formula(std::int64_t i) {
  if constexpr (std::is_same_v<T, float>)
    return static_cast<float>(static_cast<double>(i) * 0.25 - 3.0);
  if constexpr (std::is_same_v<T, double>) return static_cast<double>(i) * 0.37 - 5.0;
  if constexpr (std::is_same_v<T, std::int32_t>) return static_cast<std::int32_t>(i * 7919 - 1000);
  if constexpr (std::is_same_v<T, std::int64_t>) return i * 3000000007LL - 5;
  if constexpr (std::is_same_v<T, std::uint8_t>) return static_cast<std::uint8_t>((i * 37) % 256);
}

struct Spec {
  std::string name, dtype;
  std::vector<std::size_t> shape;
};

// Owns the arrays of one dict so that entries can point into them.
struct Dict {
  std::vector<std::vector<float>> f4;
  std::vector<std::vector<double>> f8;
  std::vector<std::vector<std::int32_t>> i4;
  std::vector<std::vector<std::int64_t>> i8;
  std::vector<std::vector<std::uint8_t>> u1;
  std::vector<NpyDictEntry> entries;

  template <class T>
  static std::vector<T> values(std::size_t n) {
    std::vector<T> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = formula<T>(static_cast<std::int64_t>(i));
    return v;
  }

  explicit Dict(const std::vector<Spec>& specs) {
    f4.reserve(specs.size());
    f8.reserve(specs.size());
    i4.reserve(specs.size());
    i8.reserve(specs.size());
    u1.reserve(specs.size());
    for (const Spec& s : specs) {
      std::size_t n = 1;
      for (std::size_t d : s.shape) n *= d;
      if (s.dtype == "f4")
        entries.push_back(
            mvp::io::npy_dict_entry(s.name, s.shape, f4.emplace_back(values<float>(n))));
      else if (s.dtype == "f8")
        entries.push_back(
            mvp::io::npy_dict_entry(s.name, s.shape, f8.emplace_back(values<double>(n))));
      else if (s.dtype == "i4")
        entries.push_back(
            mvp::io::npy_dict_entry(s.name, s.shape, i4.emplace_back(values<std::int32_t>(n))));
      else if (s.dtype == "i8")
        entries.push_back(
            mvp::io::npy_dict_entry(s.name, s.shape, i8.emplace_back(values<std::int64_t>(n))));
      else
        entries.push_back(
            mvp::io::npy_dict_entry(s.name, s.shape, u1.emplace_back(values<std::uint8_t>(n))));
    }
  }
};

std::vector<std::pair<std::string, std::vector<Spec>>> cases() {
  std::vector<std::pair<std::string, std::vector<Spec>>> c = {
      // The reference's dict, with the sizes of a nuScenes sweep (data > 4 GB aside, every
      // opcode size class: BININT2 shapes, BINBYTES data).
      {"reference.pkl.npy",
       {{"virtual_points", "f4", {4000, 14}},
        {"real_points", "f4", {1234, 15}},
        {"real_points_indice", "i8", {1234}}}},
      {"reference_empty.pkl.npy",
       {{"virtual_points", "f4", {0, 14}},
        {"real_points", "f4", {0, 15}},
        {"real_points_indice", "i8", {0}}}},
      {"small.pkl.npy",
       {{"virtual_points", "f4", {2, 14}},
        {"real_points", "f4", {3, 15}},
        {"real_points_indice", "i8", {3}}}},
      {"one_key.pkl.npy", {{"a", "f8", {5}}}},
      {"no_key.pkl.npy", {}},
      {"all_types.pkl.npy",
       {{"u", "u1", {3}},
        {"f", "f8", {300}},
        {"i", "i4", {2, 3, 4}},
        {"l", "i8", {70000}},
        {"e", "u1", {0}},
        {"g", "f4", {1, 1, 1, 2}},
        {"s", "f4", {}},
        {"z", "i4", {0, 3}}}},
  };
  // Names built by appends: GCC 12's -Wstringop-overflow misfires on "literal" + std::string&&.
  const auto key = [](int i) {
    std::string k = "k";
    k += std::to_string(i);
    return k;
  };
  std::vector<Spec> many, full;
  for (int i = 0; i < 1001; ++i) many.push_back({key(i), "i4", {1}});
  for (int i = 0; i < 1000; ++i) full.push_back({key(i), "u1", {1}});
  c.emplace_back("many_keys.pkl.npy", many);  // more than one pickler batch (memo ids >= 256)
  c.emplace_back("batch_of_1000.pkl.npy", full);
  return c;
}

void require_numpy() {
  REQUIRE_MESSAGE(std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") == 0,
                  "this test needs /usr/bin/python3 with numpy (apt-get install python3-numpy)");
}

}  // namespace

TEST_CASE(
    "write_npy_dict is byte-identical to np.save, and NumPy loads it; our reader reads "
    "NumPy's files and refuses hostile ones") {
  require_numpy();
  TempDir dir("npy_dict");
  nlohmann::json spec = nlohmann::json::array();
  for (const auto& [file, specs] : cases()) {
    const Dict d(specs);
    mvp::io::write_npy_dict(dir / file, d.entries);
    nlohmann::json entries = nlohmann::json::array();
    for (const Spec& s : specs)
      entries.push_back({{"name", s.name}, {"dtype", s.dtype}, {"shape", s.shape}});
    spec.push_back({{"file", file}, {"entries", entries}});

    // Our own reader gives back the same dict.
    const auto back = mvp::io::read_npy_dict(dir / file);
    REQUIRE(back.size() == specs.size());
    for (std::size_t i = 0; i < specs.size(); ++i) {
      CHECK(back[i].name == specs[i].name);
      CHECK(back[i].shape == specs[i].shape);
      CHECK(back[i].dtype == d.entries[i].dtype);
      CHECK(back[i].data.size() == d.entries[i].bytes);
      // memcmp must not see the null pointers of empty arrays, even for 0 bytes.
      CHECK((d.entries[i].bytes == 0 ||
             std::memcmp(back[i].data.data(), d.entries[i].data, d.entries[i].bytes) == 0));
    }
  }
  mvp::test::put(dir / "spec.json", spec.dump());
  const auto check =
      mvp::test::run_command("/usr/bin/python3 " MVP_TESTS_DIR "/npy_dict_check.py " +
                             mvp::test::shell_quote(dir.path().string()));
  INFO(check.output);
  REQUIRE(check.status == 0);

  const auto numpy_spec = nlohmann::json::parse(mvp::test::slurp(dir / "numpy" / "spec.json"));
  for (const auto& name : numpy_spec["readable"]) {
    INFO(name.get<std::string>());
    const auto d = mvp::io::read_npy_dict(dir / "numpy" / name.get<std::string>());
    REQUIRE(d.size() == 3);
    CHECK(d[0].name == "virtual_points");
    CHECK(d[1].name == "real_points");
    CHECK(d[2].name == "real_points_indice");
    if (name == "reference_empty.pkl.npy") {
      CHECK(d[0].dtype == NpyDtype::float64);
      CHECK(d[0].shape == std::vector<std::size_t>{0, 14});
      CHECK(d[2].shape == std::vector<std::size_t>{0});
    } else {
      CHECK(d[0].shape == std::vector<std::size_t>{2, 14});
      CHECK(d[1].shape == std::vector<std::size_t>{3, 15});
      const auto idx = d[2].values<std::int64_t>();
      CHECK(idx == std::vector<std::int64_t>{-5, 3000000002LL, 6000000009LL});
      const auto v = d[1].values<float>();
      CHECK(v[44] == formula<float>(44));
    }
  }
  for (const auto& name : numpy_spec["hostile"]) {
    const fs::path p = dir / "numpy" / name.get<std::string>();
    const std::string msg = mvp::test::error_message([&] { (void)mvp::io::read_npy_dict(p); });
    INFO(name.get<std::string>() << ": " << msg);
    CHECK(!msg.empty());
    CHECK(msg.find(p.string()) != std::string::npos);
  }
}

TEST_CASE("read_npy_dict: every truncation of a valid file is an error naming the file") {
  TempDir dir("npy_dict_trunc");
  const Dict d({{"virtual_points", "f4", {2, 14}}, {"real_points_indice", "i8", {3}}});
  mvp::io::write_npy_dict(dir / "a.pkl.npy", d.entries);
  const std::string bytes = mvp::test::slurp(dir / "a.pkl.npy");
  for (std::size_t len = 0; len < bytes.size(); ++len) {
    const std::string msg = mvp::test::error_message([&] {
      (void)mvp::io::parse_npy_dict(std::string_view(bytes).substr(0, len), "cut.pkl.npy");
    });
    INFO("length " << len);
    REQUIRE(msg.rfind("cut.pkl.npy", 0) == 0);
  }
  // Trailing bytes after STOP.
  CHECK(mvp::test::error_message([&] {
          (void)mvp::io::parse_npy_dict(bytes + "x", "x.pkl.npy");
        }).find("after STOP") != std::string::npos);
  // A plain .npy of numbers is not a dict file.
  CHECK(mvp::test::error_message([&] {
          (void)mvp::io::parse_npy_dict(
              mvp::io::npy_header(NpyDtype::float32, std::vector<std::size_t>{0}), "plain.npy");
        }).find("not that of a pickled 0-d object array") != std::string::npos);
}

TEST_CASE("write_npy_dict rejects inconsistent entries and duplicate keys, writing nothing") {
  TempDir dir("npy_dict_bad");
  std::vector<float> v(6);
  NpyDictEntry e = mvp::io::npy_dict_entry("a", {2, 3}, v);
  e.bytes = 20;
  CHECK(mvp::test::error_message([&] {
          mvp::io::write_npy_dict(dir / "bad.pkl.npy", {&e, 1});
        }).find("20 bytes for shape (2, 3)") != std::string::npos);
  const std::vector<NpyDictEntry> twice = {mvp::io::npy_dict_entry("a", {6}, v),
                                           mvp::io::npy_dict_entry("a", {6}, v)};
  CHECK(mvp::test::error_message([&] {
          mvp::io::write_npy_dict(dir / "twice.pkl.npy", twice);
        }).find("given twice") != std::string::npos);
  CHECK(mvp::test::error_message([&] {
          (void)mvp::io::npy_dict_entry("b", {4}, v);
        }).find("does not hold") != std::string::npos);
  CHECK(fs::is_empty(dir.path()));
}
