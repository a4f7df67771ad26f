// The masks_derived/<camera>.txt parser (app/mask_table.hpp): the real tables, and every
// malformed row named by file and line.
#include "app/mask_table.hpp"

#include <doctest/doctest.h>

#include <string>

#include "mvp/io/read_file.hpp"
#include "support/data.hpp"
#include "support/files.hpp"

using mvp::tools::parse_mask_table;

namespace {

std::string table_error(const std::string& text) {
  return mvp::test::error_message([&] { (void)parse_mask_table(text, "m.txt"); });
}

}  // namespace

TEST_CASE("parse_mask_table reads rows, skipping comments and blank lines") {
  const auto rows =
      parse_mask_table("# header\n\n1 0 Car 72173 0 193\n7 -1 Misc 0\r\n3 12 Van 5", "m");
  REQUIRE(rows.size() == 3);
  CHECK(rows[0].line == 3);
  CHECK(rows[0].mask_value == 1);
  CHECK(rows[0].box_id == 0);
  CHECK(rows[0].class_name == "Car");
  CHECK(rows[0].visible_pixels == 72173);
  CHECK(rows[1].box_id == -1);
  CHECK(rows[1].class_name == "Misc");
  CHECK(rows[2].line == 5);
  CHECK(rows[2].mask_value == 3);
  CHECK(rows[2].visible_pixels == 5);
  CHECK(parse_mask_table("", "m").empty());
  // The real table of KITTI 000008: six cars, values 1..6.
  const auto real = parse_mask_table(
      mvp::io::read_file(mvp::test::kitti_frame("000008") / "masks_derived" / "image_2.txt",
                         1 << 20, "mask table"),
      "image_2.txt");
  REQUIRE(real.size() == 6);
  for (std::size_t i = 0; i < real.size(); ++i) {
    CHECK(real[i].class_name == "Car");
    CHECK(real[i].visible_pixels > 0);
  }
  CHECK(real[0].visible_pixels == 72173);
}

TEST_CASE("parse_mask_table: malformed rows are errors naming the file and the line") {
  CHECK(table_error("1 0 Car\n") ==
        "m.txt:1: expected 'mask_value box_id class visible_pixels ...' (integers, a name)");
  CHECK(table_error("#\nx 0 Car 5\n").rfind("m.txt:2: expected", 0) == 0);
  CHECK(table_error("0 0 Car 5") == "m.txt:1: mask_value 0 (must be 1..65535 and unique)");
  CHECK(table_error("65536 0 Car 5") == "m.txt:1: mask_value 65536 (must be 1..65535 and unique)");
  CHECK(table_error("2 0 Car 5\n2 1 Car 6") ==
        "m.txt:2: mask_value 2 (must be 1..65535 and unique)");
  CHECK(table_error("1 -2 Car 5") == "m.txt:1: box_id -2 (must be -1..2147483647)");
  CHECK(table_error("1 2147483648 Car 5") == "m.txt:1: box_id 2147483648 (must be -1..2147483647)");
  CHECK(table_error("1 0 Car -5") == "m.txt:1: visible_pixels -5 (must be >= 0)");
  CHECK(table_error("1 0 " + std::string(300, 'C') + " 5") ==
        "m.txt:1: class name of 300 bytes (at most 256)");
  CHECK(table_error(std::string("1 0 Car 5\0", 10)) ==
        "m.txt: contains a NUL byte (not a text table)");
  CHECK(table_error("1 0 Car 99999999999999999999") ==
        "m.txt:1: expected 'mask_value box_id class visible_pixels ...' (integers, a name)");
}
