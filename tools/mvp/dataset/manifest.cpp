#include "dataset/manifest.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <system_error>

#include "mvp/core/error.hpp"
#include "mvp/io/atomic_file.hpp"
#include "mvp/io/npy.hpp"

namespace mvp::tools {

namespace fs = std::filesystem;

ShardSpec ShardSpec::parse(const std::string& text) {
  const std::size_t slash = text.find('/');
  const auto number = [&](const std::string& s, long long& v) {
    char* end = nullptr;
    errno = 0;
    v = std::strtoll(s.c_str(), &end, 10);
    return !s.empty() && *end == '\0' && errno == 0;
  };
  long long i = -1, n = -1;
  if (slash == std::string::npos || !number(text.substr(0, slash), i) ||
      !number(text.substr(slash + 1), n) || n < 1 || n > 1000000 || i < 0 || i >= n)
    detail::fail("--shard: '", text, "' (expected I/N with 0 <= I < N, e.g. 0/4; Slurm: ",
                 "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT with --array=0-3)");
  return {static_cast<int>(i), static_cast<int>(n)};
}

std::string ShardSpec::name() const {
  return "shard-" + std::to_string(index) + "-of-" + std::to_string(count);
}

std::pair<std::size_t, std::size_t> ShardSpec::range(std::size_t n) const {
  // n * k fits in 64 bits for any n below 2^44 (count is at most 10^6).
  const auto at = [&](int k) {
    return static_cast<std::size_t>(std::uint64_t{n} * static_cast<std::uint64_t>(k) /
                                    static_cast<std::uint64_t>(count));
  };
  return {at(index), at(index + 1)};
}

ManifestJson ManifestRecord::to_json() const {
  ManifestJson j = {{"token", token}, {"lidar", lidar}, {"output", output}, {"status", status}};
  if (!error.empty()) j["error"] = error;
  j["bytes"] = bytes;
  j["images"] = images;
  j["counts"] = counts;
  j["seconds"] = seconds;
  j["cpu_seconds"] = cpu_seconds;
  return j;
}

ManifestRecord ManifestRecord::from_json(const ManifestJson& j) {
  ManifestRecord r;
  r.token = j.at("token").get<std::string>();
  r.lidar = j.at("lidar").get<std::string>();
  r.output = j.at("output").get<std::string>();
  r.status = j.at("status").get<std::string>();
  if (j.contains("error")) r.error = j.at("error").get<std::string>();
  r.bytes = j.at("bytes").get<std::uint64_t>();
  if (j.contains("images")) r.images = j.at("images");
  if (j.contains("counts")) r.counts = j.at("counts");
  if (j.contains("seconds")) r.seconds = j.at("seconds");
  if (j.contains("cpu_seconds")) r.cpu_seconds = j.at("cpu_seconds");
  if (r.status != "ok" && r.status != "skipped" && r.status != "failed")
    detail::fail("status '", r.status, "'");
  return r;
}

ManifestState read_manifest(const fs::path& path) {
  ManifestState state;
  std::error_code ec;
  if (!fs::exists(path, ec)) return state;
  const std::string text = io::read_file(path, io::FileLimits::manifest, "manifest");
  std::size_t begin = 0;
  int line_no = 0;
  while (begin < text.size()) {
    const std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) {
      state.torn_tail = true;  // a run was killed while appending this line
      break;
    }
    ++line_no;
    const std::string_view line = std::string_view(text).substr(begin, end - begin);
    begin = end + 1;
    try {
      const ManifestJson j = ManifestJson::parse(line);
      if (j.contains("run")) {
        state.runs.push_back(j.at("run"));
      } else if (!j.contains("end")) {
        ManifestRecord r = ManifestRecord::from_json(j);
        state.latest[r.token] = std::move(r);
      }
    } catch (const std::exception& e) {
      detail::fail(path.string(), ":", line_no, ": not a manifest line (", e.what(), ")");
    }
    state.lines++;
  }
  return state;
}

