// Non-template parts of dozer::config: scalar parsing, error locations and messages, file
// loading and overlays.
#include "dozer/config/config.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include <yaml-cpp/eventhandler.h>

namespace dozer::config {

namespace {

std::string location(std::string_view file, int line, int column) {
  std::string s(file);
  if (line > 0) s += ":" + std::to_string(line) + ":" + std::to_string(column);
  return s;
}

}  // namespace

Error::Error(std::string file, int line, int column, std::string path, std::string message)
    : std::runtime_error(location(file, line, column) + ": " + message),
      file_(std::move(file)),
      line_(line),
      column_(column),
      path_(std::move(path)),
      message_(std::move(message)) {}

namespace detail {

// Where values came from: the main file, and overlays (files or --set arguments) that
// replaced the subtree at a key path. The last matching overlay wins.
struct Context {
  struct Source {
    std::string prefix;  // dotted key path the overlay replaced
    std::string name;    // file name or "--set key=value"
    bool has_marks;      // false for --set: line/column would be inside the argument
  };
  std::string file;
  std::vector<Source> overlays;

  // The source of the value at `path`: (name, whether its marks are lines in that name).
  std::pair<std::string_view, bool> source_for(std::string_view path) const {
    for (auto it = overlays.rbegin(); it != overlays.rend(); ++it) {
      const std::string& p = it->prefix;
      if (path.size() >= p.size() && path.substr(0, p.size()) == p &&
          (path.size() == p.size() || path[p.size()] == '.' || path[p.size()] == '[')) {
        return {it->name, it->has_marks};
      }
    }
    return {file, true};
  }
};

namespace {

bool valid(const YAML::Mark& m) {
  return m.line >= 0 && m.column >= 0;
}

[[noreturn]] void throw_at(const Context* ctx,
                           std::string_view path,
                           const YAML::Mark& mark,
                           std::string message) {
  const auto [name, has_marks] =
      ctx ? ctx->source_for(path) : std::pair<std::string_view, bool>{"<to_yaml>", false};
  int line = 0;
  int column = 0;
  if (has_marks && valid(mark)) {
    line = mark.line + 1;
    column = mark.column + 1;
  }
  throw Error(std::string(name), line, column, std::string(path), std::move(message));
}

std::string path_or_top(std::string_view path) {
  return path.empty() ? std::string("top level") : std::string(path);
}

std::string kind_name(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Map:
      return "a map";
    case YAML::NodeType::Sequence:
      return "a sequence";
    case YAML::NodeType::Null:
      return "null";
    default:
      return "a scalar";
  }
}

// A value as shown in a message: scalars as written (quoted when they were quoted or would be
// unreadable bare), containers abbreviated, and never more than one line.
std::string display(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null:
      return "null";
    case YAML::NodeType::Map:
      return "{...}";
    case YAML::NodeType::Sequence:
      return "[...]";
    default:
      break;
  }
  const std::string& s = n.Scalar();
  const bool quoted = n.Tag() == "!";
  bool plain = !quoted && !s.empty() && s.front() != ' ' && s.back() != ' ';
  for (char c : s) {
    if (static_cast<unsigned char>(c) < 0x20 || c == '"') plain = false;
  }
  std::string shown = s.size() > 60 ? s.substr(0, 57) + "..." : s;
  if (plain) return shown;
  std::string out = "\"";
  for (char c : shown) {
    switch (c) {
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          out += "?";
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string unknown_key_message(std::string_view key, const std::vector<std::string>& known) {
  std::string best;
  std::size_t best_d = 3;  // suggest only near misses (case, a typo or two)
  for (const auto& k : known) {
    const std::size_t d = edit_distance(lower(key), lower(k));
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  std::string msg = "unknown key";
  if (!best.empty()) msg += " (did you mean '" + best + "'?)";
  if (!known.empty()) {
    std::vector<std::string> sorted = known;
    std::sort(sorted.begin(), sorted.end());
    msg += "; known keys: ";
    for (std::size_t i = 0; i < sorted.size(); ++i) msg += (i ? ", " : "") + sorted[i];
  }
  return msg;
}

// Checks a map's keys (scalars, no duplicates); throws at the first offender.
void check_keys(const Context* ctx, std::string_view path, const YAML::Node& map) {
  std::vector<std::pair<std::string, int>> seen;
  for (const auto& kv : map) {
    const YAML::Node& k = kv.first;
    if (!k.IsScalar()) {
      throw_at(ctx, path, k.Mark(),
               path_or_top(path) + ": map keys must be scalars, got " + kind_name(k));
    }
    const std::string child = join_path(path, k.Scalar());
    for (const auto& [name, line] : seen) {
      if (name == k.Scalar()) {
        throw_at(ctx, child, k.Mark(),
                 child + ": duplicate key (first on line " + std::to_string(line + 1) + ")");
      }
    }
    seen.emplace_back(k.Scalar(), k.Mark().line);
  }
}

bool all_digits(std::string_view s, int base) {
  if (s.empty()) return false;
  for (char c : s) {
    const bool ok = base == 16 ? std::isxdigit(static_cast<unsigned char>(c)) != 0
                               : std::isdigit(static_cast<unsigned char>(c)) != 0;
    if (!ok) return false;
  }
  return true;
}

// Parses the magnitude of a YAML 1.2 core-schema integer (decimal or 0x hex, no sign).
bool parse_magnitude(std::string_view s, std::uint64_t& out, bool& overflow) {
  int base = 10;
  if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) {
    base = 16;
    s.remove_prefix(2);
  }
  if (!all_digits(s, base)) return false;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out, base);
  overflow = ec == std::errc::result_out_of_range;
  return ptr == s.data() + s.size() || overflow;
}

}  // namespace

std::string format_number(double v) {
  if (v != v) return ".nan";
  if (v == std::numeric_limits<double>::infinity()) return ".inf";
  if (v == -std::numeric_limits<double>::infinity()) return "-.inf";
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, res.ptr);
}

std::string join_path(std::string_view parent, std::string_view key) {
  if (parent.empty()) return std::string(key);
  std::string s(parent);
  s += '.';
  s += key;
  return s;
}

// ---- Value ----

Value::Value(const Context* ctx, YAML::Node node, std::string path, YAML::Mark fallback_mark)
    : ctx_(ctx), node_(std::move(node)), path_(std::move(path)), fallback_(fallback_mark) {}

YAML::Mark Value::mark() const {
  // A null value (`key:` with nothing after it) has the position of whatever follows it.
  if (!node_.IsNull() && valid(node_.Mark())) return node_.Mark();
  return fallback_;
}

void Value::fail(std::string_view expected) const {
  std::string msg = path_or_top(path_);
  if (!path_.empty()) msg += " = " + display(node_);
  msg += ": ";
  msg += expected;
  throw_at(ctx_, path_, mark(), std::move(msg));
}

void Value::expect_scalar(std::string_view what) const {
  if (!node_.IsScalar()) fail("expected " + std::string(what) + ", got " + kind_name(node_));
}

void Value::expect_sequence(std::string_view what, long count) const {
  const std::string expected =
      count >= 0 ? std::string(what) + " of " + std::to_string(count) + " elements"
                 : std::string(what);
  if (!node_.IsSequence()) fail("expected " + expected + ", got " + kind_name(node_));
  if (count >= 0 && node_.size() != static_cast<std::size_t>(count)) {
    fail("expected " + expected + ", got " + std::to_string(node_.size()));
  }
}

Value Value::element(std::size_t i) const {
  const YAML::Node& seq = node_;
  return Value(ctx_, seq[i], path_ + "[" + std::to_string(i) + "]", mark());
}

bool Value::quoted() const {
  return node_.IsScalar() && node_.Tag() == "!";
}

// ---- scalars ----

void decode_bool(const Value& v, bool& out) {
  v.expect_scalar("true or false");
  const std::string& s = v.node().Scalar();
  if (!v.quoted()) {
    if (s == "true" || s == "True" || s == "TRUE") {
      out = true;
      return;
    }
    if (s == "false" || s == "False" || s == "FALSE") {
      out = false;
      return;
    }
  }
  v.fail("expected true or false");
}

void decode_signed(const Value& v, std::int64_t min, std::int64_t max, std::int64_t& out) {
  const std::string range = "[" + std::to_string(min) + ", " + std::to_string(max) + "]";
  v.expect_scalar("an integer");
  if (v.quoted()) v.fail("expected an integer, got a string");
  std::string_view s = v.node().Scalar();
  bool negative = false;
  if (!s.empty() && (s[0] == '-' || s[0] == '+')) {
    negative = s[0] == '-';
    s.remove_prefix(1);
  }
  std::uint64_t magnitude = 0;
  bool overflow = false;
  if (!parse_magnitude(s, magnitude, overflow)) v.fail("expected an integer");
  const std::uint64_t limit =
      negative ? static_cast<std::uint64_t>(-(min + 1)) + 1 : static_cast<std::uint64_t>(max);
  if (overflow || magnitude > limit) v.fail("expected an integer in " + range);
  if (negative) {
    out = magnitude == 0 ? 0 : -static_cast<std::int64_t>(magnitude - 1) - 1;
  } else {
    out = static_cast<std::int64_t>(magnitude);
  }
}

void decode_unsigned(const Value& v, std::uint64_t max, std::uint64_t& out) {
  v.expect_scalar("an integer");
  if (v.quoted()) v.fail("expected an integer, got a string");
  std::string_view s = v.node().Scalar();
  if (!s.empty() && s[0] == '-') v.fail("expected a non-negative integer");
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  std::uint64_t x = 0;
  bool overflow = false;
  if (!parse_magnitude(s, x, overflow)) v.fail("expected an integer");
  if (overflow || x > max) v.fail("expected an integer in [0, " + std::to_string(max) + "]");
  out = x;
}

void decode_double(const Value& v, double& out) {
  v.expect_scalar("a number");
  if (v.quoted()) v.fail("expected a number, got a string");
  std::string_view s = v.node().Scalar();
  bool negative = false;
  std::string_view body = s;
  if (!body.empty() && (body[0] == '-' || body[0] == '+')) {
    negative = body[0] == '-';
    body.remove_prefix(1);
  }
  if (body == ".inf" || body == ".Inf" || body == ".INF") {
    out = negative ? -std::numeric_limits<double>::infinity()
                   : std::numeric_limits<double>::infinity();
    return;
  }
  if (body == ".nan" || body == ".NaN" || body == ".NAN") v.fail("expected a number, not NaN");
  // YAML 1.2 core schema: [-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?
  std::size_t i = 0;
  std::size_t digits = 0;
  while (i < body.size() && std::isdigit(static_cast<unsigned char>(body[i]))) ++i, ++digits;
  if (i < body.size() && body[i] == '.') {
    ++i;
    while (i < body.size() && std::isdigit(static_cast<unsigned char>(body[i]))) ++i, ++digits;
  }
  bool ok = digits > 0;
  if (ok && i < body.size() && (body[i] == 'e' || body[i] == 'E')) {
    ++i;
    if (i < body.size() && (body[i] == '+' || body[i] == '-')) ++i;
    std::size_t exp_digits = 0;
    while (i < body.size() && std::isdigit(static_cast<unsigned char>(body[i]))) {
      ++i, ++exp_digits;
    }
    ok = exp_digits > 0;
  }
  if (!ok || i != body.size()) v.fail("expected a number");
  std::string text(body);
  if (text.back() == '.') text.pop_back();  // "5." is a valid YAML float
  if (text.front() == '.') text.insert(text.begin(), '0');
  double x = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), x);
  if (ec == std::errc::result_out_of_range) v.fail("out of range for a double");
  if (ec != std::errc() || ptr != text.data() + text.size()) v.fail("expected a number");
  out = negative ? -x : x;
}

