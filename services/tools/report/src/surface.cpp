#include "dozer/report/surface.hpp"

#include <gdal_priv.h>
#include <cpl_conv.h>
#include <ogr_spatialref.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace dozer::report {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

std::size_t SurfaceGrid::known() const {
  return static_cast<std::size_t>(std::count_if(z.begin(), z.end(), [](double v) { return std::isfinite(v); }));
}

AsBuilt load_as_built_csv(const std::filesystem::path& file) {
  std::ifstream f(file);
  if (!f) throw std::runtime_error("cannot read " + file.string());
  std::string line;
  std::getline(f, line);
  if (line.rfind("x,y,z,z_ref", 0) != 0)
    throw std::runtime_error(file.string() + ":1: header '" + line + "', expected x,y,z,z_ref,source");
  struct Row {
    double x, y, z, z_ref;
  };
  std::vector<Row> rows;
  int n = 1;
  auto field = [&](const std::string& s, const char* key) {
    if (s.empty()) return kNaN;
    std::size_t used = 0;
    double v = kNaN;
    try {
      v = std::stod(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != s.size()) {
      throw std::runtime_error(file.string() + ":" + std::to_string(n) + ": " + key + " = '" + s + "': not a number");
    }
    return v;
  };
  while (std::getline(f, line)) {
    ++n;
    if (line.empty()) continue;
    std::vector<std::string> c;
    std::stringstream ss(line);
    std::string s;
    while (std::getline(ss, s, ',')) c.push_back(s);
    if (line.back() == ',') c.emplace_back();
    if (c.size() < 4) throw std::runtime_error(file.string() + ":" + std::to_string(n) + ": " + std::to_string(c.size()) + " fields, expected 5");
    rows.push_back({field(c[0], "x"), field(c[1], "y"), field(c[2], "z"), field(c[3], "z_ref")});
  }
  AsBuilt out;
  if (rows.empty()) return out;
  // Resolution: the smallest positive spacing of the cell centres.
  std::vector<double> xs;
  for (const Row& r : rows) xs.push_back(r.x);
  std::sort(xs.begin(), xs.end());
  double res = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < xs.size(); ++i)
    if (xs[i] - xs[i - 1] > 1e-6) res = std::min(res, xs[i] - xs[i - 1]);
  if (!std::isfinite(res)) res = 0.2;
  double xmin = xs.front(), ymin = rows.front().y, xmax = xs.back(), ymax = ymin;
  for (const Row& r : rows) {
    ymin = std::min(ymin, r.y);
    ymax = std::max(ymax, r.y);
  }
  SurfaceGrid g;
  g.resolution = res;
  g.x0 = xmin - 0.5 * res;
  g.y0 = ymin - 0.5 * res;
  g.nx = static_cast<int>(std::lround((xmax - xmin) / res)) + 1;
  g.ny = static_cast<int>(std::lround((ymax - ymin) / res)) + 1;
  g.z.assign(static_cast<std::size_t>(g.nx) * static_cast<std::size_t>(g.ny), kNaN);
  SurfaceGrid ref = g;
  for (const Row& r : rows) {
    const int ix = static_cast<int>(std::lround((r.x - xmin) / res));
    const int iy = static_cast<int>(std::lround((r.y - ymin) / res));
    const std::size_t i = static_cast<std::size_t>(iy) * static_cast<std::size_t>(g.nx) + static_cast<std::size_t>(ix);
    g.z[i] = r.z;
    ref.z[i] = r.z_ref;
  }
  out.surface = std::move(g);
  out.reference = std::move(ref);
  return out;
}

ReferenceSurface reference_from(const SurfaceGrid& grid) {
  return [grid](double x, double y) -> std::optional<double> {
    const int ix = static_cast<int>(std::floor((x - grid.x0) / grid.resolution));
    const int iy = static_cast<int>(std::floor((y - grid.y0) / grid.resolution));
    if (ix < 0 || iy < 0 || ix >= grid.nx || iy >= grid.ny) return std::nullopt;
    const double z = grid.at(ix, iy);
    return std::isfinite(z) ? std::optional<double>(z) : std::nullopt;
  };
}