ManifestWriter::ManifestWriter(const fs::path& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (fd_ < 0)
    detail::fail(path.string(), ": cannot open the manifest: ", io::detail::errno_text(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    if (err == EWOULDBLOCK)
      detail::fail(path.string(),
                   ": another `mvp dataset` run of this shard is writing into the "
                   "same output (its manifest is locked)");
    detail::fail(path.string(), ": cannot lock the manifest: ", io::detail::errno_text(err));
  }
  // Cut a torn last line, so that the next append starts on a line of its own.
  struct stat st {};
  if (::fstat(fd_, &st) != 0)
    detail::fail(path.string(), ": fstat: ", io::detail::errno_text(errno));
  off_t size = st.st_size;
  if (size > 0) {
    std::string tail;
    off_t pos = size;
    char buf[4096];
    for (;;) {
      const off_t start =
          pos > static_cast<off_t>(sizeof buf) ? pos - static_cast<off_t>(sizeof buf) : 0;
      const ::ssize_t n = ::pread(fd_, buf, static_cast<std::size_t>(pos - start), start);
      if (n < 0) detail::fail(path.string(), ": read: ", io::detail::errno_text(errno));
      std::string_view chunk(buf, static_cast<std::size_t>(n));
      const std::size_t nl = chunk.rfind('\n');
      if (nl != std::string_view::npos) {
        size = start + static_cast<off_t>(nl) + 1;
        break;
      }
      if (start == 0) {
        size = 0;
        break;
      }
      pos = start;
    }
    if (size != st.st_size && ::ftruncate(fd_, size) != 0)
      detail::fail(path.string(),
                   ": cannot cut the torn last line: ", io::detail::errno_text(errno));
  }
  if (::lseek(fd_, 0, SEEK_END) < 0)
    detail::fail(path.string(), ": seek: ", io::detail::errno_text(errno));
}

ManifestWriter::~ManifestWriter() {
  if (fd_ >= 0) ::close(fd_);  // releases the lock
}

void ManifestWriter::append(const std::vector<ManifestJson>& lines, bool sync) {
  std::string text;
  for (const ManifestJson& j : lines) {
    text += j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
    text += '\n';
  }
  const char* p = text.data();
  std::size_t left = text.size();
  while (left > 0) {
    const ::ssize_t n = ::write(fd_, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      detail::fail(path_.string(),
                   ": cannot append to the manifest: ", io::detail::errno_text(errno));
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (sync && ::fdatasync(fd_) != 0)
    detail::fail(path_.string(), ": fdatasync: ", io::detail::errno_text(errno));
}

void ManifestPlan::write(const fs::path& path) const {
  ManifestJson sweeps_json = ManifestJson::array();
  for (const Entry& e : sweeps) sweeps_json.push_back({e.token, e.lidar, e.output});
  const ManifestJson j = {
      {"manifest_plan", 1}, {"dataset", dataset}, {"shard", {shard.index, shard.count}},
      {"total", total},     {"config", config},   {"sweeps", sweeps_json}};
  io::write_file(path, j.dump(0) + "\n");
}

ManifestPlan ManifestPlan::read(const fs::path& path) {
  const std::string text = io::read_file(path, io::FileLimits::manifest, "manifest plan");
  try {
    const ManifestJson j = ManifestJson::parse(text);
    ManifestPlan p;
    p.dataset = j.at("dataset").get<std::string>();
    p.shard = {j.at("shard").at(0).get<int>(), j.at("shard").at(1).get<int>()};
    p.total = j.at("total").get<std::size_t>();
    p.config = j.at("config");
    for (const auto& e : j.at("sweeps"))
      p.sweeps.push_back(
          {e.at(0).get<std::string>(), e.at(1).get<std::string>(), e.at(2).get<std::string>()});
    return p;
  } catch (const nlohmann::json::exception& e) {
    detail::fail(path.string(), ": not a manifest plan (", e.what(), ")");
  }
}

std::string config_difference(const ManifestJson& a, const ManifestJson& b) {
  std::string out;
  for (const auto& [key, value] : a.items()) {
    const auto it = b.find(key);
    if (it == b.end() || *it != value)
      out += (out.empty() ? "" : ", ") + key + ": " + value.dump() +
             " != " + (it == b.end() ? std::string("(absent)") : it->dump());
  }
  for (const auto& [key, value] : b.items())
    if (!a.contains(key)) out += (out.empty() ? "" : ", ") + key + ": (absent) != " + value.dump();
  return out;
}

}  // namespace mvp::tools
