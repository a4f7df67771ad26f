#pragma once
// OutputSet: a directory of output files that is published atomically as a whole. A reader of
// the directory sees the complete previous set or the complete new one, never a mix, never
// part of one, even if the writer is killed (SIGKILL, power loss) at any instant; stale files
// of the previous set never survive beside the new one; two writers of the same directory
// exclude each other. `mvp generate` and `mvp demo` write through it; so can a dataset runner
// (one set per frame).
//
// Usage:
//   io::OutputSet set("out/frame_0001");        // locks, stages in a hidden sibling directory
//   io::write_npy(set.stage("points.npy"), shape, data);
//   set.write_file("summary.json", text);
//   set.commit();                                // publishes all of it at once
// Without commit() (an exception, an early return) the destructor removes everything it
// staged and releases the lock: the published directory is untouched.
//
// The contract, for a set published at DIR = PARENT/NAME:
//   * Staging. Files are written into PARENT/.NAME.staging-<16 hex> (same file system, so the
//     publication is a rename). stage() and files() hand out AtomicFiles there; anything else a
//     caller writes into staging_dir() is part of the set too (subdirectories included).
//   * Commit. Every staged file is fsynced; a manifest, DIR/.mvp-output-set, is written last
//     into the staging directory: "mvp-output-set 1" then one line "<bytes> <relative path>"
//     per file of the set, sorted by path, so that a reader can verify a set without trusting
//     timestamps. The staging directory is synced, then swapped with DIR by
//     renameat2(RENAME_EXCHANGE) (one atomic step; a new DIR is renamed in with
//     RENAME_NOREPLACE); the parent is synced; the old set, now under the staging name, is
//     removed.
//   * Without RENAME_EXCHANGE (a file system or kernel that lacks it: EINVAL, ENOSYS,
//     ENOTSUP; or use_exchange = false) the old set is renamed aside to
//     PARENT/.NAME.old-<16 hex> and the new one renamed in. A crash between those two renames
//     leaves no DIR and the complete old set aside: the next OutputSet for DIR (which any
//     reader may construct and drop to recover) renames it back before doing anything else.
//   * Replacing. DIR may be missing, empty, or an earlier output set (it holds the manifest,
//     or one of options.legacy_markers). Anything else (a non-empty directory of other files,
//     a regular file) is refused before any work, with an error naming DIR: an output set
//     never deletes files it did not write. An output set is replaced whole: files added to
//     it by hand are removed with it.
//   * Lock. The constructor takes an exclusive flock(2) on PARENT/.NAME.lock and holds it until
//     commit() or destruction. A second writer of DIR waits up to options.lock_wait, then
//     throws "DIR: another process is writing this output set". The lock file is removed by
//     its holder before unlocking (an acquirer that finds its file unlinked retries), so no lock
//     file outlives a normal run; after a crash the file stays but holds no lock (the kernel
//     drops flocks with the process), and the next writer takes and removes it.
//   * Stale state. Under the lock, the constructor removes leftover .NAME.staging-* and
//     .NAME.old-* directories of crashed writers (after the recovery above).
//   * Paths. DIR is made absolute and normal; a DIR that is a symbolic link publishes at its
//     target (the link stays). Missing parents are created, and removed again (when still
//     empty) if the set is not committed. Outside DIR, an OutputSet only ever creates the lock
//     file, the staging directory and those parents, and removes them when it is done.
//
// POSIX with Linux's renameat2 (glibc >= 2.28) where available. Errors are mvp::Error naming
// the path and the system error. Not thread-safe: one thread stages files (the AtomicFiles it
// hands out may then be written from other threads, one per file). Allocates; output code.
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <random>
#include <string>
#include <string_view>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include "mvp/core/error.hpp"
#include "mvp/io/atomic_file.hpp"
#include "mvp/io/file_name.hpp"