void decode_string(const Value& v, std::string& out) {
  v.expect_scalar("a string");
  out = v.node().Scalar();
}

std::vector<std::pair<std::string, Value>> map_entries(const Value& v) {
  std::vector<std::pair<std::string, Value>> out;
  if (v.node().IsNull()) return out;
  if (!v.node().IsMap()) v.fail("expected a map, got " + kind_name(v.node()));
  check_keys(v.context(), v.path(), v.node());
  for (const auto& kv : v.node()) {
    out.emplace_back(
        kv.first.Scalar(),
        Value(v.context(), kv.second, join_path(v.path(), kv.first.Scalar()), kv.first.Mark()));
  }
  return out;
}

// ---- documents ----

Value Document::value() const {
  return Value(context.get(), root, "", YAML::Mark());
}

namespace {

// Config files are a few kB; anything near this is not one (and yaml-cpp's memory grows with
// the input: bounded before it is parsed).
constexpr std::size_t kMaxConfigBytes = std::size_t{1} << 20;

// Counts a document's events only to find where it starts and where its first node is.
class DocumentMarks : public YAML::EventHandler {
 public:
  YAML::Mark start, first_node;
  bool has_node = false;
  void OnDocumentStart(const YAML::Mark& m) override { start = m; }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& m, YAML::anchor_t) override { node(m); }
  void OnAlias(const YAML::Mark& m, YAML::anchor_t) override { node(m); }
  void OnScalar(const YAML::Mark& m, const std::string&, YAML::anchor_t,
                const std::string&) override {
    node(m);
  }
  void OnSequenceStart(const YAML::Mark& m, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    node(m);
  }
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark& m, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {
    node(m);
  }
  void OnMapEnd() override {}

