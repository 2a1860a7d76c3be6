#include "truth_log.hpp"

#include <cmath>
#include <ctime>
#include <stdexcept>

namespace dozer::sim {

namespace fs = std::filesystem;

namespace {

std::string iso_utc(std::int64_t ns) {
  const std::time_t secs = static_cast<std::time_t>(ns / 1'000'000'000);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string json_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '"' || c == '\\') out.push_back('\\');
    if (static_cast<unsigned char>(c) >= 0x20) out.push_back(c);
  }
  return out;
}

}  // namespace

ProfileLine pass_line(const Scenario& sc, double margin) {
  return ProfileLine{sc.start_I.head<2>(),
                     {std::cos(sc.start_yaw), std::sin(sc.start_yaw)},
                     sc.pass_length + margin};
}

void write_profile(const fs::path& file,
                   const Terrain& terrain,
                   const ProfileLine& line,
                   double step) {
  std::FILE* f = std::fopen(file.c_str(), "w");
  if (f == nullptr) throw std::runtime_error(file.string() + ": cannot write");
  std::fputs("s,x,y,z_surface,z_frozen\n", f);
  const int n = static_cast<int>(std::floor(line.length / step + 1e-9));
  for (int i = 0; i <= n; ++i) {
    const double s = step * i;
    const Eigen::Vector2d p = line.a_I + s * line.u_I;
    std::fprintf(f, "%.3f,%.4f,%.4f,%.5f,%.5f\n", s, p.x(), p.y(),
                 terrain.surface_height(p.x(), p.y()), terrain.frozen_height(p.x(), p.y()));
  }
  std::fclose(f);
}

void write_meta(const fs::path& file,
                const RunMeta& m,
                std::span<const std::pair<const char*, std::uint64_t>> counters,
                const std::vector<std::pair<std::string, double>>& extra) {
  std::FILE* f = std::fopen(file.c_str(), "w");
  if (f == nullptr) throw std::runtime_error(file.string() + ": cannot write");
  std::fprintf(f, "{\n");
  std::fprintf(f, "  \"seed\": %llu,\n", static_cast<unsigned long long>(m.seed));
  std::fprintf(f, "  \"scenario\": \"%s\",\n", json_escape(m.scenario).c_str());
  std::fprintf(f, "  \"machine\": \"%s\",\n", json_escape(m.machine).c_str());
  std::fprintf(f, "  \"start_time\": \"%s\",\n", iso_utc(m.epoch_ns).c_str());
  std::fprintf(f, "  \"epoch_ns\": %lld,\n", static_cast<long long>(m.epoch_ns));
  std::fprintf(f, "  \"step_s\": %.6f,\n", m.step);
  std::fprintf(f, "  \"open_loop\": %s,\n", m.open_loop ? "true" : "false");
  std::fprintf(f, "  \"end_t_s\": %.3f,\n", m.end_t);
  std::fprintf(f, "  \"distance_m\": %.4f,\n", m.distance);
  std::fprintf(f, "  \"soil_moved_m3\": %.5f,\n", m.soil_moved);
  std::fprintf(f, "  \"mode\": \"%s\",\n", to_string(m.mode));
  std::fprintf(f, "  \"counters\": {\n");
  bool first = true;
  for (const auto& [name, value] : counters) {
    std::fprintf(f, "%s    \"%s\": %llu", first ? "" : ",\n", name,
                 static_cast<unsigned long long>(value));
    first = false;
  }
  for (const auto& [name, value] : extra) {
    std::fprintf(f, ",\n    \"%s\": %.17g", json_escape(name).c_str(), value);
  }
  std::fprintf(f, "\n  }\n}\n");
  std::fclose(f);
}

TruthLog::TruthLog(const fs::path& dir, double rate_hz) : dir_(dir), clock_(rate_hz) {
  fs::create_directories(dir);
  file_ = std::fopen((dir / "truth.csv").c_str(), "w");
  if (file_ == nullptr) throw std::runtime_error((dir / "truth.csv").string() + ": cannot write");
  std::setvbuf(file_, nullptr, _IOFBF, 1 << 20);
  std::fputs(
      "t,distance,x,y,z,roll,pitch,yaw,edge_x,edge_y,edge_z,beta,load_force,c_l,slip_l,slip_r,"
      "pile_volume,soil_moved,spool,spool_command,valve_timed_out,mode\n",
      file_);
}

void TruthLog::update(const Plant& plant, OperatorMode mode, bool force) {
  const PlantState& s = plant.state();
  bool due = force;
  while (clock_.due(s.t)) due = true;
  if (!due || file_ == nullptr) return;
  if (s.t >= next_soil_t_ || force) {
    soil_moved_ = plant.soil_moved_bank();
    next_soil_t_ = s.t + kSoilEvery;
  }
  std::fprintf(file_,
               "%.3f,%.4f,%.4f,%.4f,%.4f,%.5f,%.5f,%.5f,%.4f,%.4f,%.4f,%.5f,%.1f,%.4f,%.4f,%.4f,"
               "%.4f,%.4f,%.4f,%.4f,%d,%d\n",
               s.t, s.distance, s.p_IV_I.x(), s.p_IV_I.y(), s.p_IV_I.z(), s.roll, s.pitch, s.yaw,
               s.p_IE_I.x(), s.p_IE_I.y(), s.p_IE_I.z(), s.beta, s.load_force,
               s.load_force / plant.machine().weight(), s.slip[0], s.slip[1], s.pile_volume,
               soil_moved_, s.spool, s.spool_command, s.valve_timed_out ? 1 : 0,
               static_cast<int>(mode));
  ++rows_;
}

void TruthLog::close() {
  if (file_ != nullptr) {
    std::fclose(file_);
    file_ = nullptr;
  }
}

}  // namespace dozer::sim