namespace mvp::io {

// The manifest's file name inside every output set.
inline constexpr std::string_view output_set_manifest = ".mvp-output-set";

// Where commit() is (for tests that kill the writer there).
enum class OutputSetStep {
  staged,       // every file complete and synced in the staging directory, nothing published
  moved_aside,  // fallback only: the old set renamed aside, the new one not yet in place
  published,    // the new set at DIR; the old one not yet removed
};

struct OutputSetOptions {
  // Files that, besides the manifest, mark an existing directory as an earlier output set
  // that may be replaced (sets written before the manifest existed, e.g. "summary.json").
  std::vector<std::string> legacy_markers;
  // How long to wait for another writer of the same DIR before failing (0: fail at once).
  std::chrono::milliseconds lock_wait{0};
  // false: always publish with the two-rename fallback (tests; exotic file systems).
  bool use_exchange = true;
  // Called at each step of commit(); tests kill the process here. Empty: not called.
  std::function<void(OutputSetStep)> on_step;
};

namespace detail {

inline std::string hex_nonce() {
  static constexpr char hex[] = "0123456789abcdef";
  std::random_device rd;
  std::uint64_t nonce = (std::uint64_t{rd()} << 32) ^ rd();
  std::string s(16, '0');
  for (int i = 15; i >= 0; --i, nonce >>= 4) s[static_cast<std::size_t>(i)] = hex[nonce & 15];
  return s;
}

[[noreturn]] inline void fail_path(const std::filesystem::path& p, std::string_view what, int err) {
  mvp::detail::fail(p.string(), ": ", what, ": ", errno_text(err));
}

// rename(2) variants: 0 on success, else the errno. EINVAL/ENOSYS/ENOTSUP mean "flag not
// supported here".
inline int rename_exchange(const std::filesystem::path& a, const std::filesystem::path& b) {
#ifdef RENAME_EXCHANGE
  if (::renameat2(AT_FDCWD, a.c_str(), AT_FDCWD, b.c_str(), RENAME_EXCHANGE) == 0) return 0;
  return errno;
#else
  (void)a;
  (void)b;
  return ENOSYS;
#endif
}
inline int rename_noreplace(const std::filesystem::path& a, const std::filesystem::path& b) {
#ifdef RENAME_NOREPLACE
  if (::renameat2(AT_FDCWD, a.c_str(), AT_FDCWD, b.c_str(), RENAME_NOREPLACE) == 0) return 0;
  if (errno != EINVAL && errno != ENOSYS && errno != ENOTSUP) return errno;
#endif
  // No RENAME_NOREPLACE: a plain rename, which replaces only an empty directory.
  return ::rename(a.c_str(), b.c_str()) == 0 ? 0 : errno;
}
inline bool unsupported(int err) {
  return err == EINVAL || err == ENOSYS || err == ENOTSUP;
}

}  // namespace detail

class OutputSet {
 public:
  explicit OutputSet(const std::filesystem::path& dir, OutputSetOptions options = {})
      : options_(std::move(options)) {
    namespace fs = std::filesystem;
    if (dir.empty()) mvp::detail::fail("output set: empty directory path");
    fs::path abs = fs::absolute(dir).lexically_normal();
    if (!abs.has_filename()) abs = abs.parent_path();  // "out/" -> "out"
    std::error_code ec;
    if (fs::is_symlink(abs, ec)) {
      abs = fs::canonical(abs, ec);
      if (ec) detail::fail_path(dir, "cannot resolve the symbolic link", ec.value());
    }
    if (!abs.has_parent_path() || abs == abs.root_path() || abs.filename() == "..")
      mvp::detail::fail(dir.string(), ": cannot publish an output set at the root");
    dir_ = abs;
    parent_ = abs.parent_path();
    name_ = abs.filename().string();
    try {
      create_parents();
      lock();
      recover_and_clean();
      check_replaceable();
      for (int attempt = 0;; ++attempt) {
        staging_ = parent_ / ("." + name_ + ".staging-" + detail::hex_nonce());
        if (::mkdir(staging_.c_str(), 0777) == 0) break;
        const int err = errno;
        if (err != EEXIST || attempt >= 100) {
          const fs::path failed = std::exchange(staging_, {});
          detail::fail_path(failed, "cannot create the staging directory", err);
        }
      }
    } catch (...) {
      rollback();
      throw;
    }
  }

  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;
  ~OutputSet() { rollback(); }

  // Where the set is published, absolute.
  const std::filesystem::path& dir() const { return dir_; }
  // Where its files are written until commit() (empty once committed or rolled back).
  const std::filesystem::path& staging_dir() const { return staging_; }
  bool committed() const { return committed_; }

