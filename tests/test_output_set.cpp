// io::OutputSet: the set is published as a whole. Fresh and replacing publication (exchange
// and two-rename fallback), refusal of foreign directories, stale files gone, rollback leaves
// nothing, the lock, SIGKILL at every step of commit() (forked children), crash recovery, and
// concurrent writers.
#include "mvp/io/output_set.hpp"

#include <doctest/doctest.h>
#include <signal.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "support/files.hpp"
#include "support/processes.hpp"

namespace fs = std::filesystem;
using mvp::io::OutputSet;
using mvp::io::OutputSetOptions;
using mvp::io::OutputSetStep;
using mvp::test::files_in;
using mvp::test::TempDir;

namespace {

// The regular files of a set and their contents, manifest excluded.
std::map<std::string, std::string> contents(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename() != ".mvp-output-set")
      files[e.path().filename().string()] = mvp::test::slurp(e.path());
  return files;
}

// A set of `n` files whose contents all carry `tag` (so that a mix of two sets shows).
std::map<std::string, std::string> make_set(const std::string& tag, int n) {
  std::map<std::string, std::string> files;
  for (int i = 0; i < n; ++i)
    files[mvp::detail::concat("f", i, ".bin")] =
        mvp::detail::concat(tag, ":", std::string(std::size_t(1000 + 37 * i), char('a' + i)));
  return files;
}

void write_set(const fs::path& dir, const std::map<std::string, std::string>& files,
               OutputSetOptions options = {}) {
  OutputSet set(dir, std::move(options));
  for (const auto& [name, bytes] : files) set.write_file(name, bytes);
  set.commit();
}

// The manifest lists exactly the files of the set with their sizes.
void check_manifest(const fs::path& dir) {
  std::string want = "mvp-output-set 1\n";
  for (const auto& [name, bytes] : contents(dir))
    want += std::to_string(bytes.size()) + " " + name + "\n";
  CHECK(mvp::test::slurp(dir / ".mvp-output-set") == want);
}

}  // namespace

TEST_CASE("OutputSet publishes a fresh set, replaces an old one whole, and leaves nothing beside") {
  const TempDir tmp("oset_basic");
  const fs::path out = tmp / "out";
  for (const bool exchange : {true, false}) {
    CAPTURE(exchange);
    fs::remove_all(out);
    OutputSetOptions o;
    o.use_exchange = exchange;
    write_set(out, make_set("A", 5), o);
    CHECK(contents(out) == make_set("A", 5));
    check_manifest(out);
    CHECK(files_in(tmp.path()) == std::vector<std::string>{"out"});  // no lock, no staging left
    // A smaller set replaces it whole: the files of the old set that the new one lacks go.
    write_set(out, make_set("B", 2), o);
    CHECK(contents(out) == make_set("B", 2));
    check_manifest(out);
    CHECK(files_in(tmp.path()) == std::vector<std::string>{"out"});
  }
  // "out/" and a relative path name the same set.
  write_set(tmp / "out/", make_set("C", 1));
  CHECK(contents(out) == make_set("C", 1));
}

TEST_CASE("OutputSet without commit leaves the old set, and no new directory or parent") {
  const TempDir tmp("oset_rollback");
  {
    OutputSet set(tmp / "a" / "b" / "out");
    set.write_file("x.bin", "x");
    CHECK_FALSE(fs::is_empty(set.staging_dir()));
    CHECK_FALSE(fs::exists(tmp / "a" / "b" / "out"));
  }
  CHECK(files_in(tmp.path()).empty());  // the parents it created are gone too
  write_set(tmp / "out", make_set("A", 3));
  {
    OutputSet set(tmp / "out");
    set.write_file("f0.bin", "new");
    CHECK(mvp::test::slurp(tmp / "out" / "f0.bin") == make_set("A", 3)["f0.bin"]);
  }
  CHECK(contents(tmp / "out") == make_set("A", 3));
  CHECK(files_in(tmp.path()) == std::vector<std::string>{"out"});
}

TEST_CASE("OutputSet refuses what it did not write, and names it") {
  const TempDir tmp("oset_refuse");
  const fs::path out = tmp / "out";
  fs::create_directories(out);
  mvp::test::put(out / "notes.txt", "mine");
  CHECK_THROWS_WITH_AS(OutputSet{out},
                       doctest::Contains("out: is a non-empty directory that is not an mvp output "
                                         "set (no .mvp-output-set); refusing to replace it"),
                       mvp::Error);
  CHECK(files_in(out) == std::vector<std::string>{"notes.txt"});
  CHECK(files_in(tmp.path()) == std::vector<std::string>{"out"});
  // A legacy marker makes it an earlier set.
  OutputSetOptions legacy;
  legacy.legacy_markers = {"notes.txt"};
  write_set(out, make_set("A", 1), legacy);
  CHECK(contents(out) == make_set("A", 1));
  // An empty directory is fine; a regular file is not.
  fs::remove_all(out);
  fs::create_directories(out);
  write_set(out, make_set("B", 1));
  mvp::test::put(tmp / "file", "x");
  CHECK_THROWS_WITH_AS(OutputSet{tmp / "file"},
                       doctest::Contains("file: exists and is not a directory"), mvp::Error);
  // Names that are not portable, and the manifest's name.
  OutputSet set(tmp / "s");
  for (const char* bad : {"../x", "a/b", "", ".", "..", ".mvp-output-set"})
    CHECK_THROWS_AS(set.stage(bad), mvp::Error);
}

TEST_CASE("OutputSet follows a symbolic link to its target") {
  const TempDir tmp("oset_link");
  write_set(tmp / "real", make_set("A", 2));
  fs::create_directory_symlink(tmp / "real", tmp / "link");
  write_set(tmp / "link", make_set("B", 1));
  CHECK(fs::is_symlink(tmp / "link"));
  CHECK(contents(tmp / "real") == make_set("B", 1));
}

