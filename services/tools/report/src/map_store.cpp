// Reads dozer-mapping's tile files without the mapping service: the 48-byte header of
// FileTileStore, then common/maptile's codec bytes, then the per-cell counts.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

#include "dozer/maptile/codec.hpp"
#include "dozer/maptile/crc32c.hpp"
#include "dozer/report/report.hpp"

namespace dozer::report {

namespace fs = std::filesystem;

namespace {

constexpr std::size_t kHeader = 48;
constexpr std::size_t kCrcAt = 44;
constexpr std::uint8_t kFileVersion = 1;

template <class T>
T get(const std::vector<std::uint8_t>& b, std::size_t at) {
  T v;
  std::memcpy(&v, b.data() + at, sizeof v);  // little-endian host (x86-64, aarch64)
  return v;
}

}  // namespace

std::string parse_tile_file(const std::vector<std::uint8_t>& b, std::vector<closedloop::MapCell>& out,
                            double& resolution) {
  if (b.size() < kHeader) return "shorter than the header (" + std::to_string(b.size()) + " bytes)";
  if (std::memcmp(b.data(), "DZMS", 4) != 0) return "not a tile file (magic)";
  if (get<std::uint32_t>(b, kCrcAt) != maptile::crc32c(std::span<const std::uint8_t>(b.data(), kCrcAt))) {
    return "header checksum mismatch";
  }
  if (b[4] != kFileVersion) return "unknown version " + std::to_string(b[4]);
  const auto tx = get<std::int32_t>(b, 8);
  const auto ty = get<std::int32_t>(b, 12);
  const auto res = static_cast<double>(get<float>(b, 24));
  if (!(res > 0.0) || !std::isfinite(res)) return "resolution " + std::to_string(res) + " m";
  const auto n_data = get<std::uint32_t>(b, 36);
  if (b.size() < kHeader + static_cast<std::size_t>(n_data)) return "data shorter than the header says";
  maptile::TileLayers layers;
  const auto r = maptile::decode(std::span<const std::uint8_t>(b.data() + kHeader, n_data),
                                 get<std::uint32_t>(b, 40), layers);
  if (!r) return "tile data: " + std::string(maptile::to_string(r.error)) + " " + r.detail;
  const std::size_t n = layers.cells();
  if (b.size() != kHeader + n_data + n + 4) {
    return "size " + std::to_string(b.size()) + " bytes, expected " + std::to_string(kHeader + n_data + n + 4);
  }
  const std::span<const std::uint8_t> counts(b.data() + kHeader + n_data, n);
  if (maptile::crc32c(counts) != get<std::uint32_t>(b, b.size() - 4)) return "count checksum mismatch";
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(layers.z[i])) continue;
    const auto ix = static_cast<std::int64_t>(tx) * layers.cells_x + static_cast<std::int64_t>(i % layers.cells_x);
    const auto iy = static_cast<std::int64_t>(ty) * layers.cells_y + static_cast<std::int64_t>(i / layers.cells_x);
    closedloop::MapCell c;
    c.x = (static_cast<double>(ix) + 0.5) * res;
    c.y = (static_cast<double>(iy) + 0.5) * res;
    c.z = static_cast<double>(layers.z[i]);
    c.variance = static_cast<double>(layers.variance[i]);
    c.count = std::max<std::uint32_t>(counts[i], 1);
    out.push_back(c);
  }
  resolution = res;
  return {};
}

MapStoreCells load_map_store(const fs::path& dir) {
  MapStoreCells m;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return m;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (e.is_regular_file() && name.rfind("tile_", 0) == 0 && e.path().extension() == ".dzt") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  for (const fs::path& f : files) {
    std::ifstream in(f, std::ios::binary);
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    double res = 0.0;
    const std::size_t before = m.cells.size();
    const std::string why = parse_tile_file(bytes, m.cells, res);
    if (!why.empty()) {
      m.cells.resize(before);
      m.rejected.push_back(f.filename().string() + ": " + why);
      continue;
    }
    if (m.resolution > 0.0 && std::abs(res - m.resolution) > 1e-6) {
      m.cells.resize(before);
      m.rejected.push_back(f.filename().string() + ": resolution " + std::to_string(res) + " m differs from " +
                           std::to_string(m.resolution));
      continue;
    }
    m.resolution = res;
    ++m.files;
  }
  return m;
}

}  // namespace dozer::report
