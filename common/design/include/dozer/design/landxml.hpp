// LandXML 1.2 design surfaces (the exchange format of machine-control design files) into a TIN in
// the worksite frame I. Reads <LandXML><Units>, <CoordinateSystem epsgCode> and one
// <Surfaces><Surface name><Definition surfType="TIN"><Pnts><P id>N E Z</P>…</Pnts>
// <Faces><F>a b c</F>…</Faces>. Point order is northing, easting, elevation (LandXML's); face
// entries are point ids; a face with i="1" (invisible: a hole) is left out. Units: Metric or
// Imperial linearUnit (meter, millimeter, centimeter, kilometer, foot, USSurveyFoot); none:
// metres. Not read: breaklines and boundaries in <SourceData>, alignments, other surface types
// (docs/design.md). Every error names the file, the line and the element:
//   "site.xml:12: <P id="7">: 'abc' is not a number (expected N E Z)".
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "dozer/design/load.hpp"
#include "dozer/design/tin.hpp"

namespace dozer::design {

// `surface`: the Surface name to read; empty: the file must hold exactly one.
Tin read_landxml(const std::filesystem::path& file, const std::string& surface, const DesignFrame& frame);
// The same from text; `name` stands for the file in messages.
Tin parse_landxml(std::string_view xml, std::string_view name, const std::string& surface,
                  const DesignFrame& frame);

// The UTM zone of an EPSG code: 326zz / 327zz (WGS 84 north / south), 258zz (ETRS89, zones
// 28–38), 3067 (ETRS-TM35FIN: zone 35 north). Returns false for anything else.
bool utm_zone_of_epsg(int epsg, int& zone, bool& northern);

}  // namespace dozer::design
