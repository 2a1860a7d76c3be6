// LandXML 1.2 surfaces: a small TIN the test writes itself loads into I (point order N E Z,
// ids that are not 0-based, local and UTM coordinates, units, invisible faces), and malformed
// files are refused with the file, the line and the element in the message.
#include "dozer/design/landxml.hpp"

#include <gtest/gtest.h>

#include <GeographicLib/UTMUPS.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "dozer/design/grid.hpp"
#include "dozer/design/load.hpp"

namespace dozer::design {
namespace {

// A 20 m × 10 m pad: z = 50 + 0.02 E' − 0.01 N' over local grid coordinates E' = E − 1000,
// N' = N − 5000, points 11..14 (LandXML order: northing easting elevation).
std::string pad_xml(const std::string& pnts_extra = "", const std::string& faces = "",
                    const std::string& units = "<Metric linearUnit=\"meter\"/>") {
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<LandXML xmlns="http://www.landxml.org/schema/LandXML-1.2" version="1.2" date="2026-12-24" time="10:00:00">
  <Units>)" + units + R"(</Units>
  <Surfaces>
    <Surface name="Finished grade">
      <Definition surfType="TIN">
        <Pnts>
          <P id="11">5000.0 1000.0 50.0</P>
          <P id="12">5000.0 1020.0 50.4</P>
          <P id="13">5010.0 1020.0 50.3</P>
          <P id="14">5010.0 1000.0 49.9</P>)" + pnts_extra + R"(
        </Pnts>
        <Faces>)" + (faces.empty() ? "\n          <F>11 12 13</F>\n          <F>11 13 14</F>" : faces) + R"(
        </Faces>
      </Definition>
    </Surface>
  </Surfaces>
</LandXML>
)";
}

DesignFrame local_frame() {
  DesignFrame f;
  f.coordinates = Coordinates::kLocal;
  f.local_origin = Eigen::Vector3d(1000.0, 5000.0, 0.0);
  return f;
}

std::string error_of(const std::string& xml, const std::string& surface = "") {
  try {
    parse_landxml(xml, "fixture.xml", surface, local_frame());
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(LandXml, FixtureFileLoadsIntoTheWorksiteFrame) {
  const auto dir = std::filesystem::temp_directory_path() / ("dozer_landxml_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto file = dir / "pad.xml";
  std::ofstream(file) << pad_xml();
  DesignFileConfig c;
  c.file = file.string();
  c.frame = local_frame();
  const Tin t = load_design(c);
  EXPECT_EQ(t.name, "Finished grade");
  ASSERT_EQ(t.p_I.size(), 4u);
  ASSERT_EQ(t.faces.size(), 2u);
  // P 12 = N 5000, E 1020, Z 50.4 → x = 20, y = 0.
  EXPECT_NEAR(t.p_I[1].x(), 20.0, 1e-12);
  EXPECT_NEAR(t.p_I[1].y(), 0.0, 1e-12);
  EXPECT_NEAR(t.p_I[1].z(), 50.4, 1e-12);
  EXPECT_EQ(t.faces[1], (std::array<std::uint32_t, 3>{0, 2, 3}));
  DesignGrid g;
  g.build(t, {0.25, 1u << 20}, content_id(t));
  const DesignSample s = g.at(7.0, 3.0);
  ASSERT_TRUE(s.valid);
  EXPECT_NEAR(s.z, 50.0 + 0.02 * 7.0 - 0.01 * 3.0, 1e-4);
  EXPECT_NEAR(s.dz_dx, 0.02, 1e-6);
  EXPECT_NEAR(s.dz_dy, -0.01, 1e-6);
  std::filesystem::remove_all(dir);
}

TEST(LandXml, MissingPntsIsRefusedNamingTheElement) {
  std::string xml = pad_xml();
  const auto a = xml.find("<Pnts>"), b = xml.find("</Pnts>") + 7;
  xml.erase(a, b - a);
  const std::string e = error_of(xml);
  EXPECT_NE(e.find("fixture.xml:6: <Definition>: missing <Pnts>"), std::string::npos) << e;
}

TEST(LandXml, BadFaceIndexIsRefusedNamingTheFace) {
  const std::string e = error_of(pad_xml("", "\n          <F>11 12 13</F>\n          <F>11 13 99</F>"));
  EXPECT_NE(e.find("fixture.xml:15: <F>: face index 99 names no <P id> of this surface"), std::string::npos) << e;
}

TEST(LandXml, NonNumericCoordinateIsRefusedNamingThePoint) {
  const std::string e = error_of(pad_xml("\n          <P id=\"15\">5005.0 10x0.0 50.0</P>"));
  EXPECT_NE(e.find("<P id=\"15\">: '10x0.0' is not a number (expected N E Z)"), std::string::npos) << e;
  EXPECT_NE(error_of(pad_xml("\n          <P id=\"15\">5005.0 1000.0</P>")).find("2 numbers (expected N E Z)"),
            std::string::npos);
  EXPECT_NE(error_of(pad_xml("\n          <P id=\"12\">5005.0 1000.0 1</P>")).find("a second point with this id"),
            std::string::npos);
}

TEST(LandXml, OtherMalformedFilesAreRefused) {
  EXPECT_NE(error_of("<LandXML><Surfaces>").find("not well-formed XML"), std::string::npos);
  EXPECT_NE(error_of("<Other/>").find("the root element is not <LandXML>"), std::string::npos);
  EXPECT_NE(error_of(pad_xml("", "", "<Metric linearUnit=\"furlong\"/>")).find("linearUnit=\"furlong\""),
            std::string::npos);
  std::string two = pad_xml();
  const auto s = two.find("    <Surface "), e = two.find("</Surface>") + 10;
  two.insert(e, "\n" + two.substr(s, e - s));
  EXPECT_NE(error_of(two).find("2 surfaces ('Finished grade', 'Finished grade')"), std::string::npos) << error_of(two);
  EXPECT_NE(error_of(pad_xml(), "Subgrade").find("no Surface named 'Subgrade'"), std::string::npos);
  std::string grid = pad_xml();
  grid.replace(grid.find("surfType=\"TIN\""), 14, "surfType=\"grid\"");
  EXPECT_NE(error_of(grid).find("only TIN surfaces are supported"), std::string::npos);
}

TEST(LandXml, InvisibleFacesAreHolesAndFeetAreConverted) {
  const Tin t = parse_landxml(
      pad_xml("", "\n          <F>11 12 13</F>\n          <F i=\"1\">11 13 14</F>", "<Imperial linearUnit=\"foot\"/>"),
      "feet.xml", "", [] {
        DesignFrame f;
        f.local_origin = Eigen::Vector3d(1000.0 * 0.3048, 5000.0 * 0.3048, 0.0);
        return f;
      }());
  EXPECT_EQ(t.faces.size(), 1u);
  EXPECT_NEAR(t.p_I[1].x(), 20.0 * 0.3048, 1e-9);
  EXPECT_NEAR(t.p_I[1].z(), 50.4 * 0.3048, 1e-9);
}

TEST(LandXml, UtmCoordinatesReachTheWorksiteFrameThroughTheGeodeticOrigin) {
  // The origin of I (Tampere) in UTM 35N (ETRS-TM35FIN); grid points 10 m east and 20 m north
  // of it land in I turned by the meridian convergence γ (−2.85° here, 3.2° west of the zone's
  // central meridian) and scaled by 1/k; the origin's own grid point at elevation h − N lands at
  // (0, 0, 0).
  DesignFrame f;
  f.coordinates = Coordinates::kUtm;
  f.geoid_separation = 18.0;
  int zone = 0;
  bool north = true;
  double E = 0, N = 0, gamma = 0, k = 0;
  GeographicLib::UTMUPS::Forward(f.origin.lat_deg, f.origin.lon_deg, zone, north, E, N, gamma, k, 35);
  const double Z = f.origin.h - f.geoid_separation;
  char pts[512];
  std::snprintf(pts, sizeof pts,
                "<P id=\"1\">%.4f %.4f %.4f</P><P id=\"2\">%.4f %.4f %.4f</P><P id=\"3\">%.4f %.4f %.4f</P>",
                N, E, Z, N, E + 10.0, Z, N + 20.0, E, Z + 1.0);
  const std::string xml = std::string("<LandXML version=\"1.2\"><CoordinateSystem epsgCode=\"3067\"/>") +
                          "<Surfaces><Surface name=\"s\"><Definition surfType=\"TIN\"><Pnts>" + pts +
                          "</Pnts><Faces><F>1 2 3</F></Faces></Definition></Surface></Surfaces></LandXML>";
  const Tin t = parse_landxml(xml, "utm.xml", "", f);
  EXPECT_NEAR(t.p_I[0].norm(), 0.0, 1e-3);
  const double g = gamma * M_PI / 180.0;
  EXPECT_NEAR(g, -2.85 * M_PI / 180.0, 0.01);
  EXPECT_NEAR(t.p_I[1].x(), 10.0 * std::cos(g) / k, 1e-3);  // grid east: bearing 90° + γ
  EXPECT_NEAR(t.p_I[1].y(), -10.0 * std::sin(g) / k, 1e-3);
  EXPECT_NEAR(t.p_I[2].x(), 20.0 * std::sin(g) / k, 1e-3);  // grid north: bearing γ
  EXPECT_NEAR(t.p_I[2].y(), 20.0 * std::cos(g) / k, 1e-3);
  EXPECT_NEAR(t.p_I[2].z(), 1.0, 1e-3);  // 20 m off the tangent point: the earth drops 0.03 mm
  // An EPSG code that is no UTM zone needs design.utm_zone.
  std::string other = xml;
  other.replace(other.find("3067"), 4, "2393");
  try {
    parse_landxml(other, "utm.xml", "", f);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("epsgCode=\"2393\" is not a UTM zone"), std::string::npos) << e.what();
  }
  f.utm_zone = 35;
  EXPECT_NO_THROW(parse_landxml(other, "utm.xml", "", f));
}

}  // namespace
}  // namespace dozer::design