 private:
  void node(const YAML::Mark& m) {
    if (!has_node) first_node = m;
    has_node = true;
  }
};

[[noreturn]] void syntax_error(const std::string& name, const YAML::Exception& e) {
  const int line = valid(e.mark) ? e.mark.line + 1 : 0;
  const int column = valid(e.mark) ? e.mark.column + 1 : 0;
  throw Error(name, line, column, "", "YAML syntax error: " + e.msg);
}

// The one document of `text`. Not YAML::LoadAll: yaml-cpp 0.7 returns an empty document for a
// `,` where a document should start without consuming it, so LoadAll never ends (and its
// vector of documents grows without bound: issue 13). The documents are walked here with the
// event parser instead, and a document that starts where the previous one started is the
// parser standing still: a syntax error at that place.
YAML::Node parse_text(const std::string& text, const std::string& name) {
  if (text.size() > kMaxConfigBytes) {
    throw Error(name, 0, 0, "",
                "config text of " + std::to_string(text.size()) + " bytes: more than " +
                    std::to_string(kMaxConfigBytes));
  }
  std::size_t documents = 0;
  YAML::Mark second;
  try {
    std::istringstream in(text);
    YAML::Parser parser(in);
    bool have_previous = false;
    YAML::Mark previous;
    for (;;) {
      DocumentMarks marks;
      if (!parser.HandleNextDocument(marks)) break;
      if (have_previous && marks.start.pos == previous.pos) {
        const char c = static_cast<std::size_t>(marks.start.pos) < text.size()
                           ? text[static_cast<std::size_t>(marks.start.pos)]
                           : ' ';
        throw Error(name, marks.start.line + 1, marks.start.column + 1, "",
                    std::string("YAML syntax error: unexpected '") + c + "'");
      }
      ++documents;
      if (documents == 2) second = marks.has_node ? marks.first_node : marks.start;
      have_previous = true;
      previous = marks.start;
    }
  } catch (const YAML::Exception& e) {
    syntax_error(name, e);
  }
  if (documents > 1) {
    throw Error(name, valid(second) ? second.line + 1 : 0, valid(second) ? second.column + 1 : 0,
                "", "expected one YAML document, found " + std::to_string(documents));
  }
  if (documents == 0) return YAML::Node(YAML::NodeType::Null);
  try {
    return YAML::Load(text);  // the first (and only) document
  } catch (const YAML::Exception& e) {
    syntax_error(name, e);
  }
}

