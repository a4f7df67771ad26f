// COCO RLE (io/coco_rle.hpp, io/coco_rle_json.hpp): the first byte picks the input kind.
//   even: the rest is a compressed counts string, decoded for a size taken from byte 0;
//   odd:  the rest is a JSON "segmentation" entry, parsed strictly, then decoded.
// A decoded mask must lie inside its image and re-encode to counts that decode to itself.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "mvp/io/coco_rle.hpp"
#include "mvp/io/coco_rle_json.hpp"
#include "mvp/io/json.hpp"

namespace {

void decode_and_check(const mvp::io::CocoRle& rle) {
  // Callers check the size against their camera before decoding; bound it the same way here.
  if (std::int64_t{rle.size.width} * rle.size.height > (1 << 20)) return;
  mvp::io::CocoRleScratch scratch;
  try {
    const mvp::InstanceMask mask = mvp::io::coco_rle_decode(rle, "x", scratch);
    if (mask.image_size() != rle.size) std::abort();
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
