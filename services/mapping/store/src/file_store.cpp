#include "dozer/mapping/file_store.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "dozer/maptile/codec.hpp"
#include "dozer/maptile/crc32c.hpp"

namespace dozer::mapping {

namespace {

constexpr char kMagic[4] = {'D', 'Z', 'M', 'S'};
constexpr std::uint8_t kFileVersion = 1;
constexpr std::size_t kHeader = 48;
constexpr std::size_t kCrcAt = 44;

template <class T>
void put(std::vector<std::uint8_t>& b, std::size_t at, T v) {
  std::memcpy(b.data() + at, &v, sizeof(T));
}
template <class T>
T get(const std::vector<std::uint8_t>& b, std::size_t at) {
  T v;
  std::memcpy(&v, b.data() + at, sizeof(T));
  return v;
}

std::string file_name(const TileKey& k) {
  return "tile_" + std::to_string(k.tx) + "_" + std::to_string(k.ty) + ".dzt";
}

bool parse_name(const std::string& name, TileKey& k) {
  int tx = 0;
  int ty = 0;
  char tail[8] = {};
  if (std::sscanf(name.c_str(), "tile_%d_%d.%7s", &tx, &ty, tail) != 3) return false;
  if (std::string(tail) != "dzt" || name != file_name({tx, ty})) return false;
  k = {tx, ty};
  return true;
}

bool write_all(int fd, const std::vector<std::uint8_t>& bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace

FileTileStore::FileTileStore(std::filesystem::path directory, double resolution, std::size_t keep_rejected)
    : dir_(std::move(directory)), res_(resolution), keep_rejected_(keep_rejected) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec || !std::filesystem::is_directory(dir_)) {
    throw std::runtime_error("map store " + dir_.string() + ": cannot create the folder (" + ec.message() + ")");
  }
  const std::string lock = (dir_ / ".lock").string();
  lock_fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd_ < 0) {
    throw std::runtime_error("map store " + dir_.string() + ": cannot open " + lock + " (" + std::strerror(errno) + ")");
  }
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    char pid[32] = {};
    const ssize_t n = ::pread(lock_fd_, pid, sizeof pid - 1, 0);
    ::close(lock_fd_);
    lock_fd_ = -1;
    std::string holder = n > 0 ? std::string(pid, static_cast<std::size_t>(n)) : std::string("?");
    while (!holder.empty() && (holder.back() == '\n' || holder.back() == ' ')) holder.pop_back();
    if (err == EWOULDBLOCK) {
      throw std::runtime_error("map store " + dir_.string() + " is in use by another process (pid " + holder +
                               "): one dozer-mapping per store");
    }
    throw std::runtime_error("map store " + dir_.string() + ": cannot lock " + lock + " (" + std::strerror(err) + ")");
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(lock_fd_, 0) == 0) {
    [[maybe_unused]] const ssize_t n = ::pwrite(lock_fd_, pid.data(), pid.size(), 0);
  }
  prune();
}

FileTileStore::~FileTileStore() {
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the flock
}

std::size_t FileTileStore::prune() {
  std::error_code ec;
  std::vector<std::pair<std::filesystem::file_time_type, std::filesystem::path>> rejected;
  std::size_t n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir_, ec)) {
    std::error_code fe;
    if (!e.is_regular_file(fe)) continue;
    const auto& path = e.path();
    const std::string ext = path.extension().string();
    if (ext == ".tmp") {
      if (std::filesystem::remove(path, fe)) ++n;
    } else if (ext == ".rejected") {
      rejected.emplace_back(e.last_write_time(fe), path);
    }
  }
  if (rejected.size() > keep_rejected_) {
    std::sort(rejected.begin(), rejected.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    for (std::size_t i = keep_rejected_; i < rejected.size(); ++i) {
      std::error_code fe;
      if (std::filesystem::remove(rejected[i].second, fe)) ++n;
    }
  }
  counters_.pruned += n;
  return n;
}

std::filesystem::path FileTileStore::path_of(const TileKey& key) const { return dir_ / file_name(key); }

