// dozer::config — YAML files into plain C++ structs with defaults and validation.
//
// A config is a plain struct whose members carry their defaults, plus one free function
//   void read(const dozer::config::Node& n, MyConfig& c);
// in the struct's namespace (found by ADL) that names each key once:
//
//   struct DdsConfig {
//     int domain = 42;
//     std::string profile_file = "deploy/fastdds/loopback.xml";
//   };
//   void read(const dozer::config::Node& n, DdsConfig& c) {
//     n.get("domain", c.domain, dozer::config::Range{0, 232});  // optional: default kept if absent
//     n.require("profile_file", c.profile_file);                 // must be present
//   }
//   auto cfg = dozer::config::load_file<ServiceConfig>("config/mapping.yaml");
//
// The same read function writes a struct back out (to_yaml), so `--print-config` needs no
// second list of keys.
//
// Rules (all violations throw dozer::config::Error, whose message is one line):
//   - keys the read function never asked for are errors ("unknown key"), also in nested maps;
//   - a value of the wrong type is an error: a quoted string or a float where an integer is
//     expected, a map where a scalar is, a bool spelled other than true/false (YAML 1.2 core);
//   - checks (Range, Check, OneOf, Each) reject out-of-range values;
//   - duplicate keys are errors (yaml-cpp would silently keep the first);
//   - a nested struct whose key is absent keeps its defaults, but its required keys still are;
//   - a nested struct given as an empty value (`key:`) is an empty map.
// Message format:  <file>:<line>:<column>: <dotted.key.path> = <value>: <what was expected>
//   e.g. config/control.yaml:14:9: control.traction.c_Ld = 1.4: out of range [0, 0.7]
//
// Supported member types: bool, integers, float/double, std::string, enums with a name table
// (see config_enum_names below), nested structs with a read function, std::vector<T>,
// std::array<T, N>, std::map<std::string, T>, std::optional<T> (null or absent = nullopt), and
// fixed-size Eigen vectors via dozer/config/eigen.hpp. Durations are doubles in seconds (SI,
// DESIGN §4); a key in another unit carries the suffix (`period_ms`).
//
// Configs are read once at start-up; nothing here is meant for a real-time path.
#pragma once

#include <yaml-cpp/yaml.h>

#include <array>
#include <charconv>
#include <concepts>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

namespace dozer::config {

// A configuration error. what() is the full one-line message; the parts are kept for tests
// and for tools that want to point at the spot.
class Error : public std::runtime_error {
 public:
  Error(std::string file, int line, int column, std::string path, std::string message);

  const std::string& file() const { return file_; }
  int line() const { return line_; }      // 1-based, 0 when unknown (missing file, --set)
  int column() const { return column_; }  // 1-based, 0 when unknown
  const std::string& path() const { return path_; }        // dotted key path, empty at top level
  const std::string& message() const { return message_; }  // "<path> = <value>: <expected>"

