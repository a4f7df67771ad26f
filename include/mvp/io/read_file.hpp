#pragma once
// Reading input files with hostile input in mind: the one way mvp's loaders and the tool read a
// file. RegularFile opens a path, refuses anything that is not a regular file (a directory, a
// device such as /dev/zero, a FIFO, a socket) before reading a byte, and refuses a file larger
// than the caller's cap before allocating for it; read_file() returns the whole content.
//
// - open(2) with O_NONBLOCK, so that opening a FIFO with no writer cannot hang; the type is
//   then checked on the open descriptor (fstat), so a path swapped after a check cannot slip a
//   device in; symbolic links are followed (to a regular file they are fine).
// - The size is st_size; the content is read until end of file, and a file that grows past its
//   stat size while being read is refused ("changed while being read"), so that the cap holds.
// - Every error is an mvp::Error whose message starts with the path and names what the file
//   was for: "frame/calib.json: cannot open calibration file: No such file or directory",
//   "out/d.json: is a directory, not a regular file (detections file)",
//   "x.npy: 9000000000 bytes exceed the limit of 268435456 bytes for a .npy file".
//
// POSIX only. Allocates the content; this is loading code, not a hot path.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>

#include "mvp/core/error.hpp"

namespace mvp::io {

// Caps on the input files of mvp (bytes). They bound the memory a hostile file can make a
// loader allocate; each is far above what a real frame needs (docs/RELIABILITY.md).
struct FileLimits {
  static constexpr std::uint64_t json = std::uint64_t{32} << 20;    // calib.json, detections
  static constexpr std::uint64_t text = std::uint64_t{16} << 20;    // boxes.txt, mask tables
  static constexpr std::uint64_t npy = std::uint64_t{256} << 20;    // --samples and outputs
  static constexpr std::uint64_t lidar = std::uint64_t{1} << 30;    // lidar.bin
  static constexpr std::uint64_t image = std::uint64_t{256} << 20;  // encoded PNG / JPEG
  // `mvp dataset`'s manifests: about 200 bytes per sweep, 330,000 sweeps for nuScenes trainval.
  static constexpr std::uint64_t manifest = std::uint64_t{1} << 30;
};

class RegularFile {
 public:
  // Opens `path` for reading; throws unless it is a regular file of at most `max_bytes` bytes.
  // `what` names the file's role in messages ("calibration file", "lidar file", ...).
  RegularFile(const std::filesystem::path& path, std::uint64_t max_bytes, std::string_view what)
      : path_(path.string()), what_(what) {
    fd_ = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
    if (fd_ < 0) fail_errno("cannot open " + what_, errno);
    struct stat st {};
    if (::fstat(fd_, &st) != 0) fail_errno("cannot stat " + what_, errno);
    if (!S_ISREG(st.st_mode)) {
      close_fd();
      mvp::detail::fail(path_, ": is ", type_name(st.st_mode), ", not a regular file (", what_,
                        ")");
    }
    size_ = static_cast<std::uint64_t>(st.st_size);
    if (size_ > max_bytes) {
      close_fd();
      mvp::detail::fail(path_, ": ", size_, " bytes exceed the limit of ", max_bytes,
                        " bytes for a ", what_);
    }
  }
  RegularFile(const RegularFile&) = delete;
  RegularFile& operator=(const RegularFile&) = delete;
  ~RegularFile() { close_fd(); }

  const std::string& path() const { return path_; }
  std::uint64_t size() const { return size_; }  // at open time, <= max_bytes

  // Reads exactly size() bytes into `dst` and checks that the file ends there.
  void read_all(void* dst) {
    char* p = static_cast<char*>(dst);
    std::uint64_t done = 0;
    while (done < size_) {
      const ::ssize_t n = ::read(fd_, p + done, static_cast<std::size_t>(size_ - done));
      if (n < 0) {
        if (errno == EINTR) continue;
        fail_errno("read failed", errno);
      }
      if (n == 0)
        mvp::detail::fail(path_, ": ", what_, " ended after ", done, " of ", size_,
                          " bytes (changed while being read)");
      done += static_cast<std::uint64_t>(n);
    }
    char extra;
    ::ssize_t n;
    do n = ::read(fd_, &extra, 1);
    while (n < 0 && errno == EINTR);
    if (n != 0)
      mvp::detail::fail(path_, ": ", what_, " grew past its size of ", size_,
                        " bytes (changed while being read)");
  }

  std::string read_all() {
    std::string bytes(static_cast<std::size_t>(size_), '\0');
    read_all(bytes.data());
    return bytes;
  }

 private:
  static const char* type_name(mode_t mode) {
    if (S_ISDIR(mode)) return "a directory";
    if (S_ISCHR(mode)) return "a character device";
    if (S_ISBLK(mode)) return "a block device";
    if (S_ISFIFO(mode)) return "a FIFO";
    if (S_ISSOCK(mode)) return "a socket";
    return "a special file";
  }
  void close_fd() noexcept {
    if (fd_ >= 0) (void)::close(std::exchange(fd_, -1));
  }
  [[noreturn]] void fail_errno(const std::string& what, int err) {
    close_fd();
    mvp::detail::fail(path_, ": ", what, ": ",
                      std::error_code(err, std::generic_category()).message());
  }

  std::string path_, what_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

// The whole content of a regular file of at most `max_bytes` bytes (see RegularFile).
inline std::string read_file(const std::filesystem::path& path, std::uint64_t max_bytes,
                             std::string_view what) {
  RegularFile f(path, max_bytes, what);
  return f.read_all();
}

}  // namespace mvp::io