SurfaceGrid cut_fill(const SurfaceGrid& surface, const ReferenceSurface& reference) {
  SurfaceGrid d = surface;
  for (int iy = 0; iy < d.ny; ++iy) {
    for (int ix = 0; ix < d.nx; ++ix) {
      double& v = d.z[static_cast<std::size_t>(iy) * static_cast<std::size_t>(d.nx) + static_cast<std::size_t>(ix)];
      const auto r = reference(d.cx(ix), d.cy(iy));
      v = (std::isfinite(v) && r) ? v - *r : kNaN;
    }
  }
  return d;
}

void write_geotiff(const std::filesystem::path& file, const std::vector<const SurfaceGrid*>& bands,
                   const std::vector<std::string>& names) {
  if (bands.empty() || bands.front()->nx == 0) throw std::runtime_error(file.string() + ": empty surface");
  const SurfaceGrid& g = *bands.front();
  GDALAllRegister();
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  if (drv == nullptr) throw std::runtime_error("GDAL has no GTiff driver");
  char** opts = nullptr;
  opts = CSLSetNameValue(opts, "COMPRESS", "DEFLATE");
  GDALDataset* ds = drv->Create(file.c_str(), g.nx, g.ny, static_cast<int>(bands.size()), GDT_Float32, opts);
  CSLDestroy(opts);
  if (ds == nullptr) throw std::runtime_error(file.string() + ": " + CPLGetLastErrorMsg());
  // North up: row 0 is the top (largest y).
  double gt[6] = {g.x0, g.resolution, 0.0, g.y0 + g.ny * g.resolution, 0.0, -g.resolution};
  ds->SetGeoTransform(gt);
  OGRSpatialReference srs;
  srs.SetLocalCS("dozer worksite I (local ENU tangent plane)");
  srs.SetLinearUnits(SRS_UL_METER, 1.0);
  char* wkt = nullptr;
  srs.exportToWkt(&wkt);
  ds->SetProjection(wkt);
  CPLFree(wkt);
  std::vector<float> row(static_cast<std::size_t>(g.nx));
  for (std::size_t b = 0; b < bands.size(); ++b) {
    GDALRasterBand* band = ds->GetRasterBand(static_cast<int>(b) + 1);
    band->SetNoDataValue(std::numeric_limits<double>::quiet_NaN());
    if (b < names.size()) band->SetDescription(names[b].c_str());
    for (int r = 0; r < g.ny; ++r) {
      const int iy = g.ny - 1 - r;
      for (int ix = 0; ix < g.nx; ++ix) row[static_cast<std::size_t>(ix)] = static_cast<float>(bands[b]->at(ix, iy));
      if (band->RasterIO(GF_Write, 0, r, g.nx, 1, row.data(), g.nx, 1, GDT_Float32, 0, 0) != CE_None) {
        const std::string err = CPLGetLastErrorMsg();
        GDALClose(ds);
        throw std::runtime_error(file.string() + ": " + err);
      }
    }
  }
  GDALClose(ds);
}

void write_surface_csv(const std::filesystem::path& file, const std::vector<const SurfaceGrid*>& bands,
                       const std::vector<std::string>& names) {
  std::ofstream f(file);
  if (!f) throw std::runtime_error("cannot write " + file.string());
  f.precision(8);
  f << "x,y";
  for (const auto& n : names) f << ',' << n;
  f << '\n';
  const SurfaceGrid& g = *bands.front();
  for (int iy = 0; iy < g.ny; ++iy) {
    for (int ix = 0; ix < g.nx; ++ix) {
      if (!std::isfinite(g.at(ix, iy))) continue;
      f << g.cx(ix) << ',' << g.cy(iy);
      for (const SurfaceGrid* b : bands) {
        f << ',';
        if (std::isfinite(b->at(ix, iy))) f << b->at(ix, iy);
      }
      f << '\n';
    }
  }
  if (!f) throw std::runtime_error("cannot write " + file.string());
}

}  // namespace dozer::report