 private:
  std::string file_;
  int line_;
  int column_;
  std::string path_;
  std::string message_;
};

// ---- checks, passed after the value in Node::get / Node::require ----------------------------

// Inclusive range for an arithmetic value: min <= v <= max. Message: "out of range [min, max]".
struct Range {
  double min;
  double max;
};

// A predicate with the message shown when it fails, e.g. Check{[](double v) { return v > 0; },
// "must be > 0"}. The predicate receives the decoded value (const T&).
template <class Pred>
struct Check {
  Pred pred;
  std::string_view expected;
};
template <class Pred>
Check(Pred, const char*) -> Check<Pred>;

// Common predicates.
inline auto positive() {
  return Check{[](double v) { return v > 0; }, "must be > 0"};
}
inline auto non_negative() {
  return Check{[](double v) { return v >= 0; }, "must be >= 0"};
}
inline auto non_empty() {
  return Check{[](const auto& v) { return !v.empty(); }, "must not be empty"};
}

// A string that must be one of a fixed set. Message: "expected one of [a, b, c]".
// (For a closed set prefer an enum with config_enum_names.)
struct OneOf {
  std::vector<std::string_view> allowed;
  OneOf(std::initializer_list<std::string_view> a) : allowed(a) {}
};

// Applies the wrapped checks to every element of a sequence (std::vector, std::array, Eigen
// vector); errors name the element, e.g. `gains[2] = -1: must be >= 0`.
template <class... Checks>
struct Each {
  std::tuple<Checks...> checks;
  explicit Each(Checks... c) : checks(std::move(c)...) {}
};

// ---- enums ------------------------------------------------------------------------------------
// An enum is read by name. Declare the table once, next to the enum, as a function found by ADL:
//   enum class Mode { kOff, kStandby };
//   constexpr dozer::config::EnumNames<Mode, 2> config_enum_names(Mode) {
//     return {{{"off", Mode::kOff}, {"standby", Mode::kStandby}}};
//   }
template <class E, std::size_t N>
using EnumNames = std::array<std::pair<std::string_view, E>, N>;

template <class E>
concept NamedEnum = std::is_enum_v<E> && requires(E e) {
  config_enum_names(e);
};

// The configured name of an enum value ("?" when the table has none).
template <NamedEnum E>
constexpr std::string_view enum_name(E value) {
  for (const auto& [name, v] : config_enum_names(E{})) {
    if (v == value) return name;
  }
  return "?";
}

class Node;

// A struct is readable when `read(const Node&, T&)` is found for it (by ADL).
template <class T>
concept Readable = std::is_class_v<T> && requires(const Node& n, T& t) {
  read(n, t);
};

namespace detail {

struct Context;  // file name, overlay sources; defined in config.cpp

// One YAML value together with where it came from. Every decode error goes through fail().
class Value {
 public:
  Value(const Context* ctx, YAML::Node node, std::string path, YAML::Mark fallback_mark);

  const YAML::Node& node() const { return node_; }
  const std::string& path() const { return path_; }
  const Context* context() const { return ctx_; }
  YAML::Mark mark() const;  // the value's position, or the key's when the value has none

  // Throws Error "<file>:<l>:<c>: <path> = <value>: <expected>".
  [[noreturn]] void fail(std::string_view expected) const;
  // Throws unless the value is a scalar; `what` is e.g. "an integer" for the message.
  void expect_scalar(std::string_view what) const;
  // Throws unless the value is a sequence (of `count` elements when count >= 0).
  void expect_sequence(std::string_view what, long count = -1) const;
  Value element(std::size_t i) const;
  bool quoted() const;  // a quoted scalar ("42") is a string, never a number

