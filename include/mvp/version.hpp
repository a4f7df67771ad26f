#pragma once
// The one place the version is defined; CMake reads it from here.
#define MVP_VERSION_MAJOR 0
#define MVP_VERSION_MINOR 1
#define MVP_VERSION_PATCH 0

namespace mvp {
inline constexpr int version_major = MVP_VERSION_MAJOR;
inline constexpr int version_minor = MVP_VERSION_MINOR;
inline constexpr int version_patch = MVP_VERSION_PATCH;
inline constexpr const char* version_string = "0.1.0";
}  // namespace mvp
