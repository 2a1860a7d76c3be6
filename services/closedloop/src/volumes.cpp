#include "dozer/closedloop/volumes.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "dozer/sim/plant.hpp"

namespace dozer::closedloop {

namespace {

// The columns of volumes.csv in file order.
template <class Row, class F>
void for_each_volume_column(Row& r, F&& f) {
  f("pass", r.pass);
  f("t_start", r.t_start);
  f("t_end", r.t_end);
  f("cut_bank_m3", r.cut_bank_m3);
  f("placed_loose_m3", r.placed_loose_m3);
  f("placed_bank_m3", r.placed_bank_m3);
  f("carried_loose_m3", r.carried_loose_m3);
  f("cells", r.cells);
  f("placed_est_loose_m3", r.placed_est_loose_m3);
  f("carried_est_loose_m3", r.carried_est_loose_m3);
  f("truth_cut_bank_m3", r.truth_cut_bank_m3);
  f("truth_placed_loose_m3", r.truth_placed_loose_m3);
  f("truth_carried_loose_m3", r.truth_carried_loose_m3);
}

double relative_error(double x, double truth) {
  if (!std::isfinite(truth) || !(std::abs(truth) > 1e-9)) return 0.0;
  return std::abs(x - truth) / std::abs(truth);
}

}  // namespace

VolumeSummary summarize_volumes(const std::vector<PassVolumeRow>& rows) {
  VolumeSummary s;
  s.present = !rows.empty();
  s.passes = static_cast<int>(rows.size());
  for (const PassVolumeRow& r : rows) {
    s.cut_bank_m3 += r.cut_bank_m3;
    s.placed_loose_m3 += r.placed_loose_m3;
    if (std::isfinite(r.truth_cut_bank_m3)) s.truth_cut_bank_m3 += r.truth_cut_bank_m3;
    if (std::isfinite(r.truth_placed_loose_m3)) s.truth_placed_loose_m3 += r.truth_placed_loose_m3;
    s.volume_error_ratio = std::max(s.volume_error_ratio, relative_error(r.cut_bank_m3, r.truth_cut_bank_m3));
    s.placed_error_ratio =
        std::max(s.placed_error_ratio, relative_error(r.placed_loose_m3, r.truth_placed_loose_m3));
  }
  return s;
}

void write_volumes_csv(const std::filesystem::path& file, const std::vector<PassVolumeRow>& rows) {
  std::ofstream f(file);
  if (!f) throw std::runtime_error("cannot write " + file.string());
  f.precision(10);
  PassVolumeRow header;
  const char* sep = "";
  for_each_volume_column(header, [&](const char* name, const auto&) {
    f << sep << name;
    sep = ",";
  });
  f << '\n';
  for (const PassVolumeRow& r : rows) {
    sep = "";
    for_each_volume_column(r, [&](const char*, const auto& v) {
      f << sep;
      if constexpr (std::is_floating_point_v<std::decay_t<decltype(v)>>) {
        if (std::isnan(v)) {
          f << "nan";
        } else {
          f << v;
        }
      } else {
        f << v;
      }
      sep = ",";
    });
    f << '\n';
  }
  if (!f) throw std::runtime_error("cannot write " + file.string());
}

std::vector<PassVolumeRow> read_volumes_csv(const std::filesystem::path& file) {
  std::ifstream f(file);
  if (!f) throw std::runtime_error("cannot read " + file.string());
  std::string line;
  std::getline(f, line);
  std::vector<std::string> names;
  {
    std::stringstream ss(line);
    std::string n;
    while (std::getline(ss, n, ',')) names.push_back(n);
  }
  std::vector<PassVolumeRow> rows;
  int line_no = 1;
  while (std::getline(f, line)) {
    ++line_no;
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    if (cells.size() != names.size()) {
      throw std::runtime_error(file.string() + ":" + std::to_string(line_no) + ": " +
                               std::to_string(cells.size()) + " fields, expected " +
                               std::to_string(names.size()));
    }
    PassVolumeRow r;
    for_each_volume_column(r, [&](const char* name, auto& v) {
      const auto it = std::find(names.begin(), names.end(), name);
      if (it == names.end()) return;
      const std::string& text = cells[static_cast<std::size_t>(it - names.begin())];
      try {
        std::size_t used = 0;
        const double x = text == "nan" ? PassVolumeRow::kNaN : std::stod(text, &used);
        if (text != "nan" && used != text.size()) throw std::invalid_argument(text);
        v = static_cast<std::decay_t<decltype(v)>>(x);
      } catch (const std::exception&) {
        throw std::runtime_error(file.string() + ":" + std::to_string(line_no) + ": " + name +
                                 " = '" + text + "': not a number");
      }
    });
    rows.push_back(r);
  }
  return rows;
}

TruthVolumes::TruthVolumes(const sim::Plant& plant) {
  const sim::Terrain& t = plant.terrain();
  before_.resize(static_cast<std::size_t>(t.nx()) * static_cast<std::size_t>(t.ny()));
  for (int iy = 0; iy < t.ny(); ++iy)
    for (int ix = 0; ix < t.nx(); ++ix)
      before_[static_cast<std::size_t>(iy) * static_cast<std::size_t>(t.nx()) + static_cast<std::size_t>(ix)] =
          t.surface_at({ix, iy});
  initial_ = before_;
  released0_ = plant.state().released_loose_volume;
  t_start_ = plant.state().t;
}

double TruthVolumes::initial_surface(const sim::Terrain& t, double x, double y) const {
  const sim::NodeIndex n = t.nearest(x, y);
  return initial_[static_cast<std::size_t>(n.iy) * static_cast<std::size_t>(t.nx()) + static_cast<std::size_t>(n.ix)];
}

double TruthVolumes::snapshot_mean(const sim::Terrain& t, std::size_t k, double x, double y, double side) const {
  const double h = t.cell_size();
  double sum = 0.0;
  int n = 0;
  for (double yy = y - 0.5 * side + 0.5 * h; yy < y + 0.5 * side; yy += h) {
    for (double xx = x - 0.5 * side + 0.5 * h; xx < x + 0.5 * side; xx += h) {
      const sim::NodeIndex nd = t.nearest(xx, yy);
      sum += surfaces_[k][static_cast<std::size_t>(nd.iy) * static_cast<std::size_t>(t.nx()) + static_cast<std::size_t>(nd.ix)];
      ++n;
    }
  }
  return n > 0 ? sum / n : 0.0;
}

void TruthVolumes::close(const sim::Plant& plant) {
  const sim::Terrain& t = plant.terrain();
  Pass p;
  p.t_start = t_start_;
  p.t_end = plant.state().t;
  for (int iy = 0; iy < t.ny(); ++iy) {
    for (int ix = 0; ix < t.nx(); ++ix) {
      const std::size_t i = static_cast<std::size_t>(iy) * static_cast<std::size_t>(t.nx()) + static_cast<std::size_t>(ix);
      const double z = t.surface_at({ix, iy});
      const double d = z - before_[i];
      if (d < 0.0) p.cut_m3 -= d;
      if (d > 0.0) p.placed_m3 += d;
      before_[i] = z;
    }
  }
  if (keep_) surfaces_.push_back(before_);
  p.cut_m3 *= t.cell_area();
  p.placed_m3 *= t.cell_area();
  p.carried_loose_m3 = plant.state().released_loose_volume - released0_;
  released0_ = plant.state().released_loose_volume;
  t_start_ = p.t_end;
  passes_.push_back(p);
}

void TruthVolumes::on_step(const sim::Plant& plant) {
  if (plant.state().pass != pass_) {
    close(plant);
    pass_ = plant.state().pass;
  }
}

void TruthVolumes::finish(const sim::Plant& plant) {
  if (finished_) return;
  finished_ = true;
  close(plant);
  passes_.back().carried_loose_m3 += plant.state().pile_volume;
}

}  // namespace dozer::closedloop
