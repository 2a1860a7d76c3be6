// dozer-report on a short in-process run (dozer-sim --in-process, 20 s of the gentle scenario):
// the figures and report.html exist, the html references every figure and every summary value,
// and the recomputed summary agrees with the run's own. A folder that is not a run folder fails.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace {

std::string read(const fs::path& f) {
  std::ifstream in(f);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

int run(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

void expect_values_in(const nlohmann::ordered_json& j, const std::string& html, const std::string& prefix) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string key = prefix + it.key();
    if (it->is_object()) {
      expect_values_in(*it, html, key + ".");
      continue;
    }
    const std::string row = "<code>" + key + "</code></td><td class=\"v\">" + it->dump() + "</td>";
    EXPECT_NE(html.find(row), std::string::npos) << "summary value " << key << " = " << it->dump() << " not in the html";
  }
}

}  // namespace

TEST(ReportRun, ShortInProcessGentleRunGivesFiguresAndReport) {
  const fs::path d = fs::temp_directory_path() / ("dozer_report_run_test_" + std::to_string(::getpid()));
  fs::remove_all(d);
  const std::string sim = std::string(DOZER_SIM_EXE) + " --in-process --scenario config/scenarios/gentle.yaml --out " +
                          d.string() + " --duration 20 > " + (d.string() + ".sim.log") + " 2>&1";
  ASSERT_EQ(run(sim), 0) << read(d.string() + ".sim.log");
  const std::string summary_before = read(d / "summary.json");
  ASSERT_FALSE(summary_before.empty());

  const std::string log = d.string() + ".report.log";
  ASSERT_EQ(run(std::string(DOZER_REPORT_EXE) + " " + d.string() + " > " + log + " 2>&1"), 0) << read(log);
  EXPECT_EQ(read(d / "summary.json"), summary_before) << "an in-process run's summary.json is compared, not replaced";

  const std::string html = read(d / "report.html");
  ASSERT_FALSE(html.empty());
  for (const char* f : {"a_terrain", "b_load", "c_slip", "d_alpha_mode", "e_map"}) {
    const fs::path png = d / "figures" / (std::string(f) + ".png");
    ASSERT_TRUE(fs::exists(png)) << png;
    EXPECT_GT(fs::file_size(png), 5000u) << png << " looks empty";
    EXPECT_TRUE(fs::exists(d / "figures" / (std::string(f) + ".gp")));
    EXPECT_NE(html.find("src=\"figures/" + std::string(f) + ".png\""), std::string::npos) << f;
  }
  EXPECT_TRUE(fs::exists(d / "figures" / "control.dat"));
  EXPECT_TRUE(fs::exists(d / "figures" / "terrain.dat"));
  EXPECT_TRUE(fs::exists(d / "figures" / "map.dat"));
  EXPECT_FALSE(fs::exists(d / "figures" / "h_cutfill_design.png")) << "figure (h) without a design";
  expect_values_in(nlohmann::ordered_json::parse(summary_before), html, "");
  EXPECT_NE(html.find("agrees with the run's summary.json"), std::string::npos);
  fs::remove_all(d);
}

// Figure (h) of a run with a design (design_pad_gentle: a level pad at z = −0.06 m in I,
// docs/design.md): every cell of design_cutfill.dat is the same cell of map.dat minus the pad,
// and the caption gives the observed cells inside the design and the volumes still to cut/fill.
TEST(ReportRun, RunWithADesignDrawsTheMapAgainstTheDesign) {
  const fs::path d = fs::temp_directory_path() / ("dozer_report_design_test_" + std::to_string(::getpid()));
  fs::remove_all(d);
  const std::string sim = std::string(DOZER_SIM_EXE) +
                          " --in-process --scenario config/scenarios/design_pad_gentle.yaml --out " + d.string() +
                          " --duration 20 > " + (d.string() + ".sim.log") + " 2>&1";
  ASSERT_EQ(run(sim), 0) << read(d.string() + ".sim.log");
  const std::string log = d.string() + ".report.log";
  ASSERT_EQ(run(std::string(DOZER_REPORT_EXE) + " " + d.string() + " > " + log + " 2>&1"), 0) << read(log);
  const fs::path png = d / "figures" / "h_cutfill_design.png";
  ASSERT_TRUE(fs::exists(png)) << read(log);
  EXPECT_GT(fs::file_size(png), 5000u);
  const std::string html = read(d / "report.html");
  EXPECT_NE(html.find("src=\"figures/h_cutfill_design.png\""), std::string::npos);
  EXPECT_NE(html.find("observed cells inside design 'design_pad_gentle'"), std::string::npos);

  // Both files walk the same lattice in the same order; compare line by line.
  std::ifstream map(d / "figures" / "map.dat"), cf(d / "figures" / "design_cutfill.dat");
  std::string a, b;
  std::getline(map, a);
  std::getline(cf, b);
  std::size_t compared = 0;
  while (std::getline(map, a) && std::getline(cf, b)) {
    ASSERT_EQ(a.empty(), b.empty());
    if (a.empty()) continue;
    double xa, ya, xb, yb;
    char za[32], zb[32];
    ASSERT_EQ(std::sscanf(a.c_str(), "%lf %lf %31s", &xa, &ya, za), 3) << a;
    ASSERT_EQ(std::sscanf(b.c_str(), "%lf %lf %31s", &xb, &yb, zb), 3) << b;
    ASSERT_DOUBLE_EQ(xa, xb);
    ASSERT_DOUBLE_EQ(ya, yb);
    if (std::string(za) == "NaN") {
      EXPECT_EQ(std::string(zb), "NaN") << "a cut/fill value where the map has none at " << xa << ", " << ya;
      continue;
    }
    if (std::string(zb) == "NaN") continue;  // outside the pad
    EXPECT_NEAR(std::stod(zb), std::stod(za) + 0.06, 2e-3) << "at " << xa << ", " << ya;
    ++compared;
  }
  EXPECT_GT(compared, 1000u);
  fs::remove_all(d);
}

TEST(ReportRun, NotARunFolderExitsNonZeroWithAClearMessage) {
  const fs::path d = fs::temp_directory_path() / ("dozer_report_empty_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  const std::string log = d.string() + ".log";
  EXPECT_EQ(run(std::string(DOZER_REPORT_EXE) + " " + d.string() + " > " + log + " 2>&1"), 1);
  EXPECT_NE(read(log).find("not a run folder"), std::string::npos) << read(log);
  EXPECT_FALSE(fs::exists(d / "report.html"));
  fs::remove_all(d);
}
