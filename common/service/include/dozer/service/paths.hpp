#pragma once
// Where a dozer program finds its default files (config, scenarios, machine parameters) when it
// is not told a path, so the same binary works from the source tree and installed from the
// Debian packages, from any working directory.
//
// A default is written as a source-tree relative path ("config/mapping.yaml",
// "config/scenarios/flat.yaml"). Candidates, first existing wins:
//   1. the path itself, relative to the working directory (the source tree: `make demo`);
//   2. <build>/../<path> for an executable in <build>/bin/ of a build tree (recognised by
//      <build>/CMakeCache.txt), i.e. the source tree a build directory sits in;
//   3. for "config/REST": <sysconfdir>/REST (installed: /etc/dozer/mapping.yaml);
//   4. <exe>/../share/dozer/<path> (installed: /usr/share/dozer/config/scenarios/flat.yaml).
// Absolute paths are returned unchanged.

#include <filesystem>
#include <string>
#include <vector>

namespace dozer::service {

// Compiled-in system configuration directory of an installed dozer (CMake cache variable
// DOZER_SYSCONFDIR, default /etc/dozer).
const char* sysconfdir();

struct SearchDirs {
  std::filesystem::path executable_dir;  // directory of the running executable; empty: unknown
  std::filesystem::path sysconfdir;      // /etc/dozer; empty: skip candidate 3
};

// The search directories of this process: /proc/self/exe's directory and sysconfdir().
SearchDirs default_search_dirs();

// Candidates 1-4 above for `relative`, in order (only the ones that apply; not checked for
// existence). An absolute path yields itself only.
std::vector<std::filesystem::path> data_file_candidates(const std::filesystem::path& relative,
                                                        const SearchDirs& dirs);

// The first existing regular file among the candidates; `relative` unchanged when none exists
// (so the caller's "cannot open" error names the path it was given).
std::filesystem::path find_data_file(const std::filesystem::path& relative,
                                     const SearchDirs& dirs = default_search_dirs());

}  // namespace dozer::service
