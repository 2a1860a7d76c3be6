#include "dozer/can/dbc.hpp"

#include <cctype>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace dozer::can::dbc {
namespace {

/// Tokenizer over the whole file: identifiers/numbers, quoted strings, and single punctuation
/// characters (: ; | @ ( ) [ ] ,). Tracks line numbers for error messages.
class Lexer {
 public:
  explicit Lexer(std::string_view text) : text_(text) {}

  struct Token {
    std::string text;
    bool quoted = false;
    int line = 0;
  };

  bool at_end() {
    skip_space();
    return pos_ >= text_.size();
  }

  Token next() {
    skip_space();
    Token t;
    t.line = line_;
    if (pos_ >= text_.size()) fail("unexpected end of file");
    const char c = text_[pos_];
    if (c == '"') {
      ++pos_;
      while (pos_ < text_.size() && text_[pos_] != '"') {
        if (text_[pos_] == '\n') ++line_;
        if (text_[pos_] == '\\' && pos_ + 1 < text_.size()) ++pos_;
        t.text += text_[pos_++];
      }
      if (pos_ >= text_.size()) fail("unterminated string");
      ++pos_;
      t.quoted = true;
      return t;
    }
    if (std::string_view(":;|@()[],").find(c) != std::string_view::npos) {
      ++pos_;
      t.text = std::string(1, c);
      return t;
    }
    while (pos_ < text_.size() && !std::isspace(static_cast<unsigned char>(text_[pos_])) &&
           std::string_view(":;|@()[],\"").find(text_[pos_]) == std::string_view::npos) {
      t.text += text_[pos_++];
    }
    // "1+" / "1-" after '@' arrive as one token; the caller splits them.
    return t;
  }

  Token peek() {
    const std::size_t p = pos_;
    const int l = line_;
    Token t = next();
    pos_ = p;
    line_ = l;
    return t;
  }

  void expect(std::string_view s) {
    const Token t = next();
    if (t.text != s) fail("expected '" + std::string(s) + "', got '" + t.text + "'");
  }

  /// Skips to the end of the current statement (the next ';' outside quotes), or of the line
  /// for statements without one (NS_ block entries, BS_).
  void skip_statement() {
    while (!at_end()) {
      if (next().text == ";") return;
    }
  }

  /// Skips the rest of the current line.
  void skip_line() {
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
  }

  /// True when the next token starts a new line (used for blocks without terminators).
  bool next_on_new_line() {
    std::size_t p = pos_;
    while (p < text_.size() && std::isspace(static_cast<unsigned char>(text_[p]))) {
      if (text_[p] == '\n') return true;
      ++p;
    }
    return false;
  }

  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("DBC line " + std::to_string(line_) + ": " + what);
  }

 private:
  void skip_space() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '\n') {
        ++line_;
        ++pos_;
      } else if (std::isspace(static_cast<unsigned char>(c))) {
        ++pos_;
      } else if (c == '/' && pos_ + 1 < text_.size() && text_[pos_ + 1] == '/') {
        while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
      } else {
        break;
      }
    }
  }

  std::string_view text_;
  std::size_t pos_ = 0;
  int line_ = 1;
};

double to_double(const Lexer& lx, const std::string& s) {
  try {
    std::size_t used = 0;
    const double v = std::stod(s, &used);
    if (used != s.size()) throw std::invalid_argument(s);
    return v;
  } catch (const std::exception&) {
    lx.fail("bad number '" + s + "'");
  }
}

int64_t to_int(const Lexer& lx, const std::string& s) {
  try {
    std::size_t used = 0;
    const long long v = std::stoll(s, &used, 10);
    if (used != s.size()) throw std::invalid_argument(s);
    return v;
  } catch (const std::exception&) {
    lx.fail("bad integer '" + s + "'");
  }
}

Message* find_by_dbc_id(Database& db, uint32_t id) {
  for (Message& m : db.messages) {
    if (m.dbc_id == id) return &m;
  }
  return nullptr;
}

Signal* find_signal(Message& m, const std::string& name) {
  for (Signal& s : m.signals) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

Signal parse_signal(Lexer& lx) {
  Signal s;
  s.name = lx.next().text;
  if (lx.peek().text != ":") lx.fail("multiplexed signal '" + s.name + "' not supported");
  lx.expect(":");
  s.start_bit = static_cast<int>(to_int(lx, lx.next().text));
  lx.expect("|");
  s.length = static_cast<int>(to_int(lx, lx.next().text));
  lx.expect("@");
  const std::string order_sign = lx.next().text;  // "1+", "0-", ...
  if (order_sign.size() != 2 || (order_sign[0] != '0' && order_sign[0] != '1') ||
      (order_sign[1] != '+' && order_sign[1] != '-')) {
    lx.fail("bad byte order/sign '" + order_sign + "'");
  }
  s.little_endian = order_sign[0] == '1';
  s.is_signed = order_sign[1] == '-';
  lx.expect("(");
  s.factor = to_double(lx, lx.next().text);
  lx.expect(",");
  s.offset = to_double(lx, lx.next().text);
  lx.expect(")");
  lx.expect("[");
  s.min = to_double(lx, lx.next().text);
  lx.expect("|");
  s.max = to_double(lx, lx.next().text);
  lx.expect("]");
  const Lexer::Token unit = lx.next();
  if (!unit.quoted) lx.fail("expected quoted unit for signal '" + s.name + "'");
  s.unit = unit.text;
  // Receivers: comma-separated names up to the end of the line.
  while (!lx.next_on_new_line() && !lx.at_end()) {
    Lexer::Token t = lx.next();
    if (t.quoted || t.text.size() != 1 || t.text[0] != ',')
      s.receivers.push_back(std::move(t.text));
  }
  return s;
}

}  // namespace

