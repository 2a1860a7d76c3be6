// libFuzzer target: config YAML (config/*.yaml, read at every service start) through
// dozer::config into the two services' whole config structs (control_rt::ControlConfig,
// mapping::ServiceConfig). A bad file must end in config::Error, nothing else: any other
// exception, a hang (libFuzzer -timeout) or runaway memory (-rss_limit_mb) is a finding (the
// yaml-cpp LoadAll hang of issue 13 was one). Property: what loads writes back (to_yaml) to YAML
// that loads again.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "dozer/config/config.hpp"
#include "dozer/control_rt/config.hpp"
#include "dozer/mapping/service_config.hpp"

namespace {

template <class T>
void load(std::string_view yaml) {
  T c;
  try {
    c = dozer::config::load_string<T>(yaml, "fuzz.yaml");
  } catch (const dozer::config::Error&) {
    return;
  }
  const std::string again = dozer::config::to_yaml(c);
  try {
    (void)dozer::config::load_string<T>(again, "again.yaml");
  } catch (const dozer::config::Error& e) {
    std::fprintf(stderr, "written back config does not load: %s\n%s\n", e.what(), again.c_str());
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string_view yaml(reinterpret_cast<const char*>(data), size);
  load<dozer::control_rt::ControlConfig>(yaml);
  load<dozer::mapping::ServiceConfig>(yaml);
  return 0;
}
