// masks_derived/<camera>.txt (tools/mvp/app/mask_table.hpp): rows parsed from any bytes keep
// their documented ranges.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "app/mask_table.hpp"
#include "mvp/core/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    for (const mvp::tools::MaskTableRow& row : mvp::tools::parse_mask_table(text, "m.txt"))
      if (row.mask_value == 0 || row.box_id < -1 || row.visible_pixels < 0 || row.line < 1 ||
          row.class_name.empty() || row.class_name.size() > 256)
        std::abort();
  } catch (const mvp::Error&) {
  }
  return 0;
}
