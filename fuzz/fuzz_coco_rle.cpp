// COCO RLE (io/coco_rle.hpp, io/coco_rle_json.hpp): the first byte picks the input kind.
//   even: the rest is a compressed counts string, decoded for a size taken from byte 0;
//   odd:  the rest is a JSON "segmentation" entry, parsed strictly, then decoded.
// A decoded mask must lie inside its image, equal the pixels its counts paint (by brute force,
// for images up to 64k pixels) and re-encode to counts that decode to itself. The scratch is
// shared by all inputs, as a caller reuses it, so that state left by one decode is exercised
// by the next.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "mvp/io/coco_rle.hpp"
#include "mvp/io/coco_rle_json.hpp"
#include "mvp/io/json.hpp"

namespace {

void decode_and_check(const mvp::io::CocoRle& rle) {
  // Callers check the size against their camera before decoding; bound it the same way here.
  if (std::int64_t{rle.size.width} * rle.size.height > (1 << 20)) return;
  static mvp::io::CocoRleScratch scratch;
  try {
    const mvp::InstanceMask mask = mvp::io::coco_rle_decode(rle, "x", scratch);
    if (mask.image_size() != rle.size) std::abort();
    const std::int64_t h = rle.size.height, area = h * rle.size.width;
    if (area <= (1 << 16)) {
      std::vector<bool> on(static_cast<std::size_t>(area));  // column-major, as the counts
      std::int64_t pos = 0;
      for (std::size_t i = 0; i < rle.counts.size(); pos += rle.counts[i++])
        if (i % 2 == 1)
          for (std::int64_t p = pos; p < pos + rle.counts[i]; ++p)
            on[static_cast<std::size_t>(p)] = true;
      std::int64_t pixels = 0;
      for (std::int64_t p = 0; p < area; ++p) {
        const bool in = mask.contains(static_cast<int>(p / h), static_cast<int>(p % h));
        if (in != on[static_cast<std::size_t>(p)]) std::abort();
        pixels += in;
      }
      if (static_cast<std::size_t>(pixels) != mask.num_pixels()) std::abort();
    }
    const mvp::io::CocoRle again = mvp::io::coco_rle_encode(mask, scratch);
    const mvp::InstanceMask back = mvp::io::coco_rle_decode(again, "again", scratch);
    if (back.num_pixels() != mask.num_pixels() || back.box() != mask.box()) std::abort();
    const std::string s = mvp::io::coco_rle_compress(again.counts, "again");
    if (mvp::io::coco_rle_decompress(s, "again") != again.counts) std::abort();
  } catch (const mvp::Error&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string_view rest(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    mvp::io::CocoRle rle;
    if (data[0] % 2 == 0) {
      rle.size = {1 + (data[0] >> 4), 1 + ((data[0] >> 1) & 7)};
      rle.counts = mvp::io::coco_rle_decompress(rest, "counts");
    } else {
      const auto json = mvp::io::parse_json_strict<nlohmann::json>(rest, "d.json");
      rle = mvp::io::coco_rle_from_json(json, "d.json[0].segmentation");
    }
    decode_and_check(rle);
  } catch (const mvp::Error&) {
  }
  return 0;
}