 private:
  const Context* ctx_;
  YAML::Node node_;
  std::string path_;
  YAML::Mark fallback_;
};

std::string format_number(double v);
std::string join_path(std::string_view parent, std::string_view key);

void decode_bool(const Value& v, bool& out);
void decode_signed(const Value& v, std::int64_t min, std::int64_t max, std::int64_t& out);
void decode_unsigned(const Value& v, std::uint64_t max, std::uint64_t& out);
void decode_double(const Value& v, double& out);
void decode_string(const Value& v, std::string& out);

// Codec<T>: decode(const Value&, T&) and encode(const T&) -> YAML::Node. Specialize for new
// value types (dozer/config/eigen.hpp does so for Eigen vectors).
template <class T, class Enable = void>
struct Codec;

template <class T>
concept Encodable = requires(const Value& v, T& t) {
  Codec<T>::decode(v, t);
};

template <>
struct Codec<bool> {
  static void decode(const Value& v, bool& out) { decode_bool(v, out); }
  static YAML::Node encode(bool b) { return YAML::Node(b ? "true" : "false"); }
};

template <class T>
requires(std::is_integral_v<T> && !std::is_same_v<T, bool> &&
         !std::is_same_v<T, char>) struct Codec<T> {
  static void decode(const Value& v, T& out) {
    if constexpr (std::is_signed_v<T>) {
      std::int64_t x = 0;
      decode_signed(v, std::numeric_limits<T>::min(), std::numeric_limits<T>::max(), x);
      out = static_cast<T>(x);
    } else {
      std::uint64_t x = 0;
      decode_unsigned(v, std::numeric_limits<T>::max(), x);
      out = static_cast<T>(x);
    }
  }
  static YAML::Node encode(T x) { return YAML::Node(std::to_string(x)); }
};

template <std::floating_point T>
struct Codec<T> {
  static void decode(const Value& v, T& out) {
    double x = 0;
    decode_double(v, x);
    if constexpr (!std::is_same_v<T, double>) {
      if (x > static_cast<double>(std::numeric_limits<T>::max()) ||
          x < -static_cast<double>(std::numeric_limits<T>::max())) {
        if (x != std::numeric_limits<double>::infinity() &&
            x != -std::numeric_limits<double>::infinity()) {
          v.fail("out of range for a single-precision float");
        }
      }
    }
    out = static_cast<T>(x);
  }
  static YAML::Node encode(T x) { return YAML::Node(format_number(static_cast<double>(x))); }
};

template <>
struct Codec<std::string> {
  static void decode(const Value& v, std::string& out) { decode_string(v, out); }
  static YAML::Node encode(const std::string& s) { return YAML::Node(s); }
};

template <NamedEnum E>
struct Codec<E> {
  static void decode(const Value& v, E& out) {
    v.expect_scalar("a name");
    const std::string& s = v.node().Scalar();
    std::string names;
    for (const auto& [name, value] : config_enum_names(E{})) {
      if (name == s) {
        out = value;
        return;
      }
      names += names.empty() ? "" : ", ";
      names += name;
    }
    v.fail("expected one of [" + names + "]");
  }
  static YAML::Node encode(E e) { return YAML::Node(std::string(enum_name(e))); }
};

template <class T>
struct Codec<std::vector<T>> {
  static void decode(const Value& v, std::vector<T>& out) {
    v.expect_sequence("a sequence");
    std::vector<T> result(v.node().size());
    for (std::size_t i = 0; i < result.size(); ++i) {
      T x{};  // not result[i] directly: std::vector<bool> hands out proxies
      Codec<T>::decode(v.element(i), x);
      result[i] = std::move(x);
    }
    out = std::move(result);
  }
  static YAML::Node encode(const std::vector<T>& xs) {
    YAML::Node n(YAML::NodeType::Sequence);
    for (const auto& x : xs) n.push_back(Codec<T>::encode(x));
    if constexpr (std::is_arithmetic_v<T>) n.SetStyle(YAML::EmitterStyle::Flow);
    return n;
  }
};

template <class T, std::size_t N>
struct Codec<std::array<T, N>> {
  static void decode(const Value& v, std::array<T, N>& out) {
    v.expect_sequence("a sequence", static_cast<long>(N));
    std::array<T, N> result = out;
    for (std::size_t i = 0; i < N; ++i) Codec<T>::decode(v.element(i), result[i]);
    out = result;
  }
  static YAML::Node encode(const std::array<T, N>& xs) {
    YAML::Node n(YAML::NodeType::Sequence);
    for (const auto& x : xs) n.push_back(Codec<T>::encode(x));
    if constexpr (std::is_arithmetic_v<T>) n.SetStyle(YAML::EmitterStyle::Flow);
    return n;
  }
};

template <class T>
struct Codec<std::map<std::string, T>> {
  static void decode(const Value& v, std::map<std::string, T>& out);
  static YAML::Node encode(const std::map<std::string, T>& xs) {
    YAML::Node n(YAML::NodeType::Map);
    for (const auto& [k, x] : xs) n[k] = Codec<T>::encode(x);
    return n;
  }
};

template <class T>
struct Codec<std::optional<T>> {
  static void decode(const Value& v, std::optional<T>& out) {
    if (v.node().IsNull()) {
      out.reset();
      return;
    }
    T x{};
    if (out) x = *out;
    Codec<T>::decode(v, x);
    out = std::move(x);
  }
  static YAML::Node encode(const std::optional<T>& x) {
    return x ? Codec<T>::encode(*x) : YAML::Node(YAML::NodeType::Null);
  }
};

// A Readable struct is read through Node, which is defined below; the members forward to
// functions defined after it (clang 14 refuses an out-of-line member definition of this
// constrained partial specialization: "type constraint differs in template redeclaration").
template <class T>
void decode_readable(const Value& v, T& out);
template <class T>
YAML::Node encode_readable(const T& x);

template <Readable T>
struct Codec<T> {
  static void decode(const Value& v, T& out) { decode_readable(v, out); }
  static YAML::Node encode(const T& x) { return encode_readable(x); }
};

// ---- checks ----
template <class T>
void check_one(const Value& v, const T& x, const Range& r) {
  static_assert(std::is_arithmetic_v<T>,
                "Range applies to numbers; use Each{Range{..}} for sequences");
  const double d = static_cast<double>(x);
  if (!(d >= r.min && d <= r.max)) {
    v.fail("out of range [" + format_number(r.min) + ", " + format_number(r.max) + "]");
  }
}
template <class T, class Pred>
void check_one(const Value& v, const T& x, const Check<Pred>& c) {
  if (!c.pred(x)) v.fail(std::string(c.expected));
}
template <class T>
void check_one(const Value& v, const T& x, const OneOf& c) {
  static_assert(std::is_same_v<T, std::string>, "OneOf applies to std::string");
  std::string names;
  for (const auto& a : c.allowed) {
    if (a == x) return;
    names += names.empty() ? "" : ", ";
    names += a;
  }
  v.fail("expected one of [" + names + "]");
}
template <class T, class C>
void apply_check(const Value& v, const T& x, const C& c);
template <class T, class... Checks>
void check_one(const Value& v, const T& xs, const Each<Checks...>& each) {
  std::size_t i = 0;
  for (const auto& x : xs) {
    const Value e = v.element(i++);
    std::apply([&](const auto&... c) { (apply_check(e, x, c), ...); }, each.checks);
  }
}
template <class T>
struct IsOptional : std::false_type {};
template <class T>
struct IsOptional<std::optional<T>> : std::true_type {};
// Checks on a std::optional apply to its value when it has one.
template <class T, class C>
void apply_check(const Value& v, const T& x, const C& c) {
  if constexpr (IsOptional<T>::value) {
    if (x) apply_check(v, *x, c);
  } else {
    check_one(v, x, c);
  }
}

}  // namespace detail

// A YAML map being read into a struct (or, for to_yaml, written from one). Read functions
// receive it as `const Node&` and call get/require once per member.
class Node {
 public:
  // Reads `key` into `value` if the key is present; otherwise `value` keeps its default.
  template <class T, class... Checks>
  void get(std::string_view key, T& value, const Checks&... checks) const {
    access(key, value, false, checks...);
  }
  // Like get, but a missing key is an error ("missing required key").
  template <class T, class... Checks>
  void require(std::string_view key, T& value, const Checks&... checks) const {
    access(key, value, true, checks...);
  }
  // Whether the key is present in the file (does not count as reading it). False when writing.
  bool has(std::string_view key) const;
  // Throws an Error located at `key` (or at this map when the key is absent), for checks
  // across members: n.expect(c.eps_plus < c.eps_minus, "eps_plus", "must be < eps_minus").
  [[noreturn]] void fail(std::string_view key, std::string_view expected) const;
  void expect(bool ok, std::string_view key, std::string_view expected) const {
    if (!ok && !writing()) fail(key, expected);
  }
  // True inside to_yaml: get/require then emit the value instead of reading it.
  bool writing() const { return out_ != nullptr; }
  const std::string& path() const { return path_; }

