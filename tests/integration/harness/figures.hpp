// Two runs' summary figures side by side (a run against its reference: live vs in-process,
// secure vs unsecured): within a relative tolerance, the ratio as text, and the printed table
// the acceptance tests show. Header only; figures in their own units (docs/results.md).
#pragma once

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace dozer::itest {

struct FigurePair {
  const char* name;
  double run;        // the run under test
  double reference;  // the run it is compared with
};

// |run − reference| ≤ tolerance · |reference|; a zero reference needs a zero run.
inline bool within(const FigurePair& f, double tolerance) {
  if (f.reference == 0.0) return f.run == 0.0;
  return std::abs(f.run - f.reference) <= tolerance * std::abs(f.reference);
}

inline std::string ratio(double run, double reference) {
  if (reference == 0.0) return run == 0.0 ? "1 (both 0)" : "n/a (reference 0)";
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", run / reference);
  return b;
}

// One header line, then `compared` (marked within / OUTSIDE the tolerance) and `printed`
// (marked with `printed_note`), to stdout.
inline void print_figures(const char* run_name, const char* reference_name,
                          const std::vector<FigurePair>& compared, const std::vector<FigurePair>& printed,
                          double tolerance, const char* printed_note = "(not compared)") {
  const int pct = static_cast<int>(std::lround(tolerance * 100.0));
  std::printf("%-26s %12s %12s %12s\n", "figure", run_name, reference_name, "ratio");
  for (const FigurePair& f : compared) {
    std::printf("%-26s %12.5g %12.5g %12s  %s %d %%\n", f.name, f.run, f.reference, ratio(f.run, f.reference).c_str(),
                within(f, tolerance) ? "within" : "OUTSIDE", pct);
  }
  for (const FigurePair& f : printed) {
    std::printf("%-26s %12.5g %12.5g %12s  %s\n", f.name, f.run, f.reference, ratio(f.run, f.reference).c_str(),
                printed_note);
  }
  std::fflush(stdout);
}

}  // namespace dozer::itest
