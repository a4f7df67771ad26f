#include "app/mask_table.hpp"

#include <limits>
#include <set>
#include <sstream>

#include "mvp/core/error.hpp"

namespace mvp::tools {

std::vector<MaskTableRow> parse_mask_table(std::string_view text, const std::string& source) {
  if (text.find('\0') != std::string_view::npos)
    detail::fail(source, ": contains a NUL byte (not a text table)");
  std::vector<MaskTableRow> rows;
  std::set<long long> seen;
  std::size_t begin = 0;
  for (int line_no = 1; begin < text.size(); ++line_no) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string_view::npos) end = text.size();
    const std::string line(text.substr(begin, end - begin));
    begin = end + 1;
    if (line.empty() || line[0] == '#' || line == "\r") continue;
    std::istringstream is(line);
    long long value = 0, box = 0, pixels = 0;
    std::string cls;
    if (!(is >> value >> box >> cls >> pixels))
      detail::fail(source, ":", line_no,
                   ": expected 'mask_value box_id class visible_pixels ...' (integers, a name)");
    if (value <= 0 || value > 65535 || !seen.insert(value).second)
      detail::fail(source, ":", line_no, ": mask_value ", value, " (must be 1..65535 and unique)");
    if (box < -1 || box > std::numeric_limits<int>::max())
      detail::fail(source, ":", line_no, ": box_id ", box, " (must be -1..2147483647)");
    if (pixels < 0)
      detail::fail(source, ":", line_no, ": visible_pixels ", pixels, " (must be >= 0)");
    if (cls.size() > 256)
      detail::fail(source, ":", line_no, ": class name of ", cls.size(), " bytes (at most 256)");
    rows.push_back({line_no, static_cast<std::uint16_t>(value), static_cast<int>(box),
                    std::move(cls), pixels});
  }
  return rows;
}

}  // namespace mvp::tools