TEST_CASE("OutputSet lock: a second writer fails at once or waits, and no lock file remains") {
  const TempDir tmp("oset_lock");
  const fs::path out = tmp / "out";
  {
    OutputSet first(out);
    CHECK(fs::exists(tmp / ".out.lock"));
    CHECK_THROWS_WITH_AS(OutputSet{out},
                         doctest::Contains("out: another process is writing this output set"),
                         mvp::Error);
    // Another set in the same parent is independent.
    write_set(tmp / "other", make_set("O", 1));
    first.write_file("a.bin", "1");
    first.commit();
  }
  CHECK(files_in(tmp.path()) == std::vector<std::string>{"other", "out"});
  // With lock_wait, the second writer waits for the first to finish.
  OutputSetOptions patient;
  patient.lock_wait = std::chrono::milliseconds(5000);
  auto first = std::make_unique<OutputSet>(out);
  first->write_file("a.bin", "first");
  std::thread releaser([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    first->commit();
  });
  OutputSet second(out, patient);  // blocks until the commit above
  releaser.join();
  CHECK(mvp::test::slurp(out / "a.bin") == "first");
  second.write_file("a.bin", "second");
  second.commit();
  CHECK(mvp::test::slurp(out / "a.bin") == "second");
  first.reset();
  CHECK(files_in(tmp.path()) == std::vector<std::string>{"other", "out"});
}

TEST_CASE("SIGKILL at any step of commit leaves the complete old set or the complete new one") {
  const TempDir tmp("oset_kill");
  const fs::path out = tmp / "out";
  const auto old_set = make_set("OLD", 6), new_set = make_set("NEW", 4);
  struct Case {
    bool exchange;
    OutputSetStep step;
    bool fresh;     // no old set
    bool want_new;  // what DIR must hold right after the kill
  };
  const Case cases[] = {
      {true, OutputSetStep::staged, false, false},
      {true, OutputSetStep::published, false, true},
      {false, OutputSetStep::staged, false, false},
      {false, OutputSetStep::moved_aside, false, false},  // restored by the next OutputSet
      {false, OutputSetStep::published, false, true},
      {true, OutputSetStep::staged, true, false},
      {true, OutputSetStep::published, true, true},
  };
  for (const Case& c : cases) {
    CAPTURE(c.exchange);
    CAPTURE(static_cast<int>(c.step));
    CAPTURE(c.fresh);
    fs::remove_all(out);
    for (const auto& e : files_in(tmp.path())) fs::remove_all(tmp / e);
    if (!c.fresh) write_set(out, old_set);
    const auto r = mvp::test::fork_and_run([&] {
      OutputSetOptions o;
      o.use_exchange = c.exchange;
      o.on_step = [&](OutputSetStep s) {
        if (s == c.step) ::raise(SIGKILL);
      };
      write_set(out, new_set, o);
    });
    REQUIRE(r.signal == SIGKILL);
    if (c.step == OutputSetStep::moved_aside) {
      CHECK_FALSE(fs::exists(out));  // the one window of the fallback
      { OutputSet recover(out); }    // any next OutputSet puts the old set back first
    }
    if (c.fresh && !c.want_new) {
      CHECK_FALSE(fs::exists(out));
    } else {
      CHECK(contents(out) == (c.want_new ? new_set : old_set));
      check_manifest(out);
    }
    // The next writer cleans up the crashed one's staging and lock, and succeeds.
    write_set(out, make_set("NEXT", 1));
    CHECK(contents(out) == make_set("NEXT", 1));
    CHECK(files_in(tmp.path()) == std::vector<std::string>{"out"});
  }
}

TEST_CASE(
    "concurrent writers of one set: every one succeeds in turn, the result is one whole set") {
  const TempDir tmp("oset_concurrent");
  const fs::path out = tmp / "nested" / "out";  // the parents are created in a race too
  constexpr int writers = 6;
  std::vector<pid_t> pids;
  for (int w = 0; w < writers; ++w) {
    const pid_t pid = ::fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      int code = 0;
      try {
        OutputSetOptions o;
        o.lock_wait = std::chrono::milliseconds(60000);
        for (int round = 0; round < 5; ++round)
          write_set(out, make_set(mvp::detail::concat("W", w, "R", round), 2 + w), o);
      } catch (...) {
        code = 1;
      }
      ::_exit(code);
    }
    pids.push_back(pid);
  }
  for (const pid_t pid : pids) {
    int status = 0;
    REQUIRE(::waitpid(pid, &status, 0) == pid);
    CHECK(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 0);
  }
  // The last published set, whole: all its files carry one tag, and it has its writer's count.
  const auto files = contents(out);
  REQUIRE(!files.empty());
  const std::string tag = files.begin()->second.substr(0, files.begin()->second.find(':'));
  const int w = std::stoi(tag.substr(1, tag.find('R') - 1));
  CHECK(files == make_set(tag, 2 + w));
  check_manifest(out);
  CHECK(files_in(tmp / "nested") == std::vector<std::string>{"out"});
}

TEST_CASE("OutputSet cleans only its own leftovers") {
  const TempDir tmp("oset_own");
  // A set whose name looks like another set's staging directory, and a crashed writer's
  // staging directory of "out".
  write_set(tmp / ".out.staging-notmine", make_set("X", 1));
  fs::create_directories(tmp / ".out.staging-0123456789abcdef");
  write_set(tmp / "out", make_set("A", 1));
  CHECK(files_in(tmp.path()) == std::vector<std::string>{".out.staging-notmine", "out"});
  CHECK(contents(tmp / ".out.staging-notmine") == make_set("X", 1));
}