std::string read_text(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw Error(name, 0, 0, "", "cannot read config file: is a directory");
  }
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int err = errno;
    throw Error(
        name, 0, 0, "",
        "cannot read config file: " + std::string(err ? std::strerror(err) : "cannot open"));
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw Error(name, 0, 0, "", "cannot read config file: read error");
  return ss.str();
}

// Merges `over` into `base` key by key; a scalar or sequence in `over` replaces what was there.
void merge(YAML::Node base,
           const YAML::Node& over,
           const std::string& path,
           Context& ctx,
           const std::string& source) {
  check_keys(&ctx, path, over);
  for (const auto& kv : over) {
    const std::string key = kv.first.Scalar();
    const std::string child = join_path(path, key);
    YAML::Node existing;
    for (const auto& b : base) {
      if (b.first.IsScalar() && b.first.Scalar() == key) existing.reset(b.second);
    }
    if (existing.IsDefined() && existing.IsMap() && kv.second.IsMap()) {
      merge(existing, kv.second, child, ctx, source);
    } else {
      base[key] = kv.second;
      ctx.overlays.push_back({child, source, true});
    }
  }
}

}  // namespace

Document parse_file(const std::filesystem::path& path) {
  Document doc;
  doc.context = std::make_shared<Context>();
  doc.context->file = path.string();
  doc.root = parse_text(read_text(path), doc.context->file);
  return doc;
}

Document parse_string(std::string_view yaml, std::string_view name) {
  Document doc;
  doc.context = std::make_shared<Context>();
  doc.context->file = std::string(name);
  doc.root = parse_text(std::string(yaml), doc.context->file);
  return doc;
}

void apply_overlay_file(Document& doc, const std::filesystem::path& path) {
  const std::string name = path.string();
  const YAML::Node over = parse_text(read_text(path), name);
  if (over.IsNull()) return;
  if (!over.IsMap()) {
    const YAML::Mark m = over.Mark();
    throw Error(name, m.line + 1, m.column + 1, "",
                "top level: expected a map, got " + kind_name(over));
  }
  if (doc.root.IsNull()) doc.root.reset(YAML::Node(YAML::NodeType::Map));
  if (!doc.root.IsMap()) return;  // reading the document reports the bad top level
  merge(doc.root, over, "", *doc.context, name);
}

