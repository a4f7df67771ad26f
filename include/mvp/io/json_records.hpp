#pragma once
// A JSON file whose top level is a list of flat objects (the nuScenes tables: sample_data.json
// of v1.0-trainval holds 2.6 million of them, about 1 GB), read as a stream with nlohmann's SAX
// parser: each object is handed to a callback as a JsonRecord and then forgotten, so memory
// stays that of one record whatever the file's size, and the caller keeps only what it needs.
//
// A record's fields are its top-level keys. Values: strings, integers, floating-point numbers,
// booleans, null, and lists of numbers (nested lists such as a 3x3 camera_intrinsic are
// flattened row by row); a nested object or a list holding strings is recorded as a field of
// kind `other` without its contents. Accessors throw mvp::Error naming the file, the record's
// position and the field ("sample_data.json: record 17: 'timestamp': expected an integer, got
// a string"); malformed JSON throws with the byte offset. Needs nlohmann_json (mvp::io).
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "mvp/core/error.hpp"

namespace mvp::io {

enum class JsonKind { null, boolean, integer, number, string, numbers, other };

struct JsonField {
  std::string key;
  JsonKind kind = JsonKind::null;
  std::string text;             // string
  std::int64_t integer = 0;     // integer, boolean (0 or 1)
  double number = 0;            // integer and number (as double)
  std::vector<double> numbers;  // numbers: the list, flattened
};

class JsonRecord {
 public:
  // The record's 0-based position in the list.
  std::size_t index() const { return index_; }
  const std::string& source() const { return source_; }

  const JsonField* find(std::string_view key) const {
    for (std::size_t i = 0; i < size_; ++i)
      if (fields_[i].key == key) return &fields_[i];
    return nullptr;
  }
  const JsonField& field(std::string_view key) const {
    const JsonField* f = find(key);
    if (!f) fail(key, "missing");
    return *f;
  }
  const std::string& string(std::string_view key) const {
    const JsonField& f = field(key);
    if (f.kind != JsonKind::string) fail(key, "expected a string, got ", kind_name(f.kind));
    return f.text;
  }
  std::int64_t integer(std::string_view key) const {
    const JsonField& f = field(key);
    if (f.kind != JsonKind::integer) fail(key, "expected an integer, got ", kind_name(f.kind));
    return f.integer;
  }
  double number(std::string_view key) const {
    const JsonField& f = field(key);
    if (f.kind != JsonKind::integer && f.kind != JsonKind::number)
      fail(key, "expected a number, got ", kind_name(f.kind));
    return f.number;
  }
  bool boolean(std::string_view key) const {
    const JsonField& f = field(key);
    if (f.kind != JsonKind::boolean) fail(key, "expected true or false, got ", kind_name(f.kind));
    return f.integer != 0;
  }
  // A list of numbers, flattened; `expected` > 0 requires exactly that many.
  std::span<const double> numbers(std::string_view key, std::size_t expected = 0) const {
    const JsonField& f = field(key);
    if (f.kind != JsonKind::numbers)
      fail(key, "expected a list of numbers, got ", kind_name(f.kind));
    if (expected > 0 && f.numbers.size() != expected)
      fail(key, "expected ", expected, " numbers, got ", f.numbers.size());
    return f.numbers;
  }

  template <class... Parts>
  [[noreturn]] void fail(std::string_view key, Parts&&... what) const {
    mvp::detail::fail(source_, ": record ", index_, ": '", key,
                      "': ", std::forward<Parts>(what)...);
  }

  static const char* kind_name(JsonKind k) {
    switch (k) {
      case JsonKind::null:
        return "null";
      case JsonKind::boolean:
        return "a boolean";
      case JsonKind::integer:
        return "an integer";
      case JsonKind::number:
        return "a number";
      case JsonKind::string:
        return "a string";
      case JsonKind::numbers:
        return "a list of numbers";
      case JsonKind::other:
        return "an object or a list of other values";
    }
    return "?";
  }

 private:
  template <class F>
  friend class JsonRecordSax;

  JsonField& add(const std::string& key) {
    if (size_ == fields_.size()) fields_.emplace_back();
    JsonField& f = fields_[size_++];
    f.key = key;  // keeps the capacity of earlier records' strings
    f.kind = JsonKind::null;
    f.text.clear();
    f.numbers.clear();
    f.integer = 0;
    f.number = 0;
    return f;
  }
  void clear(std::size_t index) {
    size_ = 0;
    index_ = index;
  }

  std::vector<JsonField> fields_;  // [0, size_) are this record's, the rest spare storage
  std::size_t size_ = 0, index_ = 0;
  std::string source_;
};

// The SAX handler behind read_json_records: depth 1 is the top-level list, depth 2 a record.
template <class F>
class JsonRecordSax {
 public:
  using Json = nlohmann::json;
  JsonRecordSax(std::string source, F& on_record) : on_record_(on_record) {
    record_.source_ = std::move(source);
  }

  std::size_t records() const { return count_; }

