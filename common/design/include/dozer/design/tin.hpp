// A design surface as a triangulated irregular network (TIN) in the worksite frame I (DESIGN §4:
// local ENU at the geodetic origin; x east, y north, z up, metres). Every design dozer reads —
// a LandXML 1.2 <Surface> or a plane from YAML (design_io: load.hpp) — becomes one of these
// before it is rasterised (grid.hpp) or sent to dozer-control (DesignSurface over DDS).
// Not real-time: these are plain vectors built at start-up or on a non-RT thread.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace dozer::design {

struct Tin {
  std::string name;                                 // the LandXML Surface name or the plane's
  std::vector<Eigen::Vector3d> p_I;                 // [m] vertices in I
  std::vector<std::array<std::uint32_t, 3>> faces;  // 0-based indices into p_I
};

// Throws std::invalid_argument naming the first bad element: no vertices or no faces, a
// non-finite vertex ("vertex 12 = (1, nan, 3)"), a face index past the vertices ("face 4 =
// (0 1 99): index 99 >= 50 vertices"), a face that repeats a vertex.
void validate(const Tin& tin);

// The plan bounding box of the vertices [m] in I.
struct Bounds {
  double x_min = 0.0, y_min = 0.0, x_max = 0.0, y_max = 0.0;
};
Bounds bounds(const Tin& tin);

// FNV-1a over the vertices (as doubles) and faces: two TINs with the same content have the
// same id (dozer-mapping stamps DesignSurface.design_id with it; control re-rasterises only
// when it changes).
std::uint64_t content_id(const Tin& tin);

}  // namespace dozer::design
