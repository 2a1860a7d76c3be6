// summary.json's "worksite" object (docs/performance.md "Worksite scale").
#include "dozer/closedloop/worksite.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <sstream>

namespace dozer::closedloop {

std::string to_json(const WorksiteFigures& w) {
  std::ostringstream o;
  o.precision(6);
  const double mb = 1.0 / (1024.0 * 1024.0);
  const double map_mb_max = static_cast<double>(w.map_tiles_max * w.map_tile_bytes) * mb;
  const double map_mb_bound = static_cast<double>(w.map_tiles_bound * w.map_tile_bytes) * mb;
  const double mirror_mb_max = static_cast<double>(w.mirror_tiles_max * w.mirror_tile_bytes) * mb;
  const double ratio = [&] {
    return w.sim_time_s > 0.0 && w.wall_time_s > 0.0 ? w.sim_time_s / w.wall_time_s : 0.0;
  }();
  auto frac = [](double a, double b) { return b > 0.0 ? a / b : 0.0; };
  o << "{\n"
    << "    \"sim_time_s\": " << w.sim_time_s << ", \"wall_time_s\": " << w.wall_time_s
    << ", \"realtime_factor\": " << ratio << ",\n"
    << "    \"route_m\": " << w.route_m << ", \"extent_m\": [" << w.extent_x_m << ", "
    << w.extent_y_m << "], \"engagements\": " << w.engagements << ",\n"
    << "    \"mapping\": {\"tiles_resident_max\": " << w.map_tiles_max
    << ", \"tiles_resident_end\": " << w.map_tiles_end << ", \"tiles_bound\": " << w.map_tiles_bound
    << ", \"bound_ratio\": " << frac(static_cast<double>(w.map_tiles_max), static_cast<double>(w.map_tiles_bound))
    << ", \"tile_bytes\": " << w.map_tile_bytes << ", \"map_mb_max\": " << map_mb_max
    << ", \"map_mb_bound\": " << map_mb_bound
    << ", \"obstacle_mb_max\": " << static_cast<double>(w.obstacle_bytes_max) * mb
    << ", \"obstacle_mb_end\": " << static_cast<double>(w.obstacle_bytes_end) * mb << ",\n"
    << "                \"tiles_created\": " << w.tiles_created << ", \"tiles_evicted\": " << w.tiles_evicted
    << ", \"tiles_restored\": " << w.tiles_restored << ", \"store_written\": " << w.store_written
    << ", \"store_files\": " << w.store_files << "},\n"
    << "    \"restore_audit\": {\"compared\": " << w.restore_compared << ", \"equal\": " << w.restore_equal
    << ", \"equal_ratio\": " << frac(static_cast<double>(w.restore_equal), static_cast<double>(w.restore_compared))
    << ", \"max_dz_m\": " << w.restore_max_dz_m << ", \"max_dvar_rel\": " << w.restore_max_dvar_rel
    << ", \"audit_mb_max\": " << static_cast<double>(w.audit_bytes_max) * mb << "},\n"
    << "    \"control\": {\"mirror_tiles_max\": " << w.mirror_tiles_max
    << ", \"mirror_tiles_end\": " << w.mirror_tiles_end << ", \"mirror_tiles_bound\": " << w.mirror_tiles_bound
    << ", \"bound_ratio\": " << frac(static_cast<double>(w.mirror_tiles_max), static_cast<double>(w.mirror_tiles_bound))
    << ", \"tile_bytes\": " << w.mirror_tile_bytes << ", \"mirror_mb_max\": " << mirror_mb_max << "},\n"
    << "    \"tile_traffic\": {\"samples\": " << w.tile_samples << ", \"bytes\": " << w.tile_bytes
    << ", \"unregistered\": " << w.tiles_unregistered << ", \"kBps_mean\": " << w.tile_kBps_mean
    << ", \"kBps_peak\": " << w.tile_kBps_peak << "},\n"
    << "    \"sim\": {\"window_nodes\": " << w.sim_window_nodes << ", \"window_moves\": " << w.sim_window_moves
    << ", \"terrain_mb\": " << static_cast<double>(w.sim_terrain_bytes) * mb
    << ", \"nodes_outside\": " << w.sim_nodes_outside
    << ", \"outside_mb\": " << static_cast<double>(w.sim_outside_bytes) * mb << "},\n"
    << "    \"rss_peak_mb\": " << w.rss_peak_mb << ", \"rss_end_mb\": " << w.rss_end_mb << "\n  }";
  return o.str();
}

double rss_now_mb() {
  long pages_total = 0, pages_resident = 0;
  if (std::FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld %ld", &pages_total, &pages_resident) != 2) pages_resident = 0;
    std::fclose(f);
  }
  return static_cast<double>(pages_resident) * static_cast<double>(::sysconf(_SC_PAGESIZE)) /
         (1024.0 * 1024.0);
}

double rss_peak_mb() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // ru_maxrss in KiB on Linux
}

}  // namespace dozer::closedloop
