#include "dozer/report/report.hpp"
#include "dozer/report/surface.hpp"

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "dozer/design/grid.hpp"
#include "dozer/sim/runner.hpp"

namespace dozer::report {

namespace fs = std::filesystem;
using closedloop::ControlRecord;
using closedloop::RunRecording;
using nlohmann::ordered_json;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kMapMargin = 10.0;  // [m] map shown around the edge's track (as map.csv)

std::string num(double v) {
  if (!std::isfinite(v)) return "NaN";
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

void write_text(const fs::path& file, const std::string& text) {
  std::ofstream f(file);
  f << text;
  if (!f) throw std::runtime_error("cannot write " + file.string());
}

std::string read_text(const fs::path& file) {
  std::ifstream f(file);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

std::string html_escape(const std::string& s) {
  std::string o;
  for (const char c : s) {
    switch (c) {
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '&': o += "&amp;"; break;
      case '"': o += "&quot;"; break;
      default: o.push_back(c);
    }
  }
  return o;
}

std::string shell_quote(const std::string& s) {
  std::string o = "'";
  for (const char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return o + "'";
}

// Pass line from the profile rows: start p0 and unit direction in I.
struct PassLine {
  double x0 = 0.0, y0 = 0.0, dx = 1.0, dy = 0.0;
  double s(double x, double y) const { return (x - x0) * dx + (y - y0) * dy; }
};

double profile_at(const std::vector<closedloop::ProfileRow>& p, double s, bool frozen) {
  if (p.empty() || s < p.front().s || s > p.back().s) return kNaN;
  const auto it = std::lower_bound(p.begin(), p.end(), s, [](const closedloop::ProfileRow& r, double v) { return r.s < v; });
  if (it == p.begin()) return frozen ? it->z_frozen : it->z_surface;
  const auto& b = *it;
  const auto& a = *(it - 1);
  const double w = b.s > a.s ? (s - a.s) / (b.s - a.s) : 0.0;
  return frozen ? a.z_frozen + w * (b.z_frozen - a.z_frozen) : a.z_surface + w * (b.z_surface - a.z_surface);
}

const char* mode_color(int m) {
  switch (m) {
    case 0: return "0xbbbbbb";  // OFF
    case 1: return "0x88aadd";  // STANDBY
    case 2: return "0xe69f00";  // AUTO_LOADING
    case 3: return "0x009e73";  // AUTO_CARRYING
    case 4: return "0xd55e00";  // FAULT
    default: return "0x000000";
  }
}
const char* subtask_color(int s) {
  switch (s) {
    case 0: return "0xdddddd";  // NONE
    case 1: return "0xf0e442";  // LOADING
    case 2: return "0x56b4e9";  // CARRYING
    default: return "0x000000";
  }
}

const char* kPreamble =
    "set terminal pngcairo size 1100,420 font 'sans,10'\n"
    "set grid\n"
    "set key outside right top\n"
    "set xlabel 'distance travelled [m]'\n"
    "nan = NaN\n";

// Value range for an axis, finite values only, with a 10 % margin.
struct Range {
  double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  std::string gnuplot(const char* axis) const {
    if (!(hi >= lo)) return {};
    const double m = std::max(0.1 * (hi - lo), 0.01);
    return std::string("set ") + axis + " [" + num(lo - m) + ":" + num(hi + m) + "]\n";
  }
};

// Nearest-rank percentile of finite values (NaN for none).
double robust(std::vector<double> v, double p) {
  std::erase_if(v, [](double x) { return !std::isfinite(x); });
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const auto k = static_cast<std::size_t>(std::clamp(std::ceil(p / 100.0 * static_cast<double>(v.size())), 1.0,
                                                     static_cast<double>(v.size())));
  return v[k - 1];
}

struct Figure {
  std::string name;     // file stem
  std::string caption;
};

class FigureWriter {
 public:
  FigureWriter(const RunRecording& rec, const fs::path& dir) : rec_(rec), dir_(dir) {}

  std::vector<Figure> write_all(std::vector<std::string>& notes) {
    std::vector<Figure> figs;
    write_control_dat();
    const bool terrain = write_terrain_dat();
    if (!terrain) notes.emplace_back("figure (a): no profile_before/after.csv or truth.csv: terrain not drawn");
    figs.push_back(fig_a(terrain));
    figs.push_back(fig_b());
    figs.push_back(fig_c());
    figs.push_back(fig_d());
    const std::optional<MapGrid> map = run_map(notes);
    if (map) figs.push_back(fig_e(*map));
    if (auto f = fig_f(notes)) figs.push_back(*f);
    if (auto g = fig_g()) figs.push_back(*g);
    if (map) {
      if (auto h = fig_h(*map, notes)) figs.push_back(*h);
    }
    return figs;
  }

 private:
  void write_control_dat() {
    std::ostringstream o;
    o << "# distance t c_L_raw c_L_filtered c_Ld slip_left slip_right alpha z_G z_d z_edge z_edge_true mode "
         "subtask engaged\n";
    for (const ControlRecord& r : rec_.series.rows) {
      const bool auto_mode = r.mode == 2 || r.mode == 3;
      const bool has_path = r.path_age > 0.0;
      o << num(r.distance) << ' ' << num(r.t) << ' ' << num(r.c_L_raw) << ' ' << num(r.c_L_filtered) << ' '
        << num(r.c_Ld) << ' ' << num(r.slip_left) << ' ' << num(r.slip_right) << ' ' << num(r.alpha) << ' '
        << num(has_path ? r.z_G : kNaN) << ' ' << num(auto_mode ? r.z_d : kNaN) << ' ' << num(r.z_edge) << ' '
        << num(r.z_edge_true) << ' ' << r.mode << ' ' << r.subtask << ' ' << (r.engaged ? 1 : 0) << '\n';
    }
    write_text(dir_ / "control.dat", o.str());
    // Mode/subtask band: one box per record reaching halfway to its neighbours.
    std::ostringstream b;
    b << "# distance half_width mode_rgb subtask_rgb\n";
    const auto& rows = rec_.series.rows;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const double lo = i > 0 ? 0.5 * (rows[i - 1].distance + rows[i].distance) : rows[i].distance;
      const double hi = i + 1 < rows.size() ? 0.5 * (rows[i].distance + rows[i + 1].distance) : rows[i].distance;
      b << num(0.5 * (lo + hi)) << ' ' << num(std::max(0.5 * (hi - lo), 1e-4)) << ' ' << mode_color(rows[i].mode)
        << ' ' << subtask_color(rows[i].subtask) << '\n';
    }
    write_text(dir_ / "band.dat", b.str());
  }

  // Terrain under the true edge at each truth row: the pass line's profile at the edge's
  // projection onto it, before and after the pass.
  bool write_terrain_dat() {
    const auto& pb = rec_.profile_before;
    const auto& pa = rec_.profile_after;
    if (pb.size() < 2 || rec_.truth.empty()) return false;
    PassLine line;
    const double ex = pb.back().x - pb.front().x, ey = pb.back().y - pb.front().y;
    const double n = std::hypot(ex, ey);
    if (n <= 0.0) return false;
    line.dx = ex / n;
    line.dy = ey / n;
    line.x0 = pb.front().x - pb.front().s * line.dx;
    line.y0 = pb.front().y - pb.front().s * line.dy;
    std::ostringstream o;
    o << "# distance z_before z_after z_frozen (along the pass line under the true edge)\n";
    for (const auto& t : rec_.truth) {
      const double s = line.s(t.edge_x, t.edge_y);
      const double before = profile_at(pb, s, false), after = profile_at(pa, s, false);
      o << num(t.distance) << ' ' << num(before) << ' ' << num(after) << ' ' << num(profile_at(pb, s, true)) << '\n';
      terrain_z_.push_back(before);
      terrain_z_.push_back(after);
    }
    write_text(dir_ / "terrain.dat", o.str());
    return true;
  }

  Figure script(const std::string& name, const std::string& caption, const std::string& body) {
    write_text(dir_ / (name + ".gp"), std::string(kPreamble) + "set output '" + name + ".png'\n" + body);
    return {name, caption};
  }

  Figure fig_a(bool terrain) {
    // y range from the terrain, z_G, z_d and the true edge: the measured edge starts wherever
    // the EKF starts (metres off before it converges) and would squash the rest.
    Range y;
    for (const ControlRecord& r : rec_.series.rows) {
      y.add(r.z_edge_true);
      if (r.path_age > 0.0) y.add(r.z_G);
      if (r.mode == 2 || r.mode == 3) y.add(r.z_d);
    }
    for (double z : terrain_z_) y.add(z);
    std::string p = "set title '(a) terrain before and after the pass, nominal path z_G, reference z_d, edge'\n"
                    "set ylabel 'elevation in I [m]'\n" + y.gnuplot("yrange") + x_range() + "plot ";
    if (terrain) {
      p += "'terrain.dat' u 1:2 w l lw 2 lc rgb '#8c564b' t 'terrain before', "
           "'terrain.dat' u 1:3 w l lw 2 lc rgb '#bcbd22' t 'terrain after', ";
    }
    p += "'control.dat' u 1:9 w l lw 1.5 lc rgb '#1f77b4' t 'z_G nominal path', "
         "'control.dat' u 1:10 w l lw 1.5 lc rgb '#d62728' t 'z_d reference', "
         "'control.dat' u 1:11 w l lw 1 lc rgb '#2ca02c' t 'edge (measured)', "
         "'control.dat' u 1:12 w l lw 1 dt 2 lc rgb '#000000' t 'edge (true)'\n";
    return script("a_terrain", "(a) Terrain under the blade's edge before and after the pass (simulator "
                               "profile along the pass line), the nominal path z_G, the blade reference z_d "
                               "(automatic modes) and the edge height measured by the controller and true.",
                  p);
  }
  Figure fig_b() {
    return script("b_load",
                  "(b) Load coefficient c_L = F_L / W_v (eq. 12) raw and filtered by the adaptive EWMA (eq. 13), "
                  "with the target c_Ld.",
                  "set title '(b) load coefficient'\nset ylabel 'c_L [-]'\n" + x_range() +
                  "plot 'control.dat' u 1:3 w l lw 1 lc rgb '#aaaaaa' t 'c_L raw', "
                  "'control.dat' u 1:4 w l lw 2 lc rgb '#1f77b4' t 'c_L filtered', "
                  "'control.dat' u 1:5 w l lw 1.5 dt 2 lc rgb '#d62728' t 'c_{Ld} target'\n");
  }
  Figure fig_c() {
    return script("c_slip", "(c) Track slip left and right (eq. 15) with the full-slip threshold s_0 (eq. 10).",
                  "set title '(c) track slip'\nset ylabel 'slip [-]'\n" + x_range() + "s0 = " + num(rec_.series.s0) +
                      "\nplot 'control.dat' u 1:6 w l lw 1.5 lc rgb '#1f77b4' t 'slip left', "
                      "'control.dat' u 1:7 w l lw 1.5 lc rgb '#ff7f0e' t 'slip right', "
                      "s0 w l lw 1.5 dt 2 lc rgb '#d62728' t 's_0'\n");
  }
  Figure fig_d() {
    std::string p =
        "set multiplot\n" + x_range() +
        "set lmargin at screen 0.08\nset rmargin at screen 0.80\n"
        "set size 1,0.68\nset origin 0,0.32\nset title '(d) adaptive filter weight and mode'\n"
        "set ylabel '{/Symbol a} [-]'\nunset xlabel\nset format x ''\n"
        "plot 'control.dat' u 1:8 w l lw 1.5 lc rgb '#9467bd' t '{/Symbol a} (eq. 14)'\n"
        "set size 1,0.32\nset origin 0,0\nunset title\nset format x '%g'\nset xlabel 'distance travelled [m]'\n"
        "set yrange [0:2]\nset ytics ('subtask' 0.5, 'mode' 1.5)\nunset ylabel\nset grid noytics\n"
        "set key at screen 0.995,0.05 right bottom vertical Left reverse samplen 1 spacing 0.85 maxcols 1 font ',8'\n"
        "set style fill solid noborder\n"
        "plot 'band.dat' u 1:(1.5):2:(0.45):3 w boxxy lc rgb variable notitle, "
        "'band.dat' u 1:(0.5):2:(0.45):4 w boxxy lc rgb variable notitle";
    const std::pair<const char*, int> modes[] = {{"OFF", 0}, {"STANDBY", 1}, {"LOADING", 2}, {"CARRYING", 3}, {"FAULT", 4}};
    for (const auto& [n, m] : modes) {
      p += std::string(", nan w boxes lc rgb ") + mode_color(m) + " t 'mode " + n + "'";
    }
    const std::pair<const char*, int> subs[] = {{"none", 0}, {"loading", 1}, {"carrying", 2}};
    for (const auto& [n, s] : subs) {
      p += std::string(", nan w boxes lc rgb ") + subtask_color(s) + " t 'subtask " + n + "'";
    }
    p += "\nunset multiplot\n";
    return script("d_alpha_mode",
                  "(d) Weight α of the adaptive load filter (eq. 14); below, the controller's mode and subtask.",
                  std::string("set terminal pngcairo size 1100,480 font 'sans,10'\n") + p);
  }

  // The run's elevation map around the pass, on its cell lattice (figures (e) and (h)).
  struct MapGrid {
    std::map<std::pair<long, long>, double> z;  // (ix, iy) → z [m] in I; cell centre (i + 0.5)·res
    double res = 0.0;                          // [m/cell]
    long ix0 = 0, ix1 = 0, iy0 = 0, iy1 = 0;   // the lattice's bounds (inclusive)
    std::size_t cells = 0;
    std::string source;
    std::vector<double> zs;  // every cell's z, for the colour range
  };

  std::optional<MapGrid> run_map(std::vector<std::string>& notes) const {
    std::vector<closedloop::MapCell> cells;
    double res = 0.0;
    std::string source;
    std::error_code ec;
    if (fs::exists(rec_.dir / "map.csv", ec)) {
      cells = closedloop::load_map_csv(rec_.dir / "map.csv");
      source = "map.csv (the in-process map at the end of the run)";
    } else if (fs::is_directory(rec_.dir / "map-store", ec)) {
      MapStoreCells m = load_map_store(rec_.dir / "map-store");
      cells = std::move(m.cells);
      res = m.resolution;
      for (const auto& r : m.rejected) notes.push_back("map-store: " + r);
      source = "map-store/ (dozer-mapping's stored tiles, " + std::to_string(m.files) + " files)";
    } else {
      notes.emplace_back("figure (e): no map.csv or map-store/: elevation map not drawn");
      return std::nullopt;
    }
    // Around the edge's track, as map.csv is cut.
    double x_lo = 1e300, x_hi = -1e300, y_lo = 1e300, y_hi = -1e300;
    for (const auto& t : rec_.truth) {
      x_lo = std::min(x_lo, t.edge_x);
      x_hi = std::max(x_hi, t.edge_x);
      y_lo = std::min(y_lo, t.edge_y);
      y_hi = std::max(y_hi, t.edge_y);
    }
    if (!rec_.truth.empty()) {
      std::erase_if(cells, [&](const closedloop::MapCell& c) {
        return c.x < x_lo - kMapMargin || c.x > x_hi + kMapMargin || c.y < y_lo - kMapMargin || c.y > y_hi + kMapMargin;
      });
    }
    if (cells.empty()) {
      notes.emplace_back("figure (e): " + source + " holds no observed cell around the pass");
      return std::nullopt;
    }
    if (res <= 0.0) {  // map.csv: the smallest spacing of cell centres
      std::vector<double> xs;
      for (const auto& c : cells) xs.push_back(c.x);
      std::sort(xs.begin(), xs.end());
      double d = 1e300;
      for (std::size_t i = 1; i < xs.size(); ++i) {
        if (xs[i] - xs[i - 1] > 1e-6) d = std::min(d, xs[i] - xs[i - 1]);
      }
      res = d < 1e299 ? d : 0.2;
    }
    MapGrid m;
    m.res = res;
    m.source = source;
    m.cells = cells.size();
    m.ix0 = m.iy0 = std::numeric_limits<long>::max();
    m.ix1 = m.iy1 = std::numeric_limits<long>::min();
    for (const auto& c : cells) {
      const long ix = std::lround(std::floor(c.x / res)), iy = std::lround(std::floor(c.y / res));
      m.z[{ix, iy}] = c.z;
      m.zs.push_back(c.z);
      m.ix0 = std::min(m.ix0, ix);
      m.ix1 = std::max(m.ix1, ix);
      m.iy0 = std::min(m.iy0, iy);
      m.iy1 = std::max(m.iy1, iy);
    }
    return m;
  }

  Figure fig_e(const MapGrid& m) {
    const double res = m.res;
    const long ix0 = m.ix0, ix1 = m.ix1, iy0 = m.iy0, iy1 = m.iy1;
    const auto& grid = m.z;
    const std::string& source = m.source;
    std::ostringstream o;
    o << "# x y z [m] in I, cell centres; NaN = not observed\n";
    for (long iy = iy0; iy <= iy1; ++iy) {
      for (long ix = ix0; ix <= ix1; ++ix) {
        const auto it = grid.find({ix, iy});
        o << num((static_cast<double>(ix) + 0.5) * res) << ' ' << num((static_cast<double>(iy) + 0.5) * res) << ' '
          << num(it == grid.end() ? kNaN : it->second) << '\n';
      }
      o << '\n';
    }
    write_text(dir_ / "map.dat", o.str());
    std::ostringstream t;
    t << "# edge_x edge_y [m] in I (truth)\n";
    for (const auto& r : rec_.truth) t << num(r.edge_x) << ' ' << num(r.edge_y) << '\n';
    write_text(dir_ / "track.dat", t.str());
    std::string overlay;
    if (!rec_.edge_estimates.empty()) {
      std::ostringstream e;
      e << "# edge_x edge_y [m] in I (the controller's estimate, localization OK)\n";
      for (const auto& v : rec_.edge_estimates) {
        if (v.localization == 2) e << num(v.x) << ' ' << num(v.y) << '\n';
      }
      write_text(dir_ / "track_estimated.dat", e.str());
      overlay = ", 'track_estimated.dat' u 1:2 w l lw 1 dt 2 lc rgb '#d62728' t 'edge track (estimated)'";
    }
    const std::string n_cells = std::to_string(m.cells);
    // Image height for the map's aspect (size ratio −1) in a ~800 px wide plot area.
    const double aspect = static_cast<double>(iy1 - iy0 + 1) / static_cast<double>(ix1 - ix0 + 1);
    const int height = static_cast<int>(std::clamp(800.0 * aspect + 140.0, 320.0, 900.0));
    // Colour range over the 1st–99th percentile: a few dust or blade cells would wash it out.
    Range cb;
    cb.add(robust(m.zs, 1.0));
    cb.add(robust(m.zs, 99.0));
    return script("e_map",
                  "(e) Elevation map around the pass from " + source + ": " + n_cells +
                      " observed cells of " + num(res) + " m, coloured by elevation; the black line is the "
                      "true track of the blade's edge (red dashed, live runs: the controller's estimate).",
                  "set terminal pngcairo size 1100," + std::to_string(height) + " font 'sans,10'\n"
                  "set title '(e) elevation map around the pass (" + n_cells + " cells)'\n"
                  "set xlabel 'x in I [m]'\nset ylabel 'y in I [m]'\nset cblabel 'z in I [m]'\n"
                  "set size ratio -1\n" + cb.gnuplot("cbrange") + "set palette defined (0 '#2c7bb6', 1 '#abd9e9', 2 '#ffffbf', 3 '#fdae61', 4 '#d7191c')\n"
                  "plot 'map.dat' u 1:2:3 w image notitle, 'track.dat' u 1:2 w l lw 1.5 lc rgb '#000000' t 'edge track (true)'" +
                      overlay + "\n");
  }

  // (f) cut/fill: the as-built surface (as_built.csv) minus a reference surface — the ground
  // before the first pass as the survey saw it; the design surface plugs in as another
  // ReferenceSurface. Also exports the surface: RUN_DIR/as_built.tif (GDAL GeoTIFF, bands z and
  // cut_fill) and RUN_DIR/as_built_grid.csv.
  std::optional<Figure> fig_f(std::vector<std::string>& notes) {
    const fs::path file = rec_.dir / "as_built.csv";
    std::error_code ec;
    if (!fs::exists(file, ec)) {
      notes.emplace_back("figure (f): no as_built.csv: cut/fill not drawn, no GeoTIFF");
      return std::nullopt;
    }
    const AsBuilt ab = load_as_built_csv(file);
    if (ab.surface.known() == 0) {
      notes.emplace_back("figure (f): as_built.csv holds no cell");
      return std::nullopt;
    }
    const SurfaceGrid cf = cut_fill(ab.surface, reference_from(ab.reference));
    write_geotiff(rec_.dir / "as_built.tif", {&ab.surface, &cf}, {"z", "cut_fill"});
    write_surface_csv(rec_.dir / "as_built_grid.csv", {&ab.surface, &cf}, {"z", "cut_fill"});
    std::ostringstream o;
    o << "# x y cut_fill [m] (as-built − reference; < 0 cut), cell centres; NaN = unknown\n";
    double worst = 0.0;
    for (int iy = 0; iy < cf.ny; ++iy) {
      for (int ix = 0; ix < cf.nx; ++ix) {
        const double v = cf.at(ix, iy);
        if (std::isfinite(v)) worst = std::max(worst, std::abs(v));
        o << num(cf.cx(ix)) << ' ' << num(cf.cy(iy)) << ' ' << num(v) << '\n';
      }
      o << '\n';
    }
    write_text(dir_ / "cutfill.dat", o.str());
    const double lim = std::max(0.05, std::min(worst, 0.4));
    const double aspect = static_cast<double>(cf.ny) / static_cast<double>(std::max(1, cf.nx));
    const int height = static_cast<int>(std::clamp(800.0 * aspect + 140.0, 320.0, 900.0));
    return script("f_cutfill",
                  "(f) Cut/fill: the as-built surface (lidar map with the blade edge's path, dust left out) "
                  "minus the ground before the first pass, " + std::to_string(cf.known()) +
                      " cells; blue cut, red fill. Exported as as_built.tif (GeoTIFF) and as_built_grid.csv.",
                  "set terminal pngcairo size 1100," + std::to_string(height) + " font 'sans,10'\n"
                  "set title '(f) cut (-) / fill (+) against the ground before the first pass'\n"
                  "set xlabel 'x in I [m]'\nset ylabel 'y in I [m]'\nset cblabel 'as-built - reference [m]'\n"
                  "set size ratio -1\nset cbrange [" + num(-lim) + ":" + num(lim) + "]\n"
                  "set palette defined (-1 '#2166ac', 0 '#f7f7f7', 1 '#b2182b')\n"
                  "plot 'cutfill.dat' u 1:2:3 w image notitle, 'track.dat' u 1:2 w l lw 1 lc rgb '#000000' t 'edge track (true)'\n");
  }

  // (g) the final surface against the design (a run with a design: design_surface.csv of the
  // in-process loop, the plant's TRUE terrain at the end on a 0.1 m lattice inside the design;
  // docs/design.md "Design scenarios"): dz = z_true − z_design, and issue 16's figures on that
  // lattice — where a pass reached grade (the last crossing of the edge with control's reference
  // on the design) the share within ±3 cm, and anywhere the lowest dz (goal: ≥ −2 cm).
  std::optional<Figure> fig_g() {
    const fs::path file = rec_.dir / "design_surface.csv";
    std::ifstream in(file);
    if (!in) return std::nullopt;  // no design in this run
    std::string line;
    std::getline(in, line);
    if (line.rfind("x,y,z_true,z_design,dz", 0) != 0)
      throw std::runtime_error(file.string() + ":1: header '" + line + "', expected x,y,z_true,z_design,dz,graded,worked");
    std::ostringstream o, og;
    o << "# x y dz [m] (true final surface - design)\n";
    og << "# x y of the nodes where a pass reached grade\n";
    std::size_t n = 0, graded = 0, within = 0, below2 = 0, lineno = 1;
    double dz_min = std::numeric_limits<double>::infinity(), gmin = dz_min, gmax = -dz_min, xmin = 0.0, ymin = 0.0;
    double last_y = std::numeric_limits<double>::quiet_NaN();
    while (std::getline(in, line)) {
      ++lineno;
      double x, y, zt, zd, dz;
      int g = 0, w = 0;
      if (std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%d,%d", &x, &y, &zt, &zd, &dz, &g, &w) != 7)
        throw std::runtime_error(file.string() + ":" + std::to_string(lineno) + ": expected 7 numbers, got '" + line + "'");
      if (y != last_y && n > 0) o << '\n';  // gnuplot image: one block per row
      last_y = y;
      o << num(x) << ' ' << num(y) << ' ' << num(dz) << '\n';
      ++n;
      if (dz < dz_min) {
        dz_min = dz;
        xmin = x;
        ymin = y;
      }
      if (dz < -0.02) ++below2;
      if (g != 0) {
        ++graded;
        if (std::abs(dz) <= 0.03) ++within;
        gmin = std::min(gmin, dz);
        gmax = std::max(gmax, dz);
        if (static_cast<long>(std::lround(x * 10.0)) % 3 == 0 && static_cast<long>(std::lround(y * 10.0)) % 3 == 0)
          og << num(x) << ' ' << num(y) << '\n';
      }
    }
    if (n == 0) return std::nullopt;
    write_text(dir_ / "design_dz.dat", o.str());
    write_text(dir_ / "design_graded.dat", og.str() + (graded == 0 ? "nan nan\n" : ""));
    char figs[512];
    std::snprintf(figs, sizeof figs,
                  "reached grade at %zu of %zu lattice points, %.1f %% of them within ±3 cm (dz %.3f .. %.3f m); "
                  "lowest dz anywhere %.3f m at (%.1f, %.1f) m, %zu points more than 2 cm below",
                  graded, n, graded > 0 ? 100.0 * static_cast<double>(within) / static_cast<double>(graded) : 0.0,
                  graded > 0 ? gmin : 0.0, graded > 0 ? gmax : 0.0, dz_min, xmin, ymin, below2);
    return script("g_design",
                  std::string("(g) The final surface against the design: the plant's true terrain at the end minus the "
                              "design surface (design_surface.csv, 0.1 m lattice); blue below the design, red above, "
                              "dots where a pass reached grade (control's reference on the design). ") + figs + ".",
                  "set terminal pngcairo size 1100,420 font 'sans,10'\n"
                  "set title '(g) true final surface - design [m]'\n"
                  "set xlabel 'x in I [m]'\nset ylabel 'y in I [m]'\nset cblabel 'z_{true} - z_{design} [m]'\n"
                  "set size ratio -1\nset cbrange [-0.1:0.1]\n"
                  "set palette defined (-1 '#2166ac', -0.3 '#92c5de', 0 '#f7f7f7', 0.3 '#f4a582', 1 '#b2182b')\n"
                  "plot 'design_dz.dat' u 1:2:3 w image notitle, 'design_graded.dat' u 1:2 w dots lc rgb '#000000' "
                  "t 'reached grade', 'track.dat' u 1:2 w l lw 1 lc rgb '#404040' t 'edge track (true)'\n");
  }

  // (h) the map against the design: what dozer-mapping's cut/fill layer holds (map − design,
  // rt/dozer/map/cutfill, docs/design.md "Cut/fill"), from the run's map (map.csv in-process,
  // the decoded map-store/ tiles live) and the design the run's scenario names (scenario.yaml
  // in the run folder, or sim/scenario.yaml of a live run; its design file found as dozer-sim
  // finds it). > 0: above grade (to cut), < 0: below (to fill); the remaining volumes to cut
  // and to fill over the observed cells inside the design and the share within ±3 cm.
  std::optional<Figure> fig_h(const MapGrid& m, std::vector<std::string>& notes) {
    std::error_code ec;
    fs::path scenario;
    for (const fs::path& p : {rec_.dir / "scenario.yaml", rec_.dir / "sim" / "scenario.yaml"}) {
      if (fs::exists(p, ec)) {
        scenario = p;
        break;
      }
    }
    if (scenario.empty()) return std::nullopt;
    design::DesignGrid grid;
    try {
      const sim::RunnerInputs in = sim::load_runner_inputs(scenario);
      if (!in.design) return std::nullopt;  // no design in this run
      grid.build(*in.design, design::GridParams{m.res, 16U << 20}, design::content_id(*in.design));
    } catch (const std::exception& e) {
      notes.push_back(std::string("figure (h): the scenario's design not loaded: ") + e.what());
      return std::nullopt;
    }
    std::ostringstream o;
    o << "# x y z_map - z_design [m] (> 0 above grade: to cut), cell centres; NaN = unknown or outside\n";
    std::size_t n = 0, within = 0;
    double to_cut = 0.0, to_fill = 0.0, worst = 0.0;
    const double area = m.res * m.res;
    for (long iy = m.iy0; iy <= m.iy1; ++iy) {
      for (long ix = m.ix0; ix <= m.ix1; ++ix) {
        const double x = (static_cast<double>(ix) + 0.5) * m.res, y = (static_cast<double>(iy) + 0.5) * m.res;
        double v = kNaN;
        const auto it = m.z.find({ix, iy});
        const design::DesignSample d = grid.at(x, y);
        if (it != m.z.end() && d.valid) {
          v = it->second - d.z;
          ++n;
          if (std::abs(v) <= 0.03) ++within;
          (v > 0.0 ? to_cut : to_fill) += std::abs(v) * area;
          worst = std::max(worst, std::abs(v));
        }
        o << num(x) << ' ' << num(y) << ' ' << num(v) << '\n';
      }
      o << '\n';
    }
    if (n == 0) {
      notes.emplace_back("figure (h): no observed map cell inside the design");
      return std::nullopt;
    }
    write_text(dir_ / "design_cutfill.dat", o.str());
    char figs[512];
    std::snprintf(figs, sizeof figs,
                  "%zu observed cells inside design '%s', %.1f %% of them within ±3 cm of it; still to cut "
                  "%.2f m³, to fill %.2f m³ (bank, over those cells)",
                  n, grid.name().c_str(), 100.0 * static_cast<double>(within) / static_cast<double>(n), to_cut, to_fill);
    const double lim = std::max(0.05, std::min(worst, 0.4));
    const double aspect = static_cast<double>(m.iy1 - m.iy0 + 1) / static_cast<double>(m.ix1 - m.ix0 + 1);
    const int height = static_cast<int>(std::clamp(800.0 * aspect + 140.0, 320.0, 900.0));
    return script("h_cutfill_design",
                  std::string("(h) Cut/fill against the design, as dozer-mapping's cut/fill layer holds it: the elevation "
                              "map of (e) minus the design surface; red above grade (to cut), blue below (to fill). ") +
                      figs + ".",
                  "set terminal pngcairo size 1100," + std::to_string(height) + " font 'sans,10'\n"
                  "set title '(h) map - design: cut (+) / fill (-) still to do'\n"
                  "set xlabel 'x in I [m]'\nset ylabel 'y in I [m]'\nset cblabel 'z_{map} - z_{design} [m]'\n"
                  "set size ratio -1\nset cbrange [" + num(-lim) + ":" + num(lim) + "]\n"
                  "set palette defined (-1 '#2166ac', 0 '#f7f7f7', 1 '#b2182b')\n"
                  "plot 'design_cutfill.dat' u 1:2:3 w image notitle, 'track.dat' u 1:2 w l lw 1 lc rgb '#000000' "
                  "t 'edge track (true)'\n");
  }

  // The distance axis of every figure against distance (the band's boxes would widen it).
  std::string x_range() const {
    const auto& r = rec_.series.rows;
    if (r.empty() || !(r.back().distance > r.front().distance)) return {};
    return "set xrange [" + num(r.front().distance) + ":" + num(r.back().distance) + "]\n";
  }

  const RunRecording& rec_;
  fs::path dir_;
  std::vector<double> terrain_z_;
};

void run_gnuplot(const fs::path& dir, const std::string& name, const std::string& exe) {
  const std::string cmd = "cd " + shell_quote(dir.string()) + " && " + exe + " " + shell_quote(name + ".gp") + " 2> " +
                          shell_quote(name + ".log");
  const int rc = std::system(cmd.c_str());
  if (rc != 0) {
    std::string log = read_text(dir / (name + ".log"));
    if (log.size() > 600) log = log.substr(0, 600) + "…";
    throw std::runtime_error("gnuplot failed on " + (dir / (name + ".gp")).string() + " (status " +
                             std::to_string(WIFEXITED(rc) ? WEXITSTATUS(rc) : rc) + "): " + log);
  }
  std::error_code ec;
  if (fs::file_size(dir / (name + ".log"), ec) == 0) fs::remove(dir / (name + ".log"), ec);
}

// Flattens summary.json into (key, value) rows; nested objects as "outer.inner".
std::vector<std::pair<std::string, ordered_json>> flatten(const ordered_json& j, const std::string& prefix = {}) {
  std::vector<std::pair<std::string, ordered_json>> out;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (it->is_object()) {
      auto sub = flatten(*it, key);
      out.insert(out.end(), sub.begin(), sub.end());
    } else {
      out.emplace_back(key, *it);
    }
  }
  return out;
}

const std::map<std::string, std::string>& meanings() {
  static const std::map<std::string, std::string> m = {
      {"distance_m", "[m] distance travelled, whole run (passes.N: while engaged)"},
      {"t_start_s", "[s] the engagement's first record (passes.N)"},
      {"t_end_s", "[s] the engagement's last engaged record (passes.N)"},
      {"load_rms_error", "[-] RMS of c_L filtered − c_Ld after reaching"},
      {"load_max_overshoot", "[-] max(c_L filtered − c_Ld, 0) after reaching"},
      {"slip_max", "[-] max of max(slip L, slip R) after reaching"},
      {"full_slip_s", "[s] time with slip > s_0 after reaching"},
      {"edge_rmse_m", "[m] RMS of measured edge z − z_d after reaching"},
      {"edge_true_rmse_m", "[m] RMS of true edge z − z_d after reaching"},
      {"zd_roughness", "[1/m] RMS second difference of z_d(s) / step²"},
      {"valve_reversals_per_10m", "valve command sign changes per 10 m after reaching"},
      {"spool_reversals_per_10m", "oil flow reversals (true spool past the deadband) per 10 m after reaching"},
      {"soil_moved_m3", "[bank m³] soil cut during the run"},
      {"map_rmse_m", "[m] map − true surface of cells ahead of the blade"},
      {"path_age_max_s", "[s] max age of the path in use after reaching"},
      {"lidar_to_path_latency_ms.p50", "[ms] lidar frame → nominal path, median"},
      {"lidar_to_path_latency_ms.p99", "[ms] lidar frame → nominal path, p99"},
      {"loop_overruns", "control cycles over the period, whole run"},
      {"loop_compute_us_p99", "[µs] p99 control compute time, whole run"},
      {"faults", "entries into FAULT mode while engaged"},
      {"fault_flags", "OR of control fault flags while engaged"},
      {"feedforward_off_s", "[s] in automatic modes without the path feedforward"},
      {"fault_records", "20 ms records with a fault flag while engaged"},
      {"reached", "the load reached c_Ld while engaged"},
      {"t_reached_s", "[s] when it first did"},
      {"distance_reached_m", "[m] where it first did"},
      {"carrying", "subtask carrying seen after reaching"},
      {"design.graded_nodes", "terrain nodes where a pass reached grade (last edge crossing on the design floor)"},
      {"design.graded_fraction", "[-] of the nodes the edge worked in AUTO"},
      {"design.graded_within_3cm", "[-] share of those with |true z − design| ≤ 3 cm"},
      {"design.graded_dz_rms_m", "[m] RMS of true z − design where a pass reached grade"},
      {"design.dz_min_m", "[m] lowest true z − design anywhere in the design (goal ≥ −0.02)"},
      {"design.below_2cm_nodes", "terrain nodes more than 2 cm below the design"},
      {"design.edge_clearance_min_m", "[m] the true edge's lowest point above the design in AUTO"},
      {"design.reported_clearance_min_m", "[m] the same from control's estimate (ControlStatus design_clearance)"},
  };
  return m;
}

std::string html(const RunRecording& rec, const ordered_json& summary, const std::vector<Figure>& figs,
                 const ReportResult& res) {
  std::ostringstream h;
  const std::string title = "dozer run report: " + rec.dir.filename().string();
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" << html_escape(title)
    << "</title>\n<style>\n"
       "body{font-family:sans-serif;max-width:1160px;margin:1em auto;padding:0 1em;color:#222}\n"
       "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #ccc;padding:2px 8px;text-align:left}\n"
       "td.v{font-family:monospace;text-align:right}figure{margin:1.5em 0}img{max-width:100%}\n"
       "figcaption{font-size:0.9em;color:#444}.warn{color:#a00}\n</style>\n</head>\n<body>\n";
  h << "<h1>" << html_escape(title) << "</h1>\n<p>Run folder <code>" << html_escape(rec.dir.string())
    << "</code>, " << closedloop::to_string(rec.kind) << " run";
  if (!rec.scenario.empty()) h << ", scenario <code>" << html_escape(rec.scenario) << "</code>";
  h << ", " << rec.series.rows.size() << " control records";
  if (!rec.series.rows.empty()) {
    h << " over " << num(rec.series.rows.back().t - rec.series.rows.front().t) << " s";
  }
  h << ". Summary: <a href=\"summary.json\">summary.json</a> (keys: docs/results.md).</p>\n";
  // MCAP recordings of the run (dozer-spy record): open in Foxglove, replay with dozer-spy play.
  std::vector<std::filesystem::path> mcaps;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(rec.dir, ec)) {
    if (e.is_regular_file() && e.path().extension() == ".mcap") mcaps.push_back(e.path());
  }
  std::sort(mcaps.begin(), mcaps.end());
  if (!mcaps.empty()) {
    h << "<p>Recording (every topic, MCAP; open in Foxglove, replay with <code>dozer-spy play</code>, "
         "docs/spy.md):";
    for (const auto& m : mcaps) {
      const auto bytes = std::filesystem::file_size(m, ec);
      char mb[32];
      std::snprintf(mb, sizeof mb, "%.1f", static_cast<double>(ec ? 0 : bytes) / 1e6);
      h << " <a href=\"" << html_escape(m.filename().string()) << "\">" << html_escape(m.filename().string())
        << "</a> (" << mb << " MB)";
    }
    h << "</p>\n";
  }
  if (rec.kind == closedloop::RunKind::kInProcess) {
    if (res.disagreements.empty()) {
      h << "<p>Recomputed from control.csv: agrees with the run's summary.json.</p>\n";
    } else {
      h << "<p class=\"warn\">Recomputed from control.csv: differs from the run's summary.json in";
      for (const auto& k : res.disagreements) h << " <code>" << html_escape(k) << "</code>";
      h << ".</p>\n";
    }
  }
  h << "<h2>Summary</h2>\n<table>\n<tr><th>key</th><th>value</th><th>meaning</th></tr>\n";
  for (const auto& [k, v] : flatten(summary)) {
    // passes.N.figure: the figure's meaning, over engagement N alone.
    const std::size_t pass_dot = k.rfind("passes.", 0) == 0 ? k.find('.', 7) : std::string::npos;
    const auto it = meanings().find(pass_dot == std::string::npos ? k : k.substr(pass_dot + 1));
    h << "<tr><td><code>" << html_escape(k) << "</code></td><td class=\"v\">" << html_escape(v.dump())
      << "</td><td>" << html_escape(it != meanings().end() ? it->second : "") << "</td></tr>\n";
  }
  h << "</table>\n";
  if (!res.notes.empty()) {
    h << "<h3>Notes</h3>\n<ul>\n";
    for (const auto& n : res.notes) h << "<li>" << html_escape(n) << "</li>\n";
    h << "</ul>\n";
  }
  if (!rec.volumes.empty()) {
    auto f3 = [](double v) {
      if (!std::isfinite(v)) return std::string("–");
      char b[32];
      std::snprintf(b, sizeof b, "%.3f", v);
      return std::string(b);
    };
    h << "<h2>Volumes per pass</h2>\n<p>From the as-built surface before and after each pass "
         "(volumes.csv; docs/mapping.md \"As-built surface and volumes\"); truth: the simulator's "
         "terrain.</p>\n<table>\n<tr><th>pass</th><th>t [s]</th><th>cut [bank m³]</th><th>truth</th>"
         "<th>placed [loose m³]</th><th>truth</th><th>placed [bank m³]</th><th>carried [loose m³]</th>"
         "<th>truth</th><th>cut error</th></tr>\n";
    for (const auto& r : rec.volumes) {
      const bool t = std::isfinite(r.truth_cut_bank_m3) && r.truth_cut_bank_m3 > 0.0;
      char b[64];
      std::snprintf(b, sizeof b, "%+.1f %%", t ? 100.0 * (r.cut_bank_m3 / r.truth_cut_bank_m3 - 1.0) : 0.0);
      h << "<tr><td>" << r.pass << "</td><td class=\"v\">" << num(std::round(r.t_start)) << "–" << num(std::round(r.t_end))
        << "</td><td class=\"v\">" << f3(r.cut_bank_m3) << "</td><td class=\"v\">" << f3(r.truth_cut_bank_m3)
        << "</td><td class=\"v\">" << f3(r.placed_loose_m3) << "</td><td class=\"v\">"
        << f3(r.truth_placed_loose_m3) << "</td><td class=\"v\">" << f3(r.placed_bank_m3)
        << "</td><td class=\"v\">" << f3(r.carried_loose_m3) << "</td><td class=\"v\">"
        << f3(r.truth_carried_loose_m3) << "</td><td class=\"v\">" << (t ? b : "") << "</td></tr>\n";
    }
    h << "</table>\n";
  }
  h << "<h2>Figures (against distance travelled, like the paper's Fig. 5 and 6)</h2>\n";
  for (const Figure& f : figs) {
    h << "<figure><img src=\"figures/" << f.name << ".png\" alt=\"" << html_escape(f.caption)
      << "\"><figcaption>" << html_escape(f.caption) << " Data: <a href=\"figures/" << f.name
      << ".gp\">figures/" << f.name << ".gp</a>.</figcaption></figure>\n";
  }
  h << "</body>\n</html>\n";
  return h.str();
}

}  // namespace

std::vector<std::string> compare_summaries(const std::string& a_json, const std::string& b_json, double rel,
                                           double abs, const std::map<std::string, double>& rel_by_key) {
  const ordered_json a = ordered_json::parse(a_json);
  const ordered_json b = ordered_json::parse(b_json);
  const auto fa = flatten(a);
  const auto fb = flatten(b);
  std::map<std::string, ordered_json> mb(fb.begin(), fb.end());
  std::vector<std::string> diff;
  for (const auto& [k, va] : fa) {
    const auto it = mb.find(k);
    if (it == mb.end()) {
      diff.push_back(k + " (missing in the second)");
      continue;
    }
    const ordered_json& vb = it->second;
    if (va.is_number() && vb.is_number()) {
      const double x = va.get<double>(), y = vb.get<double>();
      const auto kr = rel_by_key.find(k);
      const double r = kr != rel_by_key.end() ? kr->second : rel;
      if (std::abs(x - y) > abs + r * std::max(std::abs(x), std::abs(y))) {
        diff.push_back(k + " (" + va.dump() + " vs " + vb.dump() + ")");
      }
    } else if (va != vb) {
      diff.push_back(k + " (" + va.dump() + " vs " + vb.dump() + ")");
    }
    mb.erase(it);
  }
  for (const auto& [k, v] : mb) diff.push_back(k + " (missing in the first)");
  return diff;
}

ReportResult write_report(const RunRecording& rec, const ReportOptions& o) {
  ReportResult res;
  res.summary = closedloop::summarize(rec);
  res.notes = rec.notes;
  const std::string computed = closedloop::to_json(res.summary);
  const fs::path summary_file = rec.dir / "summary.json";
  std::error_code ec;
  if (rec.kind == closedloop::RunKind::kInProcess && fs::exists(summary_file, ec)) {
    res.disagreements = compare_summaries(read_text(summary_file), computed, o.agree_rel, o.agree_abs,
                                          {{"zd_roughness", o.agree_rel_roughness}});
  } else {
    write_text(summary_file, computed);
    res.wrote_summary = true;
  }
  const fs::path fig_dir = rec.dir / "figures";
  fs::create_directories(fig_dir, ec);
  if (ec) throw std::runtime_error("cannot create " + fig_dir.string() + ": " + ec.message());
  FigureWriter w(rec, fig_dir);
  const std::vector<Figure> figs = w.write_all(res.notes);
  for (const Figure& f : figs) {
    if (o.plots) run_gnuplot(fig_dir, f.name, o.gnuplot);
    res.figures.push_back("figures/" + f.name + ".png");
  }
  const ordered_json summary = ordered_json::parse(read_text(summary_file));
  write_text(rec.dir / "report.html", html(rec, summary, figs, res));
  return res;
}

}  // namespace dozer::report
