#pragma once
// Names that become file names, and relative paths read from input files, checked before use.
//
// A *portable name* (camera names, which name output pictures and mask files, and the files of
// an output set) is 1..max_portable_name_length characters from [A-Za-z0-9_.-], and not "." or
// "..": it can neither leave its directory nor be absolute, and it means the same on every
// file system.
//
// A *relative data path* (calib.json's lidar.file and cameras.<name>.file) is a non-empty
// relative path of at most 4096 bytes without NUL bytes and without ".." components: it stays
// inside the frame directory it is resolved against (a symbolic link inside the frame may still
// point elsewhere; that is the frame owner's choice, not the file's).
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

namespace mvp::io {

inline constexpr std::size_t max_portable_name_length = 64;

// 'text', built by appends: GCC 12's -Wstringop-overflow misfires on "literal" + std::string.
inline std::string quoted(std::string_view text) {
  std::string s = "'";
  s += text;
  s += '\'';
  return s;
}

inline bool is_portable_name(std::string_view name) {
  if (name.empty() || name.size() > max_portable_name_length || name == "." || name == "..")
    return false;
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-' || c == '.';
    if (!ok) return false;
  }
  return true;
}

// Why `name` is not portable, for messages ("" if it is).
inline std::string portable_name_problem(std::string_view name) {
  if (is_portable_name(name)) return "";
  std::string s = quoted(name);
  s += " is not a valid name (1 to ";
  s += std::to_string(max_portable_name_length);
  s += " letters, digits, '_', '-' or '.', and not '.' or '..')";
  return s;
}

// Why `path` is not a relative data path, for messages ("" if it is).
inline std::string relative_data_path_problem(std::string_view path) {
  if (path.empty()) return "empty path";
  if (path.size() > 4096) return "path longer than 4096 bytes";
  if (path.find('\0') != std::string_view::npos) return "path contains a NUL byte";
  const std::filesystem::path p{std::string(path)};
  if (p.is_absolute() || p.has_root_name() || path.front() == '/')
    return quoted(path) + " is absolute (must be relative to the frame directory)";
  for (const auto& part : p)
    if (part == "..") return quoted(path) + " leaves the frame directory ('..')";
  return "";
}

}  // namespace mvp::io
