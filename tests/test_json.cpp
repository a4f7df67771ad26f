// io::parse_json_strict: duplicate keys and deep nesting are errors naming the source and
// the place; everything else parses as nlohmann does.
#include "mvp/io/json.hpp"

#include <doctest/doctest.h>

#include <string>

#include "support/files.hpp"

using mvp::test::error_message;

namespace {

std::string strict_error(const std::string& text) {
  return error_message([&] { (void)mvp::io::parse_json_strict<nlohmann::json>(text, "f.json"); });
}

}  // namespace

TEST_CASE("parse_json_strict parses what nlohmann parses, in both JSON types") {
  const std::string text = R"({"b": [1, {"x": null}, [2, 3]], "a": {"k": "v"}, "c": 1.5})";
  CHECK(mvp::io::parse_json_strict<nlohmann::json>(text, "f") == nlohmann::json::parse(text));
  const auto ordered = mvp::io::parse_json_strict<nlohmann::ordered_json>(text, "f");
  CHECK(ordered.begin().key() == "b");  // file order kept
  CHECK(ordered == nlohmann::ordered_json::parse(text));
  // The same key in different objects is fine.
  CHECK_NOTHROW((void)mvp::io::parse_json_strict(R"({"a": {"k": 1}, "b": {"k": 2}})", "f"));
}

TEST_CASE("parse_json_strict: a duplicate key names the object that holds it") {
  CHECK(strict_error(R"({"a": 1, "a": 2})") == "f.json: (top level): duplicate key 'a'");
  CHECK(strict_error(R"({"cameras": {"image_2": {}, "image_2": {}}})") ==
        "f.json: cameras: duplicate key 'image_2'");
  CHECK(strict_error(R"([{"ok": 1}, {"s": {"size": 1, "size": 2}}])") ==
        "f.json: [1].s: duplicate key 'size'");
  CHECK(strict_error(R"({"x": [[0], [1, {"k": 0, "k": 0}]]})") ==
        "f.json: x[1][1]: duplicate key 'k'");
}

TEST_CASE("parse_json_strict: nesting deeper than max_json_depth and malformed text") {
  const std::string ok(mvp::io::max_json_depth, '['), ok_end(mvp::io::max_json_depth, ']');
  CHECK_NOTHROW((void)mvp::io::parse_json_strict(ok + ok_end, "f"));
  const std::string deep(100000, '[');
  const std::string e = strict_error(deep);
  CHECK(e.find("f.json: ") == 0);
  CHECK(e.find("nested deeper than 32 levels") != std::string::npos);
  CHECK(strict_error("{\"a\": ").find("f.json: malformed JSON") == 0);
  CHECK(strict_error("").find("f.json: malformed JSON") == 0);
}
