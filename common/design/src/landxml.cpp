#include "dozer/design/landxml.hpp"

#include <GeographicLib/UTMUPS.hpp>
#include <tinyxml2.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <unordered_map>
#include <vector>

namespace dozer::design {

namespace {

using tinyxml2::XMLElement;

// "file:line: <Elem attr>: what"
[[noreturn]] void fail(std::string_view file, const XMLElement* e, const std::string& what) {
  std::ostringstream m;
  m << file;
  if (e != nullptr) {
    m << ":" << e->GetLineNum() << ": <" << e->Name();
    if (const char* id = e->Attribute("id")) m << " id=\"" << id << "\"";
    if (const char* name = e->Attribute("name")) m << " name=\"" << name << "\"";
    m << ">";
  }
  m << ": " << what;
  throw std::invalid_argument(m.str());
}

// Reads the whitespace-separated numbers of an element's text; fails naming the first token
// that is not one.
std::vector<double> numbers(std::string_view file, const XMLElement* e, const char* expected) {
  std::vector<double> out;
  const char* text = e->GetText();
  if (text == nullptr) fail(file, e, std::string("empty (expected ") + expected + ")");
  const char* p = text;
  while (*p != '\0') {
    while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r') ++p;
    if (*p == '\0') break;
    const char* start = p;
    while (*p != '\0' && *p != ' ' && *p != '\t' && *p != '\n' && *p != '\r') ++p;
    const std::string tok(start, p);
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(tok.c_str(), &end);
    if (end != tok.c_str() + tok.size() || tok.empty() || errno == ERANGE || !std::isfinite(v)) {
      fail(file, e, "'" + tok + "' is not a number (expected " + expected + ")");
    }
    out.push_back(v);
  }
  return out;
}

double linear_unit(std::string_view file, const XMLElement* units) {
  if (units == nullptr) return 1.0;
  const XMLElement* sys = units->FirstChildElement("Metric");
  if (sys == nullptr) sys = units->FirstChildElement("Imperial");
  if (sys == nullptr) return 1.0;
  const char* u = sys->Attribute("linearUnit");
  if (u == nullptr) fail(file, sys, "no linearUnit attribute");
  const std::string s(u);
  if (s == "meter") return 1.0;
  if (s == "millimeter") return 1e-3;
  if (s == "centimeter") return 1e-2;
  if (s == "kilometer") return 1e3;
  if (s == "foot" || s == "internationalFoot") return 0.3048;
  if (s == "USSurveyFoot") return 1200.0 / 3937.0;
  fail(file, sys, "linearUnit=\"" + s +
                      "\" is not supported (meter, millimeter, centimeter, kilometer, foot, USSurveyFoot)");
}

const XMLElement* pick_surface(std::string_view file, const XMLElement* root, const std::string& wanted) {
  const XMLElement* surfaces = root->FirstChildElement("Surfaces");
  if (surfaces == nullptr) fail(file, root, "missing <Surfaces>");
  const XMLElement* found = nullptr;
  std::string names;
  int count = 0;
  for (const XMLElement* s = surfaces->FirstChildElement("Surface"); s != nullptr;
       s = s->NextSiblingElement("Surface")) {
    const char* n = s->Attribute("name");
    const std::string name = n != nullptr ? n : "";
    names += (count > 0 ? ", '" : "'") + name + "'";
    ++count;
    if (wanted.empty() || name == wanted) {
      if (found != nullptr && !wanted.empty()) fail(file, s, "a second Surface named '" + wanted + "'");
      if (found == nullptr) found = s;
    }
  }
  if (count == 0) fail(file, surfaces, "no <Surface>");
  if (wanted.empty() && count > 1) {
    fail(file, surfaces, std::to_string(count) + " surfaces (" + names +
                             "): name the one to follow (design.surface)");
  }
  if (found == nullptr) fail(file, surfaces, "no Surface named '" + wanted + "' (there are " + names + ")");
  return found;
}

struct Converter {
  DesignFrame frame;
  double unit = 1.0;
  int zone = 0;
  bool northern = true;
  geometry::WorksiteFrame I;
  Eigen::Vector3d to_I(double northing, double easting, double elevation) const {
    const double e = easting * unit, n = northing * unit, z = elevation * unit;
    if (frame.coordinates == Coordinates::kLocal) {
      return Eigen::Vector3d(e, n, z) - frame.local_origin;
    }
    double lat = 0.0, lon = 0.0;
    GeographicLib::UTMUPS::Reverse(zone, northern, e, n, lat, lon);
    return I.to_I(lat, lon, z + frame.geoid_separation);
  }
};

}  // namespace

bool utm_zone_of_epsg(int epsg, int& zone, bool& northern) {
  if (epsg >= 32601 && epsg <= 32660) {
    zone = epsg - 32600;
    northern = true;
  } else if (epsg >= 32701 && epsg <= 32760) {
    zone = epsg - 32700;
    northern = false;
  } else if (epsg >= 25828 && epsg <= 25838) {
    zone = epsg - 25800;
    northern = true;
  } else if (epsg == 3067) {
    zone = 35;
    northern = true;
  } else {
    return false;
  }
  return true;
}

Tin parse_landxml(std::string_view xml, std::string_view file, const std::string& surface,
                  const DesignFrame& frame) {
  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.data(), xml.size()) != tinyxml2::XML_SUCCESS) {
    std::ostringstream m;
    m << file << ":" << doc.ErrorLineNum() << ": not well-formed XML: " << doc.ErrorStr();
    throw std::invalid_argument(m.str());
  }
  const XMLElement* root = doc.RootElement();
  if (root == nullptr || std::string_view(root->Name()) != "LandXML") {
    fail(file, root, "the root element is not <LandXML>");
  }
  Converter conv{frame, linear_unit(file, root->FirstChildElement("Units")), 0, true,
                 geometry::WorksiteFrame(frame.origin)};
  if (frame.coordinates == Coordinates::kUtm) {
    if (frame.utm_zone != 0) {
      conv.zone = frame.utm_zone;
      conv.northern = frame.northern;
    } else {
      const XMLElement* cs = root->FirstChildElement("CoordinateSystem");
      if (cs == nullptr) fail(file, root, "coordinates: utm needs <CoordinateSystem epsgCode> or design.utm_zone");
      const char* code = cs->Attribute("epsgCode");
      if (code == nullptr) fail(file, cs, "no epsgCode attribute (or set design.utm_zone)");
      char* end = nullptr;
      const long epsg = std::strtol(code, &end, 10);
      if (*end != '\0' || !utm_zone_of_epsg(static_cast<int>(epsg), conv.zone, conv.northern)) {
        fail(file, cs, std::string("epsgCode=\"") + code +
                           "\" is not a UTM zone dozer knows (326zz, 327zz, 258zz, 3067): set design.utm_zone");
      }
    }
  }

  const XMLElement* s = pick_surface(file, root, surface);
  const XMLElement* def = s->FirstChildElement("Definition");
  if (def == nullptr) fail(file, s, "missing <Definition>");
  if (const char* type = def->Attribute("surfType"); type != nullptr && std::string_view(type) != "TIN") {
    fail(file, def, std::string("surfType=\"") + type + "\": only TIN surfaces are supported");
  }
  const XMLElement* pnts = def->FirstChildElement("Pnts");
  if (pnts == nullptr) fail(file, def, "missing <Pnts>");
  const XMLElement* faces = def->FirstChildElement("Faces");
  if (faces == nullptr) fail(file, def, "missing <Faces>");

  Tin tin;
  const char* sname = s->Attribute("name");
  tin.name = sname != nullptr ? sname : "";
  std::unordered_map<std::uint64_t, std::uint32_t> index;  // LandXML point id → vertex
  for (const XMLElement* p = pnts->FirstChildElement("P"); p != nullptr; p = p->NextSiblingElement("P")) {
    std::uint64_t id = 0;
    if (p->QueryUnsigned64Attribute("id", &id) != tinyxml2::XML_SUCCESS) {
      fail(file, p, "no id, or an id that is not a non-negative integer");
    }
    const std::vector<double> v = numbers(file, p, "N E Z");
    if (v.size() != 3) fail(file, p, std::to_string(v.size()) + " numbers (expected N E Z)");
    if (!index.emplace(id, static_cast<std::uint32_t>(tin.p_I.size())).second) {
      fail(file, p, "a second point with this id");
    }
    tin.p_I.push_back(conv.to_I(v[0], v[1], v[2]));
    if (!tin.p_I.back().allFinite()) fail(file, p, "not a point of the coordinate system");
  }
  if (tin.p_I.empty()) fail(file, pnts, "no <P>");
  for (const XMLElement* f = faces->FirstChildElement("F"); f != nullptr; f = f->NextSiblingElement("F")) {
    const std::vector<double> v = numbers(file, f, "three point ids");
    if (v.size() != 3) fail(file, f, std::to_string(v.size()) + " point ids (expected 3)");
    if (f->IntAttribute("i", 0) == 1) continue;  // invisible face: a hole in the surface
    std::array<std::uint32_t, 3> t{};
    for (int k = 0; k < 3; ++k) {
      const double id = v[static_cast<std::size_t>(k)];
      // An id beyond 2^53 (or 1e105) is no point's id, and outside any integer type.
      const auto it = id >= 0.0 && id < 9.0e15 && id == std::floor(id)
                          ? index.find(static_cast<std::uint64_t>(id))
                          : index.end();
      if (it == index.end()) {
        std::ostringstream m;
        m << "face index " << id << " names no <P id> of this surface";
        fail(file, f, m.str());
      }
      t[static_cast<std::size_t>(k)] = it->second;
    }
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) fail(file, f, "a face that repeats a point");
    tin.faces.push_back(t);
  }
  if (tin.faces.empty()) fail(file, faces, "no visible <F>");
  validate(tin);
  return tin;
}

Tin read_landxml(const std::filesystem::path& file, const std::string& surface, const DesignFrame& frame) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ": cannot be read");
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  return parse_landxml(text, file.string(), surface, frame);
}

}  // namespace dozer::design