void apply_set(Document& doc, std::string_view assignment, std::string_view option) {
  const std::string name = option == "--set"
                               ? "--set " + std::string(assignment)
                               : doc.context->file + " (" + std::string(option) + " " + std::string(assignment) + ")";
  const std::size_t eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    throw Error(name, 0, 0, "", "expected key.path=value");
  }
  const std::string path(assignment.substr(0, eq));
  std::vector<std::string> keys;
  for (std::size_t start = 0;;) {
    const std::size_t dot = path.find('.', start);
    keys.push_back(path.substr(start, dot - start));
    if (keys.back().empty()) throw Error(name, 0, 0, "", "empty key in '" + path + "'");
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  YAML::Node value;
  try {
    value = YAML::Load(std::string(assignment.substr(eq + 1)));
  } catch (const YAML::Exception& e) {
    throw Error(name, 0, 0, path, path + ": YAML syntax error in value: " + e.msg);
  }
  if (doc.root.IsNull()) doc.root.reset(YAML::Node(YAML::NodeType::Map));
  if (!doc.root.IsMap()) throw Error(name, 0, 0, "", "top level of the config is not a map");
  YAML::Node node;
  node.reset(doc.root);
  std::string prefix;
  for (std::size_t i = 0; i + 1 < keys.size(); ++i) {
    prefix = join_path(prefix, keys[i]);
    YAML::Node child;
    for (const auto& kv : node) {
      if (kv.first.IsScalar() && kv.first.Scalar() == keys[i]) child.reset(kv.second);
    }
    if (!child.IsDefined() || child.IsNull()) {
      node[keys[i]] = YAML::Node(YAML::NodeType::Map);
      child.reset(node[keys[i]]);
    } else if (!child.IsMap()) {
      throw Error(name, 0, 0, prefix, prefix + ": is " + kind_name(child) + ", not a map");
    }
    node.reset(child);
  }
  node[keys.back()] = value;
  doc.context->overlays.push_back({path, name, false});
}

std::string dump(const YAML::Node& node) {
  YAML::Emitter out;
  out << node;
  return std::string(out.c_str()) + "\n";
}

}  // namespace detail

// ---- Node ----

Node Node::reading(const detail::Value& v) {
  Node n;
  n.ctx_ = v.context();
  n.path_ = v.path();
  n.mark_ = v.mark();
  if (v.node().IsNull()) return n;
  if (!v.node().IsMap()) {
    v.fail("expected a map, got " + detail::kind_name(v.node()));
  }
  detail::check_keys(n.ctx_, n.path_, v.node());
  n.map_ = v.node();
  return n;
}

Node Node::absent(const detail::Context* ctx, std::string path, YAML::Mark mark) {
  Node n;
  n.ctx_ = ctx;
  n.path_ = std::move(path);
  n.mark_ = mark;
  return n;
}

Node Node::writer(YAML::Node* out) {
  Node n;
  n.out_ = out;
  return n;
}

std::optional<detail::Value> Node::find(std::string_view key) const {
  if (std::find(asked_.begin(), asked_.end(), key) == asked_.end()) asked_.emplace_back(key);
  if (!map_.IsDefined() || !map_.IsMap()) return std::nullopt;
  for (const auto& kv : map_) {
    if (kv.first.Scalar() == key) {
      const YAML::Mark key_mark = kv.first.Mark();
      return detail::Value(ctx_, kv.second, detail::join_path(path_, key),
                           detail::valid(key_mark) ? key_mark : kv.second.Mark());
    }
  }
  return std::nullopt;
}

bool Node::has(std::string_view key) const {
  if (writing() || !map_.IsDefined() || !map_.IsMap()) return false;
  for (const auto& kv : map_) {
    if (kv.first.Scalar() == key) return true;
  }
  return false;
}

void Node::fail(std::string_view key, std::string_view expected) const {
  if (!writing()) {
    if (const auto v = find(key)) v->fail(expected);
  }
  const std::string path = detail::join_path(path_, key);
  detail::throw_at(writing() ? nullptr : ctx_, path, mark_, path + ": " + std::string(expected));
}

void Node::finish() const {
  if (writing() || !map_.IsDefined() || !map_.IsMap()) return;
  for (const auto& kv : map_) {
    const std::string& key = kv.first.Scalar();
    if (std::find(asked_.begin(), asked_.end(), key) != asked_.end()) continue;
    const std::string path = detail::join_path(path_, key);
    const YAML::Mark m = detail::valid(kv.first.Mark()) ? kv.first.Mark() : kv.second.Mark();
    detail::throw_at(ctx_, path, m, path + ": " + detail::unknown_key_message(key, asked_));
  }
}

}  // namespace dozer::config
