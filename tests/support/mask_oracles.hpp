#pragma once
// Brute-force readings of InstanceMask's definitions, shared by the tests of the mask and of
// its users.
#include "mvp/core/types.hpp"

namespace mvp::test {

// InstanceMask::inset from its definition: the smallest d >= 1 with a pixel d steps away along
// the row or the column that is inside the image and not in the mask, capped at `cap`; 0 for a
// pixel not in the mask. in(x, y): whether pixel (x, y) of the image is in the mask.
template <class InMask>
int brute_inset(const InMask& in, ImageSize size, int x, int y, int cap) {
  if (!in(x, y)) return 0;
  const auto outside = [&](int px, int py) {
    return px >= 0 && py >= 0 && px < size.width && py < size.height && !in(px, py);
  };
  for (int d = 1; d < cap; ++d)
    if (outside(x - d, y) || outside(x + d, y) || outside(x, y - d) || outside(x, y + d)) return d;
  return cap;
}

}  // namespace mvp::test
