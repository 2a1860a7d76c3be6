#include "fault_report.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

namespace dozer::faults {
namespace {

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += ch;
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

std::string number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

}  // namespace

std::string to_json(const FaultCase& c) {
  std::ostringstream o;
  o << "{\"id\":" << quoted(c.id) << ",\"group\":" << quoted(c.group) << ",\"fault\":" << quoted(c.fault)
    << ",\"detected\":" << (c.detected ? "true" : "false") << ",\"no_effect\":" << (c.no_effect ? "true" : "false")
    << ",\"t_detect_ms\":" << number(c.t_detect_ms)
    << ",\"t_neutral_ms\":" << number(c.t_neutral_ms) << ",\"mode\":" << quoted(c.mode)
    << ",\"operator_sees\":" << quoted(c.operator_sees) << ",\"map_lost\":" << quoted(c.map_lost)
    << ",\"self_engaged\":" << (c.self_engaged ? "true" : "false") << ",\"hang\":" << (c.hang ? "true" : "false")
    << ",\"note\":" << quoted(c.note) << "}";
  return o.str();
}

void record(const FaultCase& c) {
  const std::string line = to_json(c);
  std::cout << "FAULTCASE " << line << std::endl;
  namespace fs = std::filesystem;
  const char* env = std::getenv("DOZER_FAULT_REPORT_DIR");
  const fs::path dir = env != nullptr && *env != '\0' ? fs::path(env) : fs::path(DOZER_BINARY_DIR) / "faults";
  std::error_code ec;
  fs::create_directories(dir, ec);
  std::ofstream out(dir / (c.id + ".json"), std::ios::trunc);
  if (out) out << line << "\n";
  if (!out) std::cerr << "fault report: cannot write " << (dir / (c.id + ".json")).string() << "\n";
}

}  // namespace dozer::faults
