// dozer-report (docs/report.md): from a run folder (closedloop::load_run) the summary, the
// figures like the paper's Fig. 5 and 6 against distance travelled, drawn with gnuplot, and
// report.html. Frames and units: I worksite ENU, SI (distances [m], heights [m] in I).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "dozer/closedloop/recording.hpp"

namespace dozer::report {

// The observed cells of dozer-mapping's map store folder (store.directory: tile_<tx>_<ty>.dzt,
// format in services/mapping/store/include/dozer/mapping/file_store.hpp), decoded with
// common/maptile's decoder. `resolution` [m/cell] is set from the files (0 without any).
// Files that fail a check are skipped and named in `rejected` ("file: reason").
struct MapStoreCells {
  std::vector<closedloop::MapCell> cells;
  double resolution = 0.0;
  std::size_t files = 0;
  std::vector<std::string> rejected;
};
MapStoreCells load_map_store(const std::filesystem::path& dir);

// Parses one tile file's bytes; "" and the cells appended to `out`, or the reason it is bad.
std::string parse_tile_file(const std::vector<std::uint8_t>& bytes, std::vector<closedloop::MapCell>& out,
                            double& resolution);

struct ReportOptions {
  bool plots = true;                  // run gnuplot (false: .dat and .gp only)
  std::string gnuplot = "gnuplot";    // executable
  double agree_rel = 1e-3;            // in-process: recomputed vs summary.json, relative …
  double agree_abs = 1e-6;            // … and absolute tolerance
  // zd_roughness: control.csv's distance has 6 significant digits (0.1 mm at 10 m); the second
  // difference of z_d over 0.1 m steps amplifies that to ~1 % of the figure.
  double agree_rel_roughness = 0.05;
};

struct ReportResult {
  closedloop::Summary summary;             // recomputed from the folder
  std::vector<std::string> figures;        // figure files, relative to the run folder
  std::vector<std::string> disagreements;  // in-process: keys where summary.json differs
  std::vector<std::string> notes;          // what was missing or approximated
  bool wrote_summary = false;              // summary.json written (live runs)
};

// Writes RUN_DIR/figures/*.{dat,gp,png}, RUN_DIR/summary.json (live runs; an in-process run's
// summary.json is compared, not replaced) and RUN_DIR/report.html. Throws
// closedloop::RunFolderError on a folder that is not a run folder, std::runtime_error when a
// file cannot be written or gnuplot fails (naming the script).
ReportResult write_report(const closedloop::RunRecording& rec, const ReportOptions& o = {});

// Keys of summary.json (in file order) whose values differ between the two JSON texts beyond
// the tolerance |a − b| ≤ abs + rel·max(|a|, |b|), each as "key (a vs b)"; a key missing on one
// side counts as differing ("key (missing in the first|second)").
// `rel_by_key` replaces `rel` for the keys it names.
std::vector<std::string> compare_summaries(const std::string& a_json, const std::string& b_json, double rel,
                                           double abs, const std::map<std::string, double>& rel_by_key = {});

}  // namespace dozer::report
