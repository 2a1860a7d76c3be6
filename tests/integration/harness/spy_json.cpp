#include "spy_json.hpp"

#include <cmath>

namespace dozer::itest {

const JsonValue& sample_data(const JsonValue& line) {
  const JsonValue* d = line.find("data");
  return d != nullptr ? *d : line;
}

double number(const JsonValue& v, std::string_view key) {
  const JsonValue* x = v.find(key);
  return x == nullptr || x->kind != JsonValue::Kind::kNumber ? std::nan("") : x->number;
}

double number(const JsonValue* v, std::string_view key) { return v == nullptr ? std::nan("") : number(*v, key); }

bool flag(const JsonValue& v, std::string_view key) {
  const JsonValue* x = v.find(key);
  return x != nullptr && x->kind == JsonValue::Kind::kBool && x->boolean;
}

double named(const JsonValue& health, std::string_view list, std::string_view name) {
  const JsonValue* l = health.find(list);
  if (l == nullptr) return std::nan("");
  for (const auto& e : l->array) {
    const JsonValue* n = e.find("name");
    if (n != nullptr && n->string == name) return number(e, "value");
  }
  return std::nan("");
}

std::vector<SpySample> spy_samples(const Process& spy, Clock::time_point after) {
  std::vector<SpySample> out;
  for (const auto& line : spy.lines()) {
    if (line.stream != Stream::kStdout || line.text.empty() || line.arrived < after) continue;
    if (auto v = parse_json(line.text)) out.push_back({line.arrived, sample_data(*v)});
  }
  return out;
}

const char* mode_name(int mode) {
  static const char* const kNames[] = {"OFF", "STANDBY", "AUTO_LOADING", "AUTO_CARRYING", "FAULT"};
  return mode >= 0 && mode < 5 ? kNames[mode] : "?";
}

}  // namespace dozer::itest