  bool null() {
    (void)slot(JsonKind::null, false);
    return true;
  }
  bool boolean(bool v) {
    if (JsonField* f = slot(JsonKind::boolean, false)) f->integer = v;
    return true;
  }
  bool number_integer(Json::number_integer_t v) { return integral(v); }
  bool number_unsigned(Json::number_unsigned_t v) {
    if (v > static_cast<Json::number_unsigned_t>(INT64_MAX)) return number_float(double(v), "");
    return integral(static_cast<std::int64_t>(v));
  }
  bool number_float(Json::number_float_t v, const Json::string_t&) {
    if (in_list()) {
      list_number(v);
    } else if (JsonField* f = slot(JsonKind::number, true)) {
      f->number = v;
    }
    return true;
  }
  bool string(Json::string_t& v) {
    if (JsonField* f = slot(JsonKind::string, false)) f->text = v;
    return true;
  }
  bool binary(Json::binary_t&) {
    (void)slot(JsonKind::other, false);
    return true;
  }

  bool start_object(std::size_t) {
    if (depth_ == 0) top_level_error("an object");
    if (depth_ == 1) {
      record_.clear(count_);
    } else if (skip_depth_ == 0) {  // a nested object (a field's value, or inside a list)
      if (current_) current_->kind = JsonKind::other;
      skip_depth_ = depth_ + 1;
    }
    ++depth_;
    return true;
  }
  bool key(Json::string_t& k) {
    if (depth_ == 2) current_ = &record_.add(k);
    return true;
  }
  bool end_object() {
    --depth_;
    if (skip_depth_ != 0 && depth_ + 1 == skip_depth_) {
      skip_depth_ = 0;
      if (depth_ == 2) current_ = nullptr;  // the object was the field's whole value
    } else if (depth_ == 1) {
      on_record_(std::as_const(record_));
      ++count_;
      current_ = nullptr;
    }
    return true;
  }
  bool start_array(std::size_t) {
    if (depth_ == 0) seen_list_ = true;
    if (depth_ == 1) unexpected();
    if (depth_ == 2 && skip_depth_ == 0) {
      if (!current_) unexpected();
      current_->kind = JsonKind::numbers;
      list_depth_ = depth_ + 1;
    }
    ++depth_;
    return true;
  }
  bool end_array() {
    --depth_;
    if (depth_ == 2 && list_depth_ != 0) {
      list_depth_ = 0;
      current_ = nullptr;
    }
    return true;
  }
  bool parse_error(std::size_t position, const std::string&, const nlohmann::detail::exception& e) {
    mvp::detail::fail(record_.source(), ": malformed JSON at byte ", position, " (in record ",
                      count_, "): ", e.what());
  }

  void finish() const {
    if (!seen_list_) top_level_error("something else");
  }

 private:
  [[noreturn]] void top_level_error(const char* what) const {
    mvp::detail::fail(record_.source(), ": expected a JSON list of records at the top level, got ",
                      what);
  }
  [[noreturn]] void unexpected() const {
    mvp::detail::fail(record_.source(), ": record ", count_,
                      ": the top-level list must hold objects (records)");
  }
  bool in_list() const { return list_depth_ != 0 && skip_depth_ == 0 && depth_ >= list_depth_; }
  void list_number(double v) {
    if (current_) current_->numbers.push_back(v);
  }
  bool integral(std::int64_t v) {
    if (in_list()) {
      list_number(static_cast<double>(v));
    } else if (JsonField* f = slot(JsonKind::integer, true)) {
      f->integer = v;
      f->number = static_cast<double>(v);
    }
    return true;
  }
  // The field a scalar value fills, or nullptr when it is ignored (inside a nested object or,
  // for a non-number, inside a list, which makes that list's field `other`).
  JsonField* slot(JsonKind kind, bool numeric) {
    if (depth_ == 0) top_level_error("a single value");
    if (depth_ == 1) unexpected();
    if (skip_depth_ != 0 && depth_ >= skip_depth_) return nullptr;
    if (list_depth_ != 0 && depth_ >= list_depth_) {
      if (!numeric && current_) current_->kind = JsonKind::other;
      return nullptr;
    }
    JsonField* f = current_;
    if (!f) unexpected();
    f->kind = kind;
    current_ = nullptr;  // one value per key
    return f;
  }

  F& on_record_;
  JsonRecord record_;
  JsonField* current_ = nullptr;
  std::size_t depth_ = 0, list_depth_ = 0, skip_depth_ = 0, count_ = 0;
  bool seen_list_ = false;
};

// Streams `path` (a JSON list of objects) into on_record(const JsonRecord&); returns the
// number of records. `source` names the file in errors (default: the path).
template <class F>
std::size_t read_json_records(const std::filesystem::path& path, F&& on_record,
                              std::string source = {}) {
  if (source.empty()) source = path.string();
  if (std::filesystem::is_directory(path)) mvp::detail::fail(source, ": is a directory");
  std::ifstream in;
  std::vector<char> buffer(1 << 20);  // large reads: the parser pulls one character at a time
  in.rdbuf()->pubsetbuf(buffer.data(), static_cast<std::streamsize>(buffer.size()));
  in.open(path, std::ios::binary);
  if (!in) mvp::detail::fail(source, ": cannot open");
  JsonRecordSax<std::remove_reference_t<F>> sax(source, on_record);
  nlohmann::json::sax_parse(in, &sax);
  sax.finish();
  return sax.records();
}

}  // namespace mvp::io
