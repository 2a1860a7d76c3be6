#include "dozer/closedloop/volumes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace dozer::closedloop {
namespace {

TEST(Volumes, SummaryTakesTheWorstPassAgainstTruth) {
  PassVolumeRow a;
  a.cut_bank_m3 = 4.8;
  a.truth_cut_bank_m3 = 5.0;  // 4 % low
  a.placed_loose_m3 = 6.0;
  a.truth_placed_loose_m3 = 6.0;
  PassVolumeRow b = a;
  b.pass = 1;
  b.cut_bank_m3 = 3.3;
  b.truth_cut_bank_m3 = 3.0;  // 10 % high
  const VolumeSummary s = summarize_volumes({a, b});
  EXPECT_TRUE(s.present);
  EXPECT_EQ(s.passes, 2);
  EXPECT_NEAR(s.cut_bank_m3, 8.1, 1e-12);
  EXPECT_NEAR(s.truth_cut_bank_m3, 8.0, 1e-12);
  EXPECT_NEAR(s.volume_error_ratio, 0.1, 1e-12);
  EXPECT_NEAR(s.placed_error_ratio, 0.0, 1e-12);
  EXPECT_FALSE(summarize_volumes({}).present);
}

TEST(Volumes, CsvRoundTripKeepsNaNTruthAndNamesABadValue) {
  const auto dir = std::filesystem::temp_directory_path() / "dozer_volumes_test";
  std::filesystem::create_directories(dir);
  PassVolumeRow r;
  r.pass = 2;
  r.t_start = 10.5;
  r.cut_bank_m3 = 1.25;
  r.cells = 400;
  write_volumes_csv(dir / "volumes.csv", {r});
  const auto back = read_volumes_csv(dir / "volumes.csv");
  ASSERT_EQ(back.size(), 1U);
  EXPECT_EQ(back[0].pass, 2);
  EXPECT_DOUBLE_EQ(back[0].t_start, 10.5);
  EXPECT_DOUBLE_EQ(back[0].cut_bank_m3, 1.25);
  EXPECT_TRUE(std::isnan(back[0].truth_cut_bank_m3));
  {
    std::ofstream f(dir / "bad.csv");
    f << "pass,cut_bank_m3\n0,abc\n";
  }
  try {
    read_volumes_csv(dir / "bad.csv");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:2: cut_bank_m3 = 'abc'"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace dozer::closedloop