  // A file of the set; `name` must be a portable name (file_name.hpp) other than the manifest.
  // The reference stays valid until commit() or rollback().
  AtomicFile& stage(std::string_view name) {
    if (!is_portable_name(name) || name == output_set_manifest)
      mvp::detail::fail(dir_.string(), ": output file name ", portable_name_problem(name),
                        name == output_set_manifest ? " (reserved for the manifest)" : "");
    return files().stage(staging_ / std::string(name));
  }
  void write_file(std::string_view name, std::string_view bytes) {
    AtomicFile& f = stage(name);
    f.write(bytes);
    f.finish();
  }
  // The transaction of staged files, for code that stages by path inside staging_dir().
  OutputTransaction& files() {
    if (staging_.empty()) mvp::detail::fail(dir_.string(), ": output set already closed");
    return files_;
  }

  // Publishes the set (see the contract above). On an error before publication the set is
  // rolled back and DIR is untouched; once published, the removal of the old set is best
  // effort (leftovers are removed by the next writer).
  void commit() {
    namespace fs = std::filesystem;
    if (staging_.empty()) mvp::detail::fail(dir_.string(), ": output set already closed");
    try {
      files_.commit();
      write_manifest();
      detail::sync_directory(staging_);
      step(OutputSetStep::staged);
      fs::path old;  // where the previous set ends up, to be removed
      std::error_code ec;
      if (!fs::exists(fs::symlink_status(dir_, ec))) {
        if (const int err = detail::rename_noreplace(staging_, dir_); err != 0)
          detail::fail_path(dir_, "cannot publish the output set", err);
      } else {
        check_replaceable();
        int err = options_.use_exchange ? detail::rename_exchange(staging_, dir_) : ENOSYS;
        if (err == 0) {
          old = staging_;
        } else if (detail::unsupported(err)) {
          old = parent_ / ("." + name_ + ".old-" + detail::hex_nonce());
          if (::rename(dir_.c_str(), old.c_str()) != 0)
            detail::fail_path(dir_, "cannot move the previous output set aside", errno);
          step(OutputSetStep::moved_aside);
          if (::rename(staging_.c_str(), dir_.c_str()) != 0) {
            err = errno;
            (void)::rename(old.c_str(), dir_.c_str());  // put the old set back
            detail::fail_path(dir_, "cannot publish the output set", err);
          }
        } else {
          detail::fail_path(dir_, "cannot publish the output set", err);
        }
      }
      committed_ = true;
      staging_.clear();
      created_.clear();  // the parents now hold the set
      detail::sync_directory(parent_);
      step(OutputSetStep::published);
      if (!old.empty()) fs::remove_all(old, ec);
    } catch (...) {
      rollback();
      throw;
    }
    unlock();
  }

  // Removes everything staged, releases the lock, removes parents this set created; never
  // throws. Called by the destructor; a no-op after commit().
  void rollback() noexcept {
    files_.rollback();
    std::error_code ec;
    if (!staging_.empty()) std::filesystem::remove_all(staging_, ec);
    staging_.clear();
    unlock();
    for (auto it = created_.rbegin(); it != created_.rend(); ++it) (void)::rmdir(it->c_str());
    created_.clear();
  }

  // True if `dir` holds an output set's manifest.
  static bool is_output_set(const std::filesystem::path& dir) {
    std::error_code ec;
    return std::filesystem::is_regular_file(dir / std::string(output_set_manifest), ec);
  }

 private:
  void step(OutputSetStep s) const {
    if (options_.on_step) options_.on_step(s);
  }

  void create_parents() {
    namespace fs = std::filesystem;
    std::vector<fs::path> missing;
    std::error_code ec;
    for (fs::path p = parent_; !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
      missing.push_back(p);
      if (p == p.root_path()) break;
    }
    for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
      if (::mkdir(it->c_str(), 0777) == 0) {
        created_.push_back(*it);
      } else if (errno != EEXIST) {
        detail::fail_path(*it, "cannot create the output directory's parent", errno);
      }
    }
    if (!fs::is_directory(parent_, ec))
      mvp::detail::fail(parent_.string(), ": is not a directory (the output directory's parent)");
  }

