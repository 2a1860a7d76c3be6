// libFuzzer target: LandXML design files (common/design parse_landxml: tinyxml2, then the
// Surface/Pnts/Faces reader and the conversion into I), read by dozer-mapping at start. A bad
// file must end in std::invalid_argument naming the file, nothing else (any other exception, a
// crash, a hang or runaway memory is a finding). Property: what loads is a valid TIN (validate)
// whose rasterisation at a coarse grid either fits or is refused with std::invalid_argument.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <string_view>

#include "dozer/design/grid.hpp"
#include "dozer/design/landxml.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string_view xml(reinterpret_cast<const char*>(data), size);
  dozer::design::DesignFrame frame;
  frame.local_origin = Eigen::Vector3d(1000.0, 5000.0, 0.0);
  dozer::design::Tin t;
  try {
    t = dozer::design::parse_landxml(xml, "fuzz.xml", "", frame);
  } catch (const std::invalid_argument& e) {
    if (std::string(e.what()).rfind("fuzz.xml", 0) != 0 && std::string(e.what()).find("design '") == std::string::npos) {
      std::abort();  // an error that names neither the file nor the design
    }
    return 0;
  }
  dozer::design::validate(t);  // throws (a finding: uncaught) if the reader let a bad TIN through
  dozer::design::DesignGrid g;
  try {
    g.build(t, {1.0, 1u << 16}, 1);
  } catch (const std::invalid_argument&) {
    return 0;
  }
  (void)g.at(0.0, 0.0);
  return 0;
}
