#pragma once
// Strict JSON parsing for mvp's input files (calib.json, detections): nlohmann_json with two
// rules it does not enforce by itself, so that a hostile or hand-edited file cannot be read in
// a way its author did not mean:
//   * a key that appears twice in one object is an error (nlohmann keeps the last one, so a
//     duplicate camera would silently replace the first);
//   * objects and lists nest at most max_json_depth deep (mvp's files need 4; unbounded nesting
//     only serves to exhaust the stack of code that walks the tree recursively).
// Errors are mvp::Error naming the source and the place: "calib.json: cameras: duplicate key
// 'image_2'", "d.json: malformed JSON: [json.exception.parse_error.101] ...". Needs
// nlohmann_json (target mvp::io).
#include <cstddef>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "mvp/core/error.hpp"

namespace mvp::io {

inline constexpr int max_json_depth = 32;

// Parses `text` into Json (nlohmann::json or nlohmann::ordered_json) under the rules above.
template <class Json = nlohmann::json>
Json parse_json_strict(std::string_view text, std::string_view source) {
  struct Level {
    bool is_array = false;
    std::string key;        // object: the current key
    std::size_t index = 0;  // array: elements started so far
    std::set<std::string> keys;
  };
  std::vector<Level> stack;
  const auto path = [&] {  // built by appends: GCC 12's -Wstringop-overflow misfires on "[" + s
    std::string p;
    for (std::size_t i = 0; i + 1 < stack.size(); ++i) {
      if (stack[i].is_array) {
        p += '[';
        p += std::to_string(stack[i].index - 1);
        p += ']';
      } else {
        if (!p.empty()) p += '.';
        p += stack[i].key;
      }
    }
    return p.empty() ? std::string("(top level)") : p;
  };
  const auto element_starts = [&] {
    if (!stack.empty() && stack.back().is_array) stack.back().index++;
  };
  using Event = typename Json::parse_event_t;
  const typename Json::parser_callback_t check = [&](int, Event event, Json& parsed) {
    switch (event) {
      case Event::object_start:
      case Event::array_start:
        element_starts();
        stack.push_back({event == Event::array_start, {}, 0, {}});
        if (stack.size() > static_cast<std::size_t>(max_json_depth))
          mvp::detail::fail(source, ": ", path(), ": nested deeper than ", max_json_depth,
                            " levels");
        break;
      case Event::key: {
        Level& top = stack.back();
        top.key = parsed.template get<std::string>();
        if (!top.keys.insert(top.key).second)  // path(): the object that holds the key
          mvp::detail::fail(source, ": ", path(), ": duplicate key '", top.key, "'");
        break;
      }
      case Event::object_end:
      case Event::array_end:
        stack.pop_back();
        break;
      case Event::value:
        element_starts();
        break;
    }
    return true;
  };
  try {
    return Json::parse(text.begin(), text.end(), check);
  } catch (const nlohmann::json::exception& e) {
    mvp::detail::fail(source, ": malformed JSON: ", e.what());
  }
}

}  // namespace mvp::io