std::vector<std::uint8_t> FileTileStore::serialize(const Tile& tile) const {
  maptile::TileLayers layers;
  layers.resize(kTileCells, kTileCells);
  std::vector<std::uint8_t> counts(kCellsPerTile, 0);
  for (std::size_t i = 0; i < kCellsPerTile; ++i) {
    const Cell& c = tile.cells[i];
    if (!c.observed()) continue;
    layers.z[i] = c.z;
    layers.variance[i] = c.variance;
    layers.age[i] = std::max(0.0F, tile.newest_t - c.t);
    counts[i] = static_cast<std::uint8_t>(std::min<std::uint32_t>(c.count, 255));
  }
  std::vector<std::uint8_t> data;
  std::uint32_t crc = 0;
  if (!maptile::encode(layers, data, crc)) return {};
  std::vector<std::uint8_t> out(kHeader);
  std::memcpy(out.data(), kMagic, 4);
  out[4] = kFileVersion;
  put(out, 8, tile.key.tx);
  put(out, 12, tile.key.ty);
  put(out, 16, tile.revision);
  put(out, 24, static_cast<float>(res_));
  put(out, 28, origin() + static_cast<double>(tile.newest_t));
  put(out, 36, static_cast<std::uint32_t>(data.size()));
  put(out, 40, crc);
  put(out, kCrcAt, maptile::crc32c(std::span<const std::uint8_t>(out.data(), kCrcAt)));
  out.insert(out.end(), data.begin(), data.end());
  out.insert(out.end(), counts.begin(), counts.end());
  const std::uint32_t counts_crc = maptile::crc32c(counts);
  out.resize(out.size() + 4);
  put(out, out.size() - 4, counts_crc);
  return out;
}

std::string FileTileStore::parse(const std::vector<std::uint8_t>& b, const TileKey* expected, Tile& out) const {
  if (b.size() < kHeader) return "shorter than the header (" + std::to_string(b.size()) + " bytes)";
  if (std::memcmp(b.data(), kMagic, 4) != 0) return "not a tile file (magic)";
  const std::uint32_t header_crc = maptile::crc32c(std::span<const std::uint8_t>(b.data(), kCrcAt));
  if (get<std::uint32_t>(b, kCrcAt) != header_crc) return "header checksum mismatch";
  if (b[4] != kFileVersion) return "unknown version " + std::to_string(b[4]);
  const TileKey key{get<std::int32_t>(b, 8), get<std::int32_t>(b, 12)};
  if (expected != nullptr && !(key == *expected)) {
    return "holds tile (" + std::to_string(key.tx) + ", " + std::to_string(key.ty) + "), not the one its name says";
  }
  const auto res = get<float>(b, 24);
  if (std::abs(static_cast<double>(res) - res_) > 1e-6) {
    return "resolution " + std::to_string(res) + " m differs from the map's " + std::to_string(res_);
  }
  const auto t_ref = get<double>(b, 28);
  if (!std::isfinite(t_ref)) return "reference time not finite";
  const auto n_data = get<std::uint32_t>(b, 36);
  const std::size_t expect = kHeader + n_data + kCellsPerTile + 4;
  if (b.size() != expect) {
    return "size " + std::to_string(b.size()) + " bytes, header says " + std::to_string(expect) + " (torn write?)";
  }
  maptile::TileLayers layers;
  const auto r = maptile::decode(std::span<const std::uint8_t>(b.data() + kHeader, n_data),
                                 get<std::uint32_t>(b, 40), layers, kTileCells, kTileCells);
  if (!r) return "tile data: " + std::string(maptile::to_string(r.error)) + " " + r.detail;
  const std::span<const std::uint8_t> counts(b.data() + kHeader + n_data, kCellsPerTile);
  if (maptile::crc32c(counts) != get<std::uint32_t>(b, b.size() - 4)) return "count checksum mismatch";

  out.key = key;
  out.revision = get<std::uint64_t>(b, 16);
  out.dirty = false;
  const double t_ref_map = t_ref - origin();
  out.newest_t = static_cast<float>(t_ref_map);
  for (std::size_t i = 0; i < kCellsPerTile; ++i) {
    Cell& c = out.cells[i];
    if (!std::isfinite(layers.z[i])) {
      c = Cell{};
      continue;
    }
    c.z = layers.z[i];
    c.variance = layers.variance[i];
    c.t = static_cast<float>(t_ref_map - static_cast<double>(layers.age[i]));
    c.count = std::max<std::uint32_t>(counts[i], 1);
  }
  return {};
}

std::string FileTileStore::check(const std::filesystem::path& file, Tile* out) const {
  std::ifstream in(file, std::ios::binary);
  if (!in) return "cannot open";
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  TileKey key;
  const bool named = parse_name(file.filename().string(), key);
  Tile scratch;
  return parse(bytes, named ? &key : nullptr, out != nullptr ? *out : scratch);
}

bool FileTileStore::load(const TileKey& key, Tile& out) {
  const auto file = path_of(key);
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) return false;
  const std::string why = check(file, &out);
  if (!why.empty()) {
    ++counters_.rejected;
    last_rejection_ = file.filename().string() + ": " + why;
    std::filesystem::rename(file, file.string() + ".rejected", ec);
    out = Tile{};
    out.key = key;
    return false;
  }
  ++counters_.loaded;
  written_[key] = {out.revision, out.newest_t};
  if (audit_on_) audit_load(out);
  return true;
}

