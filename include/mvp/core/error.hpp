#pragma once
// mvp::Error: the one exception type of mvp. Thrown for bad configuration or malformed input; the
// message names the field and the offending value. Bad data inside hot loops (NaN points, points
// behind a camera) is never thrown: it is skipped and counted in the caller's statistics.
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace mvp {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

namespace detail {

// Concatenates streamable parts into one message (g++ 12 has no std::format).
template <class... Parts>
std::string concat(Parts&&... parts) {
  std::ostringstream os;
  os.precision(10);
  (os << ... << std::forward<Parts>(parts));
  return os.str();
}

template <class... Parts>
[[noreturn]] void fail(Parts&&... parts) {
  throw Error(concat(std::forward<Parts>(parts)...));
}

}  // namespace detail
}  // namespace mvp