const Signal* Message::signal(std::string_view n) const {
  for (const Signal& s : signals) {
    if (s.name == n) return &s;
  }
  return nullptr;
}

const Message* Database::message(std::string_view name) const {
  for (const Message& m : messages) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

const Message* Database::message_by_can_id(uint32_t can_id) const {
  for (const Message& m : messages) {
    if (m.can_id() == can_id) return &m;
  }
  return nullptr;
}

Database parse(std::string_view text) {
  Database db;
  Lexer lx(text);
  while (!lx.at_end()) {
    const Lexer::Token kw = lx.next();
    if (kw.text == "VERSION") {
      db.version = lx.next().text;
    } else if (kw.text == "NS_") {
      lx.expect(":");
      // The NS_ block lists keywords one per line; it ends at the first line that starts with
      // a keyword we handle.
      while (!lx.at_end()) {
        const std::string t = lx.peek().text;
        if (t == "BS_" || t == "BU_" || t == "BO_") break;
        lx.next();
      }
    } else if (kw.text == "BS_") {
      lx.expect(":");
      lx.skip_line();
    } else if (kw.text == "BU_") {
      lx.expect(":");
      while (!lx.next_on_new_line() && !lx.at_end()) db.nodes.push_back(lx.next().text);
    } else if (kw.text == "BO_") {
      Message m;
      m.dbc_id = static_cast<uint32_t>(to_int(lx, lx.next().text));
      m.name = lx.next().text;
      lx.expect(":");
      m.dlc = static_cast<int>(to_int(lx, lx.next().text));
      m.sender = lx.next().text;
      while (!lx.at_end() && lx.peek().text == "SG_") {
        lx.next();
        m.signals.push_back(parse_signal(lx));
      }
      db.messages.push_back(std::move(m));
    } else if (kw.text == "CM_") {
      const Lexer::Token what = lx.next();
      if (what.quoted) {
        lx.expect(";");
      } else if (what.text == "BO_") {
        const auto id = static_cast<uint32_t>(to_int(lx, lx.next().text));
        Message* m = find_by_dbc_id(db, id);
        if (m == nullptr) lx.fail("CM_ BO_ for unknown message " + std::to_string(id));
        m->comment = lx.next().text;
        lx.expect(";");
      } else if (what.text == "SG_") {
        const auto id = static_cast<uint32_t>(to_int(lx, lx.next().text));
        const std::string name = lx.next().text;
        Message* m = find_by_dbc_id(db, id);
        Signal* s = m ? find_signal(*m, name) : nullptr;
        if (s == nullptr) lx.fail("CM_ SG_ for unknown signal " + name);
        s->comment = lx.next().text;
        lx.expect(";");
      } else if (what.text == "BU_") {
        const std::string node = lx.next().text;
        db.node_comments[node] = lx.next().text;
        lx.expect(";");
      } else {
        lx.skip_statement();
      }
    } else if (kw.text == "BA_DEF_DEF_") {
      const std::string name = lx.next().text;
      db.attribute_defaults[name] = lx.next().text;
      lx.expect(";");
    } else if (kw.text == "BA_") {
      const std::string name = lx.next().text;
      const Lexer::Token target = lx.next();
      if (target.text == "BO_") {
        const auto id = static_cast<uint32_t>(to_int(lx, lx.next().text));
        Message* m = find_by_dbc_id(db, id);
        if (m == nullptr) lx.fail("BA_ for unknown message " + std::to_string(id));
        m->attributes[name] = lx.next().text;
        lx.expect(";");
      } else if (target.text == "BU_") {
        const std::string node = lx.next().text;
        db.node_attributes[node][name] = lx.next().text;
        lx.expect(";");
      } else if (target.quoted || target.text == ";") {
        if (target.text != ";") lx.skip_statement();  // network attribute
      } else {
        lx.skip_statement();
      }
    } else if (kw.text == "VAL_") {
      const auto id = static_cast<uint32_t>(to_int(lx, lx.next().text));
      const std::string name = lx.next().text;
      Message* m = find_by_dbc_id(db, id);
      Signal* s = m ? find_signal(*m, name) : nullptr;
      if (s == nullptr) lx.fail("VAL_ for unknown signal " + name);
      for (;;) {
        const Lexer::Token t = lx.next();
        if (t.text == ";") break;
        const Lexer::Token label = lx.next();
        if (!label.quoted) lx.fail("expected quoted value name");
        s->value_names[to_int(lx, t.text)] = label.text;
      }
    } else if (kw.text == "BA_DEF_" || kw.text == "VAL_TABLE_" || kw.text == "SIG_VALTYPE_" ||
               kw.text == "BA_DEF_REL_" || kw.text == "BA_REL_" || kw.text == "EV_" ||
               kw.text == "SG_MUL_VAL_") {
      lx.skip_statement();
    } else {
      lx.fail("unknown keyword '" + kw.text + "'");
    }
  }
  return db;
}

Database parse_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open DBC file " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  return parse(ss.str());
}

}  // namespace dozer::can::dbc