namespace {
constexpr auto kAuditCells = static_cast<std::size_t>(kCellsPerTile);
}  // namespace

void FileTileStore::audit_save(const Tile& tile) {
  Kept& k = kept_[tile.key];
  if (k.z.empty()) audit_.kept_bytes += kAuditCells * (2 * sizeof(float) + 1);
  k.z.resize(kAuditCells);
  k.variance.resize(kAuditCells);
  k.count.resize(kAuditCells);
  for (std::size_t i = 0; i < kAuditCells; ++i) {
    const Cell& c = tile.cells[i];
    k.z[i] = c.z;
    k.variance[i] = c.variance;
    k.count[i] = static_cast<std::uint8_t>(std::min<std::uint32_t>(c.count, 255));
  }
  audit_.kept = kept_.size();
}

void FileTileStore::audit_load(const Tile& tile) {
  const auto it = kept_.find(tile.key);
  if (it == kept_.end()) return;
  const Kept& k = it->second;
  ++audit_.compared;
  // Precision of the file: elevation to 1 mm (± half of it), variance on a log scale of 16
  // codes per octave (± half a code, 2.2 %; 3 % allowed for rounding at the code's edges); plus
  // the float rounding of z (a few ulp: 4e-7 relative).
  constexpr double kDz = 0.0005 + 1e-6;
  constexpr double kDzRel = 4e-7;
  constexpr double kVarRel = 0.03;
  bool equal = true;
  for (std::size_t i = 0; i < kAuditCells; ++i) {
    const Cell& c = tile.cells[i];
    const bool observed = k.count[i] != 0;
    if (observed != c.observed() || std::min<std::uint32_t>(c.count, 255) != k.count[i]) {
      equal = false;
      continue;
    }
    if (!observed) continue;
    const double dz = std::abs(static_cast<double>(c.z) - static_cast<double>(k.z[i]));
    const double dv = std::abs(static_cast<double>(c.variance) - static_cast<double>(k.variance[i])) /
                      std::max(static_cast<double>(k.variance[i]), 1e-12);
    audit_.max_dz = std::max(audit_.max_dz, dz);
    audit_.max_dvar_rel = std::max(audit_.max_dvar_rel, dv);
    if (dz > kDz + kDzRel * std::abs(static_cast<double>(k.z[i])) || dv > kVarRel) equal = false;
  }
  if (equal) ++audit_.equal;
  audit_.kept_bytes -= kAuditCells * (2 * sizeof(float) + 1);
  kept_.erase(it);
  audit_.kept = kept_.size();
}

bool FileTileStore::write_file(const Tile& tile, bool sync_dir) {
  const std::vector<std::uint8_t> bytes = serialize(tile);
  const auto file = path_of(tile.key);
  const std::string tmp = file.string() + ".tmp";
  // The step that failed and errno's text, for last_write_error().
  const char* step = nullptr;
  int err = 0;
  if (bytes.empty()) {
    step = "encode";
  } else {
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) {
      step = "open";
      err = errno;
    } else {
      if (!write_all(fd, bytes)) {
        step = "write";
        err = errno;
      } else if (::fsync(fd) != 0) {
        step = "fsync";
        err = errno;
      }
      if (::close(fd) != 0 && step == nullptr) {
        step = "close";
        err = errno;
      }
    }
    if (step == nullptr && std::rename(tmp.c_str(), file.c_str()) != 0) {
      step = "rename";
      err = errno;
    }
  }
  if (step != nullptr) {
    ++counters_.write_failed;
    failing_ = true;
    last_write_error_ = file.filename().string() + ": " + step + (err != 0 ? std::string(": ") + std::strerror(err) : "");
    ::unlink(tmp.c_str());
    return false;
  }
  failing_ = false;
  if (sync_dir) sync_directory();
  ++counters_.written;
  written_[tile.key] = {tile.revision, tile.newest_t};
  return true;
}

void FileTileStore::sync_directory() {
  const int fd = ::open(dir_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

bool FileTileStore::save(const Tile& tile) {
  const bool ok = write_file(tile, true);
  if (ok && audit_on_) audit_save(tile);
  return ok;
}

std::size_t FileTileStore::flush(const ElevationMap& map) {
  std::size_t n = 0;
  map.for_each_tile([&](const Tile& t) {
    const auto it = written_.find(t.key);
    if (it != written_.end() && it->second.first == t.revision && it->second.second == t.newest_t) return;
    if (write_file(t, false)) ++n;
  });
  if (n > 0) sync_directory();
  return n;
}

std::vector<TileKey> FileTileStore::keys() const {
  std::vector<TileKey> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir_, ec)) {
    TileKey k;
    if (e.is_regular_file() && parse_name(e.path().filename().string(), k)) out.push_back(k);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace dozer::mapping
