#pragma once
// Atomic file output. AtomicFile writes to a uniquely named temporary in the target's directory
// (same file system, so the final rename is atomic), then flushes and fsyncs it and renames it
// over the target: a reader sees either the old file or the complete new one, never a torn
// one, even after a crash. On any failure, and when destroyed without commit(), the temporary is
// removed and the target is untouched. OutputTransaction does the same for a set of files, so
// that an output directory never holds part of a result set (for example virtual_points.npy
// without the matching real_points.npy).
//
// POSIX only (open/fsync/rename). Errors throw mvp::Error naming the path and the system error.
// Files are created with mode 0666 masked by the process umask, like std::ofstream. Every call
// may allocate (paths, messages); this is output code, not the per-sweep hot path.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <random>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>

#include "mvp/core/error.hpp"

namespace mvp::io {

// atomic: temporary + fsync + rename (the default everywhere). direct: write the target in
// place (for pipes, /dev/stdout or file systems without rename); a failure still removes the
// partial target. atomic_unsynced: temporary + rename without the fsyncs, so readers and a
// killed process still see the old file or the complete new one, but after a power loss the
// new file may be empty until the caller has synced the file system (syncfs); for callers that
// sync many files at once and only then record them as done (the dataset runner's batches:
// an fsync per file costs ~11 ms here, more than the file's whole computation).
enum class WriteMode { atomic, direct, atomic_unsynced };

namespace detail {

inline std::string errno_text(int err) {
  return std::error_code(err, std::generic_category()).message();
}

// "dir/.name.tmp-<16 hex digits>": hidden, in the target's directory, unique per attempt.
inline std::filesystem::path temp_path_for(const std::filesystem::path& target,
                                           std::uint64_t nonce) {
  static constexpr char hex[] = "0123456789abcdef";
  std::string suffix(16, '0');
  for (int i = 15; i >= 0; --i, nonce >>= 4) suffix[static_cast<std::size_t>(i)] = hex[nonce & 15];
  // Built by appends: GCC 12's -Wrestrict misfires on "literal" + std::string&&.
  std::string name = ".";
  name += target.filename().string();
  name += ".tmp-";
  name += suffix;
  return target.parent_path() / name;
}

// Best effort: makes a rename durable. Some file systems reject fsync on a directory; the
// rename itself has already succeeded, so such errors are ignored.
inline void sync_directory(const std::filesystem::path& dir) {
  const std::string name = dir.empty() ? std::string(".") : dir.string();
  const int fd = ::open(name.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  (void)::fsync(fd);
  (void)::close(fd);
}

}  // namespace detail

class AtomicFile {
 public:
  // Creates the temporary (atomic) or truncates the target (direct). Throws if the directory
  // does not exist or is not writable.
  explicit AtomicFile(std::filesystem::path target, WriteMode mode = WriteMode::atomic)
      : target_(std::move(target)), mode_(mode) {
    if (target_.empty() || !target_.has_filename())
      mvp::detail::fail("AtomicFile: '", target_.string(), "' is not a file path");
    if (mode_ == WriteMode::direct) {
      // temp_ (what a failure removes) is set only once the open succeeded, and only for a
      // regular file: a failure must never remove a target this object did not truncate, nor
      // a device or pipe such as /dev/stdout.
      fd_ = ::open(target_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
      if (fd_ < 0) fail_errno("cannot open for writing", errno);
      struct stat st {};
      regular_ = ::fstat(fd_, &st) == 0 && S_ISREG(st.st_mode);
      if (regular_) temp_ = target_;
      return;
    }
    std::random_device rd;
    for (int attempt = 0; attempt < 100; ++attempt) {
      const std::uint64_t nonce = (std::uint64_t{rd()} << 32) ^ rd();
      temp_ = detail::temp_path_for(target_, nonce);
      fd_ = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
      if (fd_ >= 0) return;
      if (errno != EEXIST) {
        const int err = errno;
        temp_.clear();
        fail_errno("cannot create a temporary file in the directory", err);
      }
    }
    temp_.clear();
    mvp::detail::fail(target_.string(), ": cannot create a unique temporary file name");
  }

  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  AtomicFile(AtomicFile&& o) noexcept
      : target_(std::move(o.target_)),
        temp_(std::exchange(o.temp_, {})),
        mode_(o.mode_),
        fd_(std::exchange(o.fd_, -1)),
        regular_(o.regular_),
        finished_(o.finished_),
        published_(o.published_) {}
  AtomicFile& operator=(AtomicFile&&) = delete;
  ~AtomicFile() { discard(); }

  const std::filesystem::path& target() const { return target_; }
  // The file being written (the target itself in direct mode, empty for a direct-mode pipe or
  // device; empty once published or discarded).
  const std::filesystem::path& temp_path() const { return temp_; }
  bool published() const { return published_; }

  void write(const void* data, std::size_t bytes) {
    if (fd_ < 0) mvp::detail::fail(target_.string(), ": write after the file was closed");
    const char* p = static_cast<const char*>(data);
    while (bytes > 0) {
      const ::ssize_t n = ::write(fd_, p, bytes);
      if (n < 0) {
        if (errno == EINTR) continue;
        fail_errno("write failed", errno);
      }
      p += n;
      bytes -= static_cast<std::size_t>(n);
    }
  }
  void write(std::string_view bytes) { write(bytes.data(), bytes.size()); }

  // Flushes the data to disk and closes the file; the target is not yet replaced.
  void finish() {
    if (finished_) return;
    if (fd_ < 0) mvp::detail::fail(target_.string(), ": finish after the file was discarded");
    if (regular_ && mode_ != WriteMode::atomic_unsynced) {  // pipes and devices cannot be synced
      int rc;
      do rc = ::fsync(fd_);
      while (rc != 0 && errno == EINTR);
      if (rc != 0) fail_errno("fsync failed", errno);
    }
    const int fd = std::exchange(fd_, -1);
    if (::close(fd) != 0) fail_errno("close failed", errno);
    finished_ = true;
  }

  // Renames the finished temporary over the target (no-op in direct mode).
  void publish() {
    if (published_) return;
    if (!finished_) mvp::detail::fail(target_.string(), ": publish before finish");
    if (mode_ != WriteMode::direct) {
      if (::rename(temp_.c_str(), target_.c_str()) != 0)
        fail_errno("cannot rename the temporary over the target", errno);
      if (mode_ == WriteMode::atomic) detail::sync_directory(target_.parent_path());
    }
    temp_.clear();
    published_ = true;
  }

  void commit() {
    finish();
    publish();
  }

  // Closes and removes the unpublished file; never throws. Called by the destructor.
  void discard() noexcept {
    if (fd_ >= 0) (void)::close(std::exchange(fd_, -1));
    if (!published_ && !temp_.empty()) (void)::unlink(temp_.c_str());
    temp_.clear();
  }

 private:
  [[noreturn]] void fail_errno(const char* what, int err) {
    const std::string temp = temp_.string();
    discard();
    if (temp.empty() || temp == target_.string())
      mvp::detail::fail(target_.string(), ": ", what, ": ", detail::errno_text(err));
    mvp::detail::fail(target_.string(), ": ", what, " (temporary '", temp,
                      "'): ", detail::errno_text(err));
  }

  std::filesystem::path target_, temp_;
  WriteMode mode_;
  int fd_ = -1;
  bool regular_ = true;  // false only for a direct-mode pipe or device
  bool finished_ = false, published_ = false;
};

// Writes `bytes` to `target` in one call.
inline void write_file(const std::filesystem::path& target, std::string_view bytes,
                       WriteMode mode = WriteMode::atomic) {
  AtomicFile f(target, mode);
  f.write(bytes);
  f.commit();
}

// A set of output files that appear together or not at all. stage() hands out files that are
// written to temporaries; commit() finishes all of them, then renames them over their targets
// in staging order. Until commit() no target is touched, so a failure while producing the
// results (an exception, a full disk) leaves the previous result set intact; destruction
// without commit() removes every temporary. If a rename fails part-way through commit()
// (rare: same directory, already-written data), the targets already renamed by this commit are
// removed before the error is thrown, so no mixed set remains. Files are kept open until
// commit() or until the caller calls finish() on them.
class OutputTransaction {
 public:
  // `mode` is atomic or atomic_unsynced (files made durable later by the caller).
  explicit OutputTransaction(WriteMode mode = WriteMode::atomic) : mode_(mode) {
    if (mode_ == WriteMode::direct)
      mvp::detail::fail("OutputTransaction: direct mode cannot publish a set atomically");
  }
  OutputTransaction(const OutputTransaction&) = delete;
  OutputTransaction& operator=(const OutputTransaction&) = delete;
  ~OutputTransaction() { rollback(); }

  // The returned reference stays valid until commit() or rollback(). A target staged twice
  // throws.
  AtomicFile& stage(const std::filesystem::path& target) {
    const std::filesystem::path key = target.lexically_normal();
    for (const AtomicFile& f : files_)
      if (f.target().lexically_normal() == key)
        mvp::detail::fail(target.string(), ": staged twice in one output transaction");
    return files_.emplace_back(target, mode_);
  }

  void write_file(const std::filesystem::path& target, std::string_view bytes) {
    AtomicFile& f = stage(target);
    f.write(bytes);
    f.finish();
  }

  std::size_t size() const { return files_.size(); }

  void commit() {
    try {
      for (AtomicFile& f : files_) f.finish();
      for (AtomicFile& f : files_) f.publish();
    } catch (...) {
      for (AtomicFile& f : files_)
        if (f.published()) (void)::unlink(f.target().c_str());
      rollback();
      throw;
    }
    files_.clear();
  }

  // Removes every unpublished temporary; never throws.
  void rollback() noexcept { files_.clear(); }

 private:
  WriteMode mode_ = WriteMode::atomic;
  std::deque<AtomicFile> files_;  // deque: stage() references stay valid as more are staged
};

}  // namespace mvp::io
