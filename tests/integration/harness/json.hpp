// A minimal JSON reader for checking tool output in tests: parses one JSON text into a tree.
// Numbers are doubles; no streaming, no comments, strings support the standard escapes
// (\uXXXX is kept as the literal escape, enough for ASCII field checks).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace dozer::itest {

struct JsonMember;

struct JsonValue {
  enum class Kind { kNull, kBool, kNumber, kString, kArray, kObject };
  Kind kind = Kind::kNull;
  bool boolean = false;
  double number = 0.0;
  std::string string;
  std::vector<JsonValue> array;
  // In document order. A struct of its own, not std::pair: clang (with libstdc++) refuses a
  // std::pair of the type being defined.
  std::vector<JsonMember> object;

  // The member `key` of an object, or nullptr (also when this is not an object).
  const JsonValue* find(std::string_view key) const;
};

struct JsonMember {
  JsonMember(std::string k, JsonValue v) : first(std::move(k)), second(std::move(v)) {}
  std::string first;  // the key
  JsonValue second;   // its value
};

// Parses `text` (surrounding whitespace allowed). On failure returns nullopt and, if `error`
// is given, a message with the byte offset.
std::optional<JsonValue> parse_json(std::string_view text, std::string* error = nullptr);

}  // namespace dozer::itest
