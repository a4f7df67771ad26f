// Atomic file output: success, overwrite, failures (missing directory, read-only directory,
// target is a directory, parent is a file), no temporary left behind, output transactions.
#include <doctest/doctest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include "mvp/io/atomic_file.hpp"
#include "support/files.hpp"

namespace fs = std::filesystem;

namespace {

using mvp::test::put;
using mvp::test::slurp;
using mvp::test::TempDir;

// Every entry of the directory, as file names.
std::vector<std::string> entries(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string message_of_write(const fs::path& target, const std::string& bytes) {
  try {
    mvp::io::write_file(target, bytes);
  } catch (const mvp::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("write_file creates the file with the exact bytes and leaves no temporary") {
  TempDir dir("atomic");
  const fs::path target = dir.path() / "out.bin";
  std::string bytes = "abc";
  bytes += '\0';
  bytes += "\xff\n";
  for (int i = 0; i < 100000; ++i) bytes += static_cast<char>(i * 7);
  mvp::io::write_file(target, bytes);
  CHECK(slurp(target) == bytes);
  CHECK(entries(dir.path()) == std::vector<std::string>{"out.bin"});

  SUBCASE("the mode follows the umask like std::ofstream") {
    const mode_t mask = ::umask(0);
    ::umask(mask);
    struct stat st {};
    REQUIRE(::stat(target.c_str(), &st) == 0);
    CHECK((st.st_mode & 0777) == (0666 & ~mask));
  }
  SUBCASE("overwriting replaces the content") {
    mvp::io::write_file(target, "new");
    CHECK(slurp(target) == "new");
    CHECK(entries(dir.path()) == std::vector<std::string>{"out.bin"});
  }
  SUBCASE("an empty file") {
    mvp::io::write_file(target, "");
    CHECK(slurp(target).empty());
  }
}

TEST_CASE("write_file failures throw mvp::Error naming the path and leave nothing behind") {
  TempDir dir("atomic_fail");
  SUBCASE("directory does not exist") {
    const fs::path target = dir.path() / "missing" / "out.bin";
    const std::string msg = message_of_write(target, "x");
    CHECK(msg.find(target.string()) != std::string::npos);
    CHECK(msg.find("No such file or directory") != std::string::npos);
    CHECK(!fs::exists(dir.path() / "missing"));
  }
  SUBCASE("parent is a regular file") {
    put(dir.path() / "file", "keep");
    const fs::path target = dir.path() / "file" / "out.bin";
    CHECK(message_of_write(target, "x").find(target.string()) != std::string::npos);
    CHECK(slurp(dir.path() / "file") == "keep");
    CHECK(entries(dir.path()) == std::vector<std::string>{"file"});
  }
  SUBCASE("target is a directory: the rename fails and the temporary is removed") {
    fs::create_directory(dir.path() / "sub");
    const fs::path target = dir.path() / "sub";
    const std::string msg = message_of_write(target, "x");
    CHECK(msg.find(target.string()) != std::string::npos);
    CHECK(msg.find("rename") != std::string::npos);
    CHECK(entries(dir.path()) == std::vector<std::string>{"sub"});
    CHECK(fs::is_empty(dir.path() / "sub"));
  }
  SUBCASE("read-only directory") {
    fs::permissions(dir.path(), fs::perms::owner_read | fs::perms::owner_exec);
    if (::geteuid() == 0) {
      // root ignores directory permissions; the other subcases cover the failure path.
      MESSAGE("running as root: read-only directory check not applicable");
      CHECK_NOTHROW(mvp::io::write_file(dir.path() / "out.bin", "x"));
    } else {
      const fs::path target = dir.path() / "out.bin";
      const std::string msg = message_of_write(target, "x");
      CHECK(msg.find(target.string()) != std::string::npos);
      CHECK(msg.find("Permission denied") != std::string::npos);
      fs::permissions(dir.path(), fs::perms::owner_all, fs::perm_options::add);
      CHECK(entries(dir.path()).empty());
    }
  }
  SUBCASE("not a file path") {
    CHECK_THROWS_AS(mvp::io::AtomicFile(fs::path("")), mvp::Error);
    CHECK_THROWS_AS(mvp::io::AtomicFile(dir.path() / ""), mvp::Error);
  }
}

TEST_CASE("AtomicFile destroyed without commit keeps the old target and removes the temporary") {
  TempDir dir("atomic_discard");
  const fs::path target = dir.path() / "out.txt";
  put(target, "old");
  try {
    mvp::io::AtomicFile f(target);
    f.write("partial new content");
    CHECK(fs::exists(f.temp_path()));
    CHECK(f.temp_path().parent_path() == target.parent_path());
    CHECK(entries(dir.path()).size() == 2);
    CHECK(slurp(target) == "old");  // not visible before commit
    throw std::runtime_error("simulated failure while producing the output");
  } catch (const std::runtime_error&) {
  }
  CHECK(slurp(target) == "old");
  CHECK(entries(dir.path()) == std::vector<std::string>{"out.txt"});
}

TEST_CASE("AtomicFile: finish/publish steps, misuse errors, two writers to one target") {
  TempDir dir("atomic_steps");
  const fs::path target = dir.path() / "t";
  mvp::io::AtomicFile a(target), b(target);
  CHECK(a.temp_path() != b.temp_path());
  a.write("from a");
  b.write("from b");
  CHECK_THROWS_AS(a.publish(), mvp::Error);  // publish before finish
  a.commit();
  CHECK(slurp(target) == "from a");
  CHECK(a.published());
  CHECK_THROWS_AS(a.write("more"), mvp::Error);  // closed
  b.commit();                                    // last writer wins, never a mix
  CHECK(slurp(target) == "from b");
  CHECK(entries(dir.path()) == std::vector<std::string>{"t"});
}

TEST_CASE("WriteMode::direct writes in place and removes the partial file on failure") {
  TempDir dir("atomic_direct");
  const fs::path target = dir.path() / "d.txt";
  mvp::io::write_file(target, "direct", mvp::io::WriteMode::direct);
  CHECK(slurp(target) == "direct");
  {
    mvp::io::AtomicFile f(target, mvp::io::WriteMode::direct);
    f.write("half");
    CHECK(f.temp_path() == target);
  }  // destroyed without commit
  CHECK(!fs::exists(target));
  CHECK(entries(dir.path()).empty());
  // A failed open never removes anything.
  fs::create_directory(dir.path() / "sub");
  CHECK_THROWS_AS(mvp::io::AtomicFile(dir.path() / "sub", mvp::io::WriteMode::direct), mvp::Error);
  CHECK(fs::is_directory(dir.path() / "sub"));
}

TEST_CASE("WriteMode::direct into a pipe: no fsync error, nothing removed on failure") {
  int fds[2];
  REQUIRE(::pipe(fds) == 0);
  // Opening /proc/self/fd/N reopens the pipe's write end (as a shell does for /dev/stdout).
  const fs::path p = "/proc/self/fd/" + std::to_string(fds[1]);
  mvp::io::write_file(p, "hello", mvp::io::WriteMode::direct);
  {
    mvp::io::AtomicFile f(p, mvp::io::WriteMode::direct);
    CHECK(f.temp_path().empty());  // nothing a failure would unlink
    f.write("!");
  }  // destroyed without commit
  char buf[8] = {};
  CHECK(::read(fds[0], buf, sizeof buf) == 6);
  CHECK(std::string(buf, 6) == "hello!");
  ::close(fds[0]);
  ::close(fds[1]);
}

TEST_CASE("OutputTransaction: all files appear together or not at all") {
  TempDir dir("transaction");
  const fs::path a = dir.path() / "a.npy", b = dir.path() / "b.npy", c = dir.path() / "c.txt";

  SUBCASE("commit publishes every staged file") {
    mvp::io::OutputTransaction tx;
    tx.write_file(a, "A");
    mvp::io::AtomicFile& fb = tx.stage(b);
    fb.write("B");
    tx.write_file(c, "C");
    CHECK(tx.size() == 3);
    CHECK(!fs::exists(a));  // nothing visible before commit
    tx.commit();
    CHECK(slurp(a) == "A");
    CHECK(slurp(b) == "B");
    CHECK(slurp(c) == "C");
    CHECK(entries(dir.path()) == std::vector<std::string>{"a.npy", "b.npy", "c.txt"});
  }
  SUBCASE("a failure before commit leaves the previous result set untouched") {
    put(a, "old A");
    put(b, "old B");
    try {
      mvp::io::OutputTransaction tx;
      tx.write_file(a, "new A");
      tx.write_file(b, "new B");
      throw std::runtime_error("failure while computing c");
    } catch (const std::runtime_error&) {
    }
    CHECK(slurp(a) == "old A");
    CHECK(slurp(b) == "old B");
    CHECK(entries(dir.path()) == std::vector<std::string>{"a.npy", "b.npy"});
  }
  SUBCASE("a rename failing part-way removes the files already published by this commit") {
    fs::create_directory(c);  // renaming a file over a directory fails
    mvp::io::OutputTransaction tx;
    tx.write_file(a, "A");
    tx.write_file(b, "B");
    tx.write_file(c, "C");
    try {
      tx.commit();
      FAIL("commit should have thrown");
    } catch (const mvp::Error& e) {
      CHECK(std::string(e.what()).find(c.string()) != std::string::npos);
    }
    CHECK(entries(dir.path()) == std::vector<std::string>{"c.txt"});
    CHECK(fs::is_directory(c));
  }
  SUBCASE("a target staged twice is an error") {
    mvp::io::OutputTransaction tx;
    tx.write_file(a, "A");
    CHECK_THROWS_AS(tx.stage(dir.path() / "." / "a.npy"), mvp::Error);
  }
  SUBCASE("explicit rollback") {
    mvp::io::OutputTransaction tx;
    tx.write_file(a, "A");
    tx.rollback();
    CHECK(tx.size() == 0);
    tx.commit();
    CHECK(entries(dir.path()).empty());
  }
}

TEST_CASE("WriteMode::atomic_unsynced: still a temporary renamed over the target") {
  TempDir dir("atomic_unsynced");
  const fs::path target = dir.path() / "out.txt";
  put(target, "old");
  {
    mvp::io::AtomicFile f(target, mvp::io::WriteMode::atomic_unsynced);
    f.write("new content");
    CHECK(f.temp_path() != target);
    CHECK(slurp(target) == "old");
    f.finish();
    CHECK(slurp(target) == "old");  // finished, not yet published
    f.publish();
  }
  CHECK(slurp(target) == "new content");
  CHECK(entries(dir.path()) == std::vector<std::string>{"out.txt"});
  {
    mvp::io::AtomicFile f(target, mvp::io::WriteMode::atomic_unsynced);
    f.write("abandoned");
  }
  CHECK(slurp(target) == "new content");
  CHECK(entries(dir.path()) == std::vector<std::string>{"out.txt"});
  // A transaction in this mode publishes its set together, and refuses direct mode.
  {
    mvp::io::OutputTransaction tx(mvp::io::WriteMode::atomic_unsynced);
    tx.write_file(dir.path() / "a", "A");
    tx.write_file(dir.path() / "b", "B");
    CHECK(entries(dir.path()).size() == 3);  // out.txt and two temporaries
    tx.commit();
  }
  CHECK(entries(dir.path()) == std::vector<std::string>{"a", "b", "out.txt"});
  CHECK_THROWS_AS(mvp::io::OutputTransaction(mvp::io::WriteMode::direct), mvp::Error);
}
