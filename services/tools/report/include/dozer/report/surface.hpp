// The as-built surface of a run (issue 16 item 3) as a regular grid: read from the run folder's
// as_built.csv (written by the in-process loop: the elevation map with the blade edge's path,
// dust left out), differenced against a reference surface (cut/fill: as-built − reference, < 0
// cut), and exported as GeoTIFF (GDAL) and CSV. Frame I (worksite ENU), metres; the GeoTIFF's
// pixels are the map cells (north up: row 0 is the largest y), its CRS a local engineering
// frame "dozer worksite I (ENU)" with the geodetic origin in the metadata when known.
#pragma once

#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace dozer::report {

struct SurfaceGrid {
  double x0 = 0.0, y0 = 0.0;   // [m] lower-left corner of cell (0, 0) in I
  double resolution = 0.2;     // [m/cell]
  int nx = 0, ny = 0;
  std::vector<double> z;       // [m] nx·ny, row iy, column ix: z[iy·nx + ix]; NaN = unknown
  double at(int ix, int iy) const { return z[static_cast<std::size_t>(iy) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(ix)]; }
  double cx(int ix) const { return x0 + (ix + 0.5) * resolution; }  // cell centre [m]
  double cy(int iy) const { return y0 + (iy + 0.5) * resolution; }
  std::size_t known() const;
};

// A surface to compare with: height at (x, y) in I [m], nullopt where it has none. The run's
// own reference (the ground before the first pass) today; the design surface plugs in here.
using ReferenceSurface = std::function<std::optional<double>(double x, double y)>;

struct AsBuilt {
  SurfaceGrid surface;    // as-built z
  SurfaceGrid reference;  // z_ref column: the first pass's "before" ground (NaN where none)
};
// Reads as_built.csv (x,y,z,z_ref,source). Throws std::runtime_error naming file and line.
AsBuilt load_as_built_csv(const std::filesystem::path& file);

// cut/fill = surface − reference per cell [m] (NaN where either is unknown).
SurfaceGrid cut_fill(const SurfaceGrid& surface, const ReferenceSurface& reference);
ReferenceSurface reference_from(const SurfaceGrid& grid);

// GeoTIFF (GDAL GTiff, Float32, one band per grid, nodata NaN, band descriptions `names`).
// Throws std::runtime_error with GDAL's message.
void write_geotiff(const std::filesystem::path& file, const std::vector<const SurfaceGrid*>& bands,
                   const std::vector<std::string>& names);
// CSV x,y,<names...> of every cell with a known first band.
void write_surface_csv(const std::filesystem::path& file, const std::vector<const SurfaceGrid*>& bands,
                       const std::vector<std::string>& names);

}  // namespace dozer::report
