#include "dozer/service/paths.hpp"

#ifndef DOZER_SYSCONFDIR
#error "DOZER_SYSCONFDIR must be defined by the build (common/service/CMakeLists.txt)"
#endif

namespace dozer::service {

namespace fs = std::filesystem;

const char* sysconfdir() { return DOZER_SYSCONFDIR; }

SearchDirs default_search_dirs() {
  SearchDirs d;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) d.executable_dir = exe.parent_path();
  d.sysconfdir = sysconfdir();
  return d;
}

std::vector<fs::path> data_file_candidates(const fs::path& relative, const SearchDirs& dirs) {
  std::vector<fs::path> out{relative};
  if (relative.empty() || relative.is_absolute()) return out;
  std::error_code ec;
  if (!dirs.executable_dir.empty()) {
    const fs::path build = dirs.executable_dir.parent_path();
    if (fs::is_regular_file(build / "CMakeCache.txt", ec)) {
      out.push_back(build.parent_path() / relative);
    }
  }
  auto it = relative.begin();
  if (!dirs.sysconfdir.empty() && it != relative.end() && *it == "config") {
    fs::path rest;
    for (++it; it != relative.end(); ++it) rest /= *it;
    if (!rest.empty()) out.push_back(dirs.sysconfdir / rest);
  }
  if (!dirs.executable_dir.empty()) {
    out.push_back(dirs.executable_dir.parent_path() / "share" / "dozer" / relative);
  }
  return out;
}

fs::path find_data_file(const fs::path& relative, const SearchDirs& dirs) {
  std::error_code ec;
  for (const auto& c : data_file_candidates(relative, dirs)) {
    if (fs::is_regular_file(c, ec)) return c;
  }
  return relative;
}

}  // namespace dozer::service
