// io::read_file / RegularFile: only regular files are read, sizes are checked before reading,
// and every error names the file and its role.
#include "mvp/io/read_file.hpp"

#include <doctest/doctest.h>
#include <sys/stat.h>

#include <filesystem>
#include <string>

#include "support/files.hpp"

namespace fs = std::filesystem;
using mvp::test::error_message;
using mvp::test::TempDir;

TEST_CASE("read_file returns the exact bytes of a regular file, also through a symbolic link") {
  const TempDir tmp("read_file_ok");
  std::string bytes;
  for (int i = 0; i < 70000; ++i) bytes.push_back(char(i * 7));
  mvp::test::put(tmp / "f.bin", bytes);
  CHECK(mvp::io::read_file(tmp / "f.bin", bytes.size(), "test file") == bytes);
  fs::create_symlink(tmp / "f.bin", tmp / "link");
  CHECK(mvp::io::read_file(tmp / "link", 1 << 20, "test file") == bytes);
  mvp::test::put(tmp / "empty", "");
  CHECK(mvp::io::read_file(tmp / "empty", 0, "test file").empty());
  mvp::io::RegularFile f(tmp / "f.bin", 1 << 20, "test file");
  CHECK(f.size() == bytes.size());
}

TEST_CASE("read_file refuses directories, devices, FIFOs and files over the cap, naming them") {
  const TempDir tmp("read_file_bad");
  const auto msg = [](const fs::path& p, std::uint64_t cap = 1 << 20) {
    return error_message([&] { (void)mvp::io::read_file(p, cap, "calibration file"); });
  };
  CHECK(msg(tmp.path()) ==
        tmp.path().string() + ": is a directory, not a regular file (calibration file)");
  CHECK(msg("/dev/zero") ==
        "/dev/zero: is a character device, not a regular file (calibration "
        "file)");
  REQUIRE(::mkfifo((tmp / "fifo").c_str(), 0600) == 0);  // no writer: must not hang
  CHECK(msg(tmp / "fifo") ==
        (tmp / "fifo").string() + ": is a FIFO, not a regular file (calibration file)");
  CHECK(msg(tmp / "missing") ==
        (tmp / "missing").string() + ": cannot open calibration file: No such file or directory");
  mvp::test::put(tmp / "big", std::string(1001, 'x'));
  CHECK(msg(tmp / "big", 1000) ==
        (tmp / "big").string() +
            ": 1001 bytes exceed the limit of 1000 bytes for a calibration file");
  fs::create_symlink("/dev/zero", tmp / "zero_link");
  CHECK(msg(tmp / "zero_link").find("is a character device") != std::string::npos);
}