  // Used by the library: a map node for reading (throws unless `v` is a map, null or absent),
  // and the unknown-key check after the read function returned.
  static Node reading(const detail::Value& v);
  static Node absent(const detail::Context* ctx, std::string path, YAML::Mark mark);
  static Node writer(YAML::Node* out);
  void finish() const;

 private:
  Node() = default;
  std::optional<detail::Value> find(std::string_view key) const;  // records `key` as asked

  template <class T, class... Checks>
  void access(std::string_view key, T& value, bool required, const Checks&... checks) const {
    static_assert(detail::Encodable<T>,
                  "no config codec for this type: give the struct a read(const Node&, T&) "
                  "function, an enum a config_enum_names table, or specialize detail::Codec");
    if (writing()) {
      (*out_)[std::string(key)] = detail::Codec<T>::encode(value);
      return;
    }
    const std::optional<detail::Value> v = find(key);
    if (!v) {
      if (required) fail(key, "missing required key");
      if constexpr (Readable<T>) {
        // Absent nested struct: defaults kept, but its own required keys are still required.
        const Node child = absent(ctx_, detail::join_path(path_, key), mark_);
        read(child, value);
      }
      return;
    }
    detail::Codec<T>::decode(*v, value);
    (detail::apply_check(*v, value, checks), ...);
  }

