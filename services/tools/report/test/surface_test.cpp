#include "dozer/report/surface.hpp"

#include <gdal_priv.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace dozer::report {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const char* name) {
  const fs::path d = fs::temp_directory_path() / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// 3 × 2 cells of 0.2 m: row y = 0.1 at z 1.0, 1.1, (none); row y = 0.3 at 1.2, 1.3, 1.4; the
// reference 1.0 everywhere but the last cell.
void write_sample(const fs::path& file) {
  std::ofstream f(file);
  f << "x,y,z,z_ref,source\n"
       "0.1,0.1,1.0,1.0,map\n"
       "0.3,0.1,1.1,1.0,blade\n"
       "0.1,0.3,1.2,1.0,map\n"
       "0.3,0.3,1.3,1.0,map\n"
       "0.5,0.3,1.4,,map\n";
}

TEST(Surface, CsvToGridCutFillAndGeoTiffAgree) {
  const fs::path d = temp_dir("dozer_surface_test");
  write_sample(d / "as_built.csv");
  const AsBuilt ab = load_as_built_csv(d / "as_built.csv");
  const SurfaceGrid& g = ab.surface;
  ASSERT_EQ(g.nx, 3);
  ASSERT_EQ(g.ny, 2);
  EXPECT_NEAR(g.resolution, 0.2, 1e-12);
  EXPECT_NEAR(g.x0, 0.0, 1e-12);
  EXPECT_NEAR(g.at(1, 1), 1.3, 1e-12);
  EXPECT_TRUE(std::isnan(g.at(2, 0)));
  EXPECT_EQ(g.known(), 5U);
  const SurfaceGrid cf = cut_fill(g, reference_from(ab.reference));
  EXPECT_NEAR(cf.at(1, 0), 0.1, 1e-12);
  EXPECT_NEAR(cf.at(1, 1), 0.3, 1e-12);
  EXPECT_TRUE(std::isnan(cf.at(2, 1)));  // no reference there
  // A plugged-in reference (a design plane at z = 1.25).
  const SurfaceGrid plane = cut_fill(g, [](double, double) { return std::optional<double>(1.25); });
  EXPECT_NEAR(plane.at(0, 0), -0.25, 1e-12);

  write_geotiff(d / "s.tif", {&g, &cf}, {"z", "cut_fill"});
  GDALAllRegister();
  GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen((d / "s.tif").c_str(), GA_ReadOnly));
  ASSERT_NE(ds, nullptr);
  EXPECT_EQ(ds->GetRasterXSize(), 3);
  EXPECT_EQ(ds->GetRasterYSize(), 2);
  EXPECT_EQ(ds->GetRasterCount(), 2);
  double gt[6];
  ASSERT_EQ(ds->GetGeoTransform(gt), CE_None);
  EXPECT_NEAR(gt[0], 0.0, 1e-9);
  EXPECT_NEAR(gt[3], 0.4, 1e-9);  // north up: the top edge is y = 0.4 m
  EXPECT_NEAR(gt[5], -0.2, 1e-9);
  float top[3];
  ASSERT_EQ(ds->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, 3, 1, top, 3, 1, GDT_Float32, 0, 0), CE_None);
  EXPECT_NEAR(top[0], 1.2F, 1e-6F);  // row 0 is y = 0.3 m
  EXPECT_NEAR(top[2], 1.4F, 1e-6F);
  EXPECT_STREQ(ds->GetRasterBand(2)->GetDescription(), "cut_fill");
  GDALClose(ds);
  write_surface_csv(d / "s.csv", {&g, &cf}, {"z", "cut_fill"});
  std::ifstream f(d / "s.csv");
  std::string header;
  std::getline(f, header);
  EXPECT_EQ(header, "x,y,z,cut_fill");
  fs::remove_all(d);
}

TEST(Surface, ABadNumberNamesFileLineAndKey) {
  const fs::path d = temp_dir("dozer_surface_bad");
  {
    std::ofstream f(d / "as_built.csv");
    f << "x,y,z,z_ref,source\n0.1,0.1,abc,1,map\n";
  }
  try {
    load_as_built_csv(d / "as_built.csv");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("as_built.csv:2: z = 'abc'"), std::string::npos) << e.what();
  }
  fs::remove_all(d);
}

}  // namespace
}  // namespace dozer::report
