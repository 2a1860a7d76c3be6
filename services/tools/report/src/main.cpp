// dozer-report RUN_DIR: summary.json, figures and report.html of a run folder (docs/report.md).
// Exit codes: 0 ok; 1 not a run folder, a malformed file or gnuplot failed (message on stderr);
// 2 bad arguments; 3 an in-process run's recomputed summary differs from its summary.json.
#include <yaml-cpp/yaml.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

#include "dozer/report/report.hpp"

namespace fs = std::filesystem;

namespace {

// control.period [s] and control.blade.s0 [-] from the controller's config, when it has them.
void read_control_config(const fs::path& file, double& period, double& s0) {
  const YAML::Node root = YAML::LoadFile(file.string());
  const YAML::Node c = root["control"];
  if (!c) throw std::runtime_error(file.string() + ": no section 'control'");
  if (c["period"]) period = c["period"].as<double>();
  if (c["blade"] && c["blade"]["s0"]) s0 = c["blade"]["s0"].as<double>();
  if (!(period > 0.0)) throw std::runtime_error(file.string() + ": control.period " + std::to_string(period) + " ≤ 0");
  if (!(s0 > 0.0 && s0 < 1.0)) throw std::runtime_error(file.string() + ": control.blade.s0 " + std::to_string(s0) + " outside (0, 1)");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dozer-report: summary.json, figures and report.html of a dozer run folder"};
  std::string run_dir, control_config;
  bool no_plots = false;
  std::string gnuplot = "gnuplot";
  app.add_option("RUN_DIR", run_dir, "run folder (dozer-sim --in-process --out DIR, or the demo's out/demo/<time>)")
      ->required();
  app.add_option("--control-config", control_config,
                 "controller config for s_0 and the period (default: RUN_DIR/control.yaml, else "
                 "config/control.yaml, else 0.15 / 5 ms)");
  app.add_flag("--no-plots", no_plots, "write the .dat and .gp files but do not run gnuplot");
  app.add_option("--gnuplot", gnuplot, "gnuplot executable");
  CLI11_PARSE(app, argc, argv);

  try {
    double period = 0.005, s0 = 0.15;
    fs::path cfg = control_config;
    if (cfg.empty()) {
      if (fs::exists(fs::path(run_dir) / "control.yaml")) {
        cfg = fs::path(run_dir) / "control.yaml";
      } else if (fs::exists("config/control.yaml")) {
        cfg = "config/control.yaml";
      }
    } else if (!fs::exists(cfg)) {
      std::fprintf(stderr, "dozer-report: --control-config %s: no such file\n", cfg.c_str());
      return 2;
    }
    if (!cfg.empty()) read_control_config(cfg, period, s0);

    const auto rec = dozer::closedloop::load_run(run_dir, s0, period);
    dozer::report::ReportOptions o;
    o.plots = !no_plots;
    o.gnuplot = gnuplot;
    const auto res = dozer::report::write_report(rec, o);
    std::printf("dozer-report: %s run, %zu control records, %zu figures%s\n", dozer::closedloop::to_string(rec.kind),
                rec.series.rows.size(), res.figures.size(), res.wrote_summary ? ", summary.json written" : "");
    for (const auto& n : res.notes) std::printf("  note: %s\n", n.c_str());
    std::printf("%s\n", (fs::path(run_dir) / "report.html").c_str());
    if (!res.disagreements.empty()) {
      std::fprintf(stderr, "dozer-report: recomputed summary differs from %s in:",
                   (fs::path(run_dir) / "summary.json").c_str());
      for (const auto& k : res.disagreements) std::fprintf(stderr, " %s", k.c_str());
      std::fprintf(stderr, "\n");
      return 3;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dozer-report: %s\n", e.what());
    return 1;
  }
  return 0;
}
