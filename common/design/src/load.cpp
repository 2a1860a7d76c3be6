#include "dozer/design/load.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>

#include "dozer/config/eigen.hpp"
#include "dozer/design/landxml.hpp"
#include "dozer/design/plane.hpp"

namespace dozer::design {

void read(const config::Node& n, DesignFileConfig& c) {
  n.get("file", c.file);
  n.get("surface", c.surface);
  n.get("coordinates", c.frame.coordinates);
  n.get("local_origin", c.frame.local_origin);
  n.expect(c.frame.local_origin.allFinite(), "local_origin", "must be finite");
  n.get("utm_zone", c.frame.utm_zone, config::Range{0, 60});
  n.get("northern", c.frame.northern);
  n.get("geoid_separation", c.frame.geoid_separation, config::Range{-200.0, 200.0});
  if (!c.file.empty()) {
    std::string ext = std::filesystem::path(c.file).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return std::tolower(ch); });
    n.expect(ext == ".xml" || ext == ".landxml" || ext == ".yaml" || ext == ".yml", "file",
             "a LandXML (.xml, .landxml) or plane (.yaml, .yml) design file");
  }
}

Tin load_design(const DesignFileConfig& c) {
  std::string ext = std::filesystem::path(c.file).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return std::tolower(ch); });
  if (ext == ".yaml" || ext == ".yml") {
    Tin t = plane_tin(read_plane(c.file), c.frame.origin);
    validate(t);
    return t;
  }
  if (ext == ".xml" || ext == ".landxml") return read_landxml(c.file, c.surface, c.frame);
  throw std::invalid_argument(c.file + ": not a LandXML (.xml, .landxml) or plane (.yaml, .yml) design file");
}

}  // namespace dozer::design