  void lock() {
    const std::filesystem::path path = parent_ / ("." + name_ + ".lock");
    const auto deadline = std::chrono::steady_clock::now() + options_.lock_wait;
    for (;;) {
      const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0666);
      if (fd < 0) detail::fail_path(path, "cannot create the output set's lock file", errno);
      if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {
        // The previous holder may have unlinked the file between our open and our flock:
        // then we hold a lock on a file nobody else can find, and must retry.
        struct stat held {
        }, named{};
        if (::fstat(fd, &held) == 0 && ::stat(path.c_str(), &named) == 0 &&
            held.st_ino == named.st_ino && held.st_dev == named.st_dev) {
          lock_fd_ = fd;
          lock_path_ = path;
          return;
        }
        (void)::close(fd);
        continue;
      }
      const int err = errno;
      (void)::close(fd);
      if (err != EWOULDBLOCK && err != EINTR)
        detail::fail_path(path, "cannot lock the output set", err);
      if (std::chrono::steady_clock::now() >= deadline)
        mvp::detail::fail(dir_.string(), ": another process is writing this output set (lock '",
                          path.string(), "' is held)");
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

  void unlock() noexcept {
    if (lock_fd_ < 0) return;
    (void)::unlink(lock_path_.c_str());  // while still holding it: see lock()
    (void)::close(std::exchange(lock_fd_, -1));
    lock_path_.clear();
  }

  // Under the lock: an interrupted fallback publication is undone, leftovers are removed.
  void recover_and_clean() {
    namespace fs = std::filesystem;
    const std::string staging_prefix = "." + name_ + ".staging-";
    const std::string old_prefix = "." + name_ + ".old-";
    std::vector<fs::path> stale, old_sets;
    std::error_code ec;
    // Exactly PREFIX + 16 hex digits: the staging directory of a set named "out.staging-x"
    // is not ours to remove.
    const auto ours = [](const std::string& n, const std::string& prefix) {
      return n.size() == prefix.size() + 16 && n.rfind(prefix, 0) == 0 &&
             n.find_first_not_of("0123456789abcdef", prefix.size()) == std::string::npos;
    };
    for (fs::directory_iterator it(parent_, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string n = it->path().filename().string();
      if (ours(n, staging_prefix)) stale.push_back(it->path());
      if (ours(n, old_prefix)) old_sets.push_back(it->path());
    }
    if (!fs::exists(fs::symlink_status(dir_, ec))) {
      for (const fs::path& o : old_sets)
        if (is_output_set(o) && ::rename(o.c_str(), dir_.c_str()) == 0) break;
    }
    for (const auto& list : {stale, old_sets})
      for (const fs::path& p : list) fs::remove_all(p, ec);
  }

  void check_replaceable() const {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::file_status st = fs::symlink_status(dir_, ec);
    if (!fs::exists(st)) return;
    if (!fs::is_directory(st)) mvp::detail::fail(dir_.string(), ": exists and is not a directory");
    if (fs::is_empty(dir_, ec) || is_output_set(dir_)) return;
    for (const std::string& marker : options_.legacy_markers)
      if (fs::is_regular_file(dir_ / marker, ec)) return;
    mvp::detail::fail(dir_.string(),
                      ": is a non-empty directory that is not an mvp output set (no ",
                      output_set_manifest, "); refusing to replace it");
  }

  void write_manifest() {
    namespace fs = std::filesystem;
    std::vector<std::pair<std::string, std::uintmax_t>> entries;
    for (const auto& e : fs::recursive_directory_iterator(staging_)) {
      if (!e.is_regular_file()) continue;
      entries.emplace_back(fs::relative(e.path(), staging_).generic_string(), e.file_size());
    }
    std::sort(entries.begin(), entries.end());
    std::string text = "mvp-output-set 1\n";
    for (const auto& [path, bytes] : entries) text += std::to_string(bytes) + " " + path + "\n";
    io::write_file(staging_ / std::string(output_set_manifest), text);
  }

  OutputSetOptions options_;
  std::filesystem::path dir_, parent_, staging_, lock_path_;
  std::string name_;
  std::vector<std::filesystem::path> created_;  // parents this set created, outermost first
  OutputTransaction files_;
  int lock_fd_ = -1;
  bool committed_ = false;
};

}  // namespace mvp::io
