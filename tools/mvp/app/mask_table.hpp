#pragma once
// The table beside a derived label image, masks_derived/<camera>.txt (data/README.md): one row
// per mask, "mask_value box_id class visible_pixels ..." separated by blanks (more columns may
// follow and are ignored); empty lines and lines starting with '#' are skipped. Parsed from
// bytes (no file access) so that it can be tested and fuzzed on its own.
//
// Errors are mvp::Error naming `source` and the line: a row with fewer than four fields or a
// non-integer value, mask_value outside 1..65535 or repeated, box_id outside -1..2^31-1,
// visible_pixels negative, a class name longer than 256 bytes, a NUL byte.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace mvp::tools {

struct MaskTableRow {
  int line = 0;  // 1-based line number in the file
  std::uint16_t mask_value = 0;
  int box_id = -1;
  std::string class_name;
  long long visible_pixels = 0;
};

std::vector<MaskTableRow> parse_mask_table(std::string_view text, const std::string& source);

}  // namespace mvp::tools
