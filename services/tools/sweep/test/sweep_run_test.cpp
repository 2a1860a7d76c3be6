// dozer-sim's in-process overrides (--control-set, --scenario-set, --mapping-set) on short runs of
// gentle (20 s of plant time each, ~1 s), and dozer-sweep end to end on a tiny spec: a failing run
// is a row with its status and log, counted in the tables, and makes the exit status 1.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "dozer/sweep/stats.hpp"

namespace fs = std::filesystem;
namespace sweep = dozer::sweep;
using ::testing::HasSubstr;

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

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("dozer_sweep_run_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d.parent_path());
  return d;
}

double figure(const fs::path& run_dir, const std::string& name) {
  for (const auto& f : sweep::parse_summary(read(run_dir / "summary.json")))
    if (f.name == name) return f.value;
  ADD_FAILURE() << "no " << name << " in " << run_dir;
  return 0.0;
}

// A 20 s in-process gentle run with `extra` options; returns its folder.
fs::path sim(const std::string& name, const std::string& extra) {
  const fs::path d = temp_dir(name);
  const std::string cmd = std::string(DOZER_SIM_EXE) + " --in-process --scenario config/scenarios/gentle.yaml --duration 20 --out " +
                          d.string() + " " + extra + " > " + d.string() + ".log 2>&1";
  EXPECT_EQ(run(cmd), 0) << read(d.string() + ".log");
  return d;
}

}  // namespace

TEST(SimOverrides, SetsChangeTheirFigureAndRepeatExactly) {
  const fs::path base = sim("base", "");
  // A slower operator: less distance in the same 20 s (gentle drives 0.45 m/s).
  const fs::path slow = sim("slow", "--scenario-set driver.speed=0.3");
  EXPECT_LT(figure(slow, "distance_m"), figure(base, "distance_m") - 1.0);
  // A steeper dig (eq. 8 dig_slope −0.05 → −0.1) loads the blade sooner: another load error over
  // the engaged period (20 s: the target is not reached yet); the same override again gives the same figure.
  const fs::path kf = sim("kf", "--control-set control.blade.dig_slope=-0.1 --mapping-set mapping.path.period=1.0");
  const fs::path kf2 = sim("kf2", "--control-set control.blade.dig_slope=-0.1 --mapping-set mapping.path.period=1.0");
  EXPECT_NE(figure(kf, "load_rms_error"), figure(base, "load_rms_error"));
  EXPECT_EQ(figure(kf, "load_rms_error"), figure(kf2, "load_rms_error"));
  EXPECT_EQ(figure(kf, "zd_roughness"), figure(kf2, "zd_roughness"));
  const std::string ov = read(kf / "overrides.yaml");
  EXPECT_THAT(ov, HasSubstr("control.blade.dig_slope=-0.1"));
  EXPECT_THAT(ov, HasSubstr("mapping.path.period=1.0"));
  EXPECT_FALSE(fs::exists(base / "overrides.yaml"));
}

TEST(SimOverrides, BadKeysAndValuesNameFileOptionAndValue) {
  const fs::path d = temp_dir("bad");
  auto error_of = [&](const std::string& extra) {
    const std::string log = d.string() + ".log";
    EXPECT_EQ(run(std::string(DOZER_SIM_EXE) + " --in-process --scenario config/scenarios/gentle.yaml " + extra + " > " +
                  log + " 2>&1"),
              2)
        << extra;
    return read(log);
  };
  EXPECT_THAT(error_of("--control-set control.blade.kf=1"),
              HasSubstr("config/control.yaml (--control-set control.blade.kf=1): control.blade.kf: unknown key "
                        "(did you mean 'k_f'?)"));
  EXPECT_THAT(error_of("--scenario-set driver.speed=fast"),
              HasSubstr("config/scenarios/gentle.yaml (--scenario-set driver.speed=fast): driver.speed = fast: "
                        "expected a number"));
  EXPECT_THAT(error_of("--mapping-set mapping.nope=3"),
              HasSubstr("config/mapping.yaml (--mapping-set mapping.nope=3): mapping.nope: unknown key"));
  EXPECT_THAT(error_of("--control-set novalue"), HasSubstr("(--control-set novalue): expected key.path=value"));
  // Only the in-process mode reads these files.
  const std::string log = d.string() + ".rt.log";
  EXPECT_EQ(run(std::string(DOZER_SIM_EXE) + " --control-set control.blade.k_f=1 > " + log + " 2>&1"), 2);
  EXPECT_THAT(read(log), HasSubstr("are for --in-process runs"));
}

TEST(SweepTool, FailedRunIsRecordedCountedAndFailsTheExitStatus) {
  const fs::path d = temp_dir("sweep");
  const fs::path spec = d.parent_path() / "tiny_spec.yaml";
  std::ofstream(spec) << "scenarios: [config/scenarios/gentle.yaml]\n"
                         "seeds: [1]\n"
                         "feedforward: [on]\n"
                         "pass_length: 2.5\n"
                         "sets:\n"
                         "  broken: {control: [control.blade.kf=1]}\n"
                         "goals:\n"
                         "  - figures: {faults: {worst_max: 0}}\n";
  const std::string log = d.string() + ".log";
  const std::string cmd = std::string(DOZER_SWEEP_EXE) + " " + spec.string() + " --jobs 2 --sim " + DOZER_SIM_EXE +
                          " --out " + d.string();
  EXPECT_EQ(run(cmd + " > " + log + " 2>&1"), 1) << read(log);
  const std::string out = read(log);
  EXPECT_THAT(out, HasSubstr("gentle broken ff on seed 1: failed"));  // the progress line (no TTY)
  EXPECT_THAT(out, HasSubstr("FAIL gentle broken ff on: runs failed"));
  const std::string runs = read(d / "runs.csv");
  EXPECT_THAT(runs, HasSubstr("gentle,baseline,on,1,ok,0,"));
  EXPECT_THAT(runs, HasSubstr("gentle,broken,on,1,failed,2,"));
  EXPECT_THAT(runs, HasSubstr("runs/gentle/broken/ff-on/seed-1/sim.log"));
  EXPECT_THAT(read(d / "runs/gentle/broken/ff-on/seed-1/sim.log"), HasSubstr("unknown key"));
  const std::string md = read(d / "table.md");
  EXPECT_THAT(md, HasSubstr("| figure | baseline ff on | broken ff on |"));
  EXPECT_THAT(md, HasSubstr("| runs (failed) | 1 (0) | 1 (1) |"));
  EXPECT_TRUE(fs::exists(d / "table.csv"));
  // Again into the same folder: allowed (it is a sweep's folder); with only the baseline every
  // run and goal is met, so --check passes.
  EXPECT_EQ(run(cmd + " --set baseline --check > " + log + " 2>&1"), 0) << read(log);
  EXPECT_FALSE(fs::exists(d / "runs/gentle/broken")) << "the earlier sweep's runs are gone";
  // A folder that is not a sweep's is refused.
  EXPECT_EQ(run(std::string(DOZER_SWEEP_EXE) + " " + spec.string() + " --out " + d.parent_path().string() + " > " +
                log + " 2>&1"),
            2);
  EXPECT_THAT(read(log), HasSubstr("not a sweep's folder"));
}
