// libFuzzer target: NMEA bytes (serial/UDP input) through LineSplitter and Parser. Property: any
// sentence the parser accepts, once written back, parses again to the same kind of sentence.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "dozer/nmea/nmea.hpp"

namespace {

template <class T>
void rewrite_and_reparse(const T& s) {
  std::array<char, 256> buf{};
  const std::size_t n = dozer::nmea::write(s, buf);
  if (n == 0) return;  // values too wide to print within 128 characters
  dozer::nmea::Sentence again;
  if (dozer::nmea::parse(std::string_view(buf.data(), n), again) != dozer::nmea::ParseError::kOk ||
      !std::holds_alternative<T>(again)) {
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  dozer::nmea::Parser parser;
  dozer::nmea::LineSplitter split;
  auto on_line = [&](std::string_view line) {
    dozer::nmea::Sentence s;
    if (parser.parse(line, s) != dozer::nmea::ParseError::kOk) return;
    std::visit([](const auto& v) { rewrite_and_reparse(v); }, s);
  };
  split.feed(bytes, on_line);
  split.end_of_datagram(on_line);
  // The whole input as one sentence too (the UDP-datagram path).
  dozer::nmea::Sentence s;
  if (parser.parse(bytes, s) == dozer::nmea::ParseError::kOk) {
    std::visit([](const auto& v) { rewrite_and_reparse(v); }, s);
  }
  if (parser.accepted() + parser.rejected_total() != split.sentences() + 1) std::abort();
  return 0;
}