  const detail::Context* ctx_ = nullptr;
  YAML::Node map_;  // the map being read; null when absent
  std::string path_;
  YAML::Mark mark_;
  YAML::Node* out_ = nullptr;  // set when writing
  mutable std::vector<std::string> asked_;
};

namespace detail {

template <class T>
void decode_readable(const Value& v, T& out) {
  const Node n = Node::reading(v);
  read(n, out);
  n.finish();
}

template <class T>
YAML::Node encode_readable(const T& x) {
  YAML::Node out(YAML::NodeType::Map);
  T copy = x;  // read functions take T&; writing never modifies it
  const Node n = Node::writer(&out);
  read(n, copy);
  return out;
}

// A map with free-form keys: each entry is checked against T, paths are `parent.key`.
std::vector<std::pair<std::string, Value>> map_entries(const Value& v);

template <class T>
void Codec<std::map<std::string, T>>::decode(const Value& v, std::map<std::string, T>& out) {
  std::map<std::string, T> result;
  for (const auto& [key, value] : map_entries(v)) Codec<T>::decode(value, result[key]);
  out = std::move(result);
}

// Parses and merges the sources; the returned root value owns the context.
struct Document {
  std::shared_ptr<Context> context;
  YAML::Node root;
  Value value() const;
};
Document parse_file(const std::filesystem::path& path);
Document parse_string(std::string_view yaml, std::string_view name);
void apply_overlay_file(Document& doc, const std::filesystem::path& path);
// `option` names the assignment in error messages: "--set key=value"; any other option (a
// program with several, e.g. "--control-set") also names the document's file:
// "config/control.yaml (--control-set key=value)".
void apply_set(Document& doc, std::string_view assignment, std::string_view option = "--set");
std::string dump(const YAML::Node& node);

}  // namespace detail

// Extra sources applied on top of the main file, in order: whole files merged map by map
// (a later scalar or sequence replaces the earlier one), then `key.path=value` assignments as
// given to a `--set` command-line option (value in YAML syntax: 7, true, [1, 2, 3], text).
// Errors in an overlaid value name the overlay file or the `--set` argument.
struct Overrides {
  std::vector<std::filesystem::path> files = {};
  std::vector<std::string> set = {};
  // The command-line option the `set` entries came from, as error messages name them. A program
  // with one set option keeps "--set"; one with several (dozer-sim --in-process: --control-set,
  // --mapping-set, --scenario-set) names its own, and the messages then name the file too, e.g.
  // "config/control.yaml (--control-set control.blade.kf=1): control.blade.kf = 1: unknown key".
  std::string set_option = "--set";
};

// Reads `value` from the document (unknown keys, type and range errors throw Error).
template <Readable T>
void read_document(const detail::Document& doc, T& value) {
  detail::Codec<T>::decode(doc.value(), value);
}

// Loads a file into a default-constructed T. Throws Error for a missing or unreadable file,
// a YAML syntax error, and every validation failure.
template <Readable T>
T load_file(const std::filesystem::path& path, const Overrides& overrides = {}) {
  detail::Document doc = detail::parse_file(path);
  for (const auto& f : overrides.files) detail::apply_overlay_file(doc, f);
  for (const auto& s : overrides.set) detail::apply_set(doc, s, overrides.set_option);
  T value{};
  read_document(doc, value);
  return value;
}

// Loads YAML text; `name` stands for the file name in error messages.
template <Readable T>
T load_string(std::string_view yaml, std::string_view name = "<string>") {
  const detail::Document doc = detail::parse_string(yaml, name);
  T value{};
  read_document(doc, value);
  return value;
}

// Writes a struct as YAML using its read function (every key, defaults included), e.g. for a
// `--print-config` option. load_string(to_yaml(c)) gives back c.
template <Readable T>
std::string to_yaml(const T& value) {
  return detail::dump(detail::Codec<T>::encode(value));
}

}  // namespace dozer::config
