#pragma once
// detail::grow: a scratch vector sized up to at least n and never down. A vector resized to
// each call's size re-initialises every element past its last size whenever a call needs more
// than the one before (one camera after a smaller one, one sweep after a smaller one), which a
// reused workspace must not pay for; callers keep the count they use apart.
#include <cstddef>
#include <vector>

namespace mvp::detail {

// Keeps the size of v at least n (never shrinks, so repeated calls do not re-initialise).
template <class T>
void grow(std::vector<T>& v, std::size_t n) {
  if (v.size() < n) v.resize(n);
}

}  // namespace mvp::detail
