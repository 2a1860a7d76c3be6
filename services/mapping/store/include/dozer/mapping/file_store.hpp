// File-backed TileStore: one file per tile in a map store folder (config `store.directory`),
// written crash-safe (write "<name>.tmp", fsync it, rename over "<name>", fsync the folder), so
// a file is always either the old or the new tile, never a torn one. Used for eviction (the
// map's TileStore) and for persistence: flush() writes the tiles changed since their last write
// (periodically and on shutdown), and on start the service reloads every stored tile.
//
// File "tile_<tx>_<ty>.dzt" (little-endian):
//   header (48 bytes): "DZMS" | version u8 (1) | reserved u8[3] (0) | tx i32 | ty i32 |
//     revision u64 | resolution f32 [m/cell] | t_ref f64 [s] (absolute time of the tile's newest
//     update, origin + newest_t: the age reference) |
//     data_bytes u32 | data_crc u32 (CRC-32C of the codec data) | header_crc u32 (CRC-32C of
//     the 44 bytes before it)
//   data: the common/maptile codec (1 mm elevation, log-scale variance, age = t_ref − t)
//   counts: kCellsPerTile bytes, observation count per cell saturated at 255, then its CRC-32C.
// Cell times come back as t = t_ref − age on the map's clock (ElevationMap::time_origin()),
// so what a restart loses is the 0.1 s age quantum and the counts above 255.
// A file that fails any check is rejected with a reason (counted, last reason kept), renamed to
// "<name>.rejected" for inspection, and the tile starts empty; it never crashes the load.
//
// One writer per folder: the constructor takes an exclusive flock(2) on "<folder>/.lock" (it
// holds the writer's pid) and throws when another process holds it; the kernel drops the lock
// when the process ends, however it ends, so a crash never leaves the folder locked.
// Housekeeping (prune(), also run by the constructor): "*.tmp" files left by a crash between
// write and rename are removed, and at most keep_rejected "*.rejected" files are kept (the
// newest by modification time).
// A write that fails (full disk, folder gone, I/O error) is counted, its reason kept
// (last_write_error, with errno's text), and save() returns false, so the map keeps the tile in
// memory; failing() is true until a write succeeds again.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "dozer/mapping/elevation_map.hpp"
#include "dozer/mapping/tile.hpp"

namespace dozer::mapping {

struct StoreCounters {
  std::uint64_t written = 0;   // tile files written
  std::uint64_t loaded = 0;    // tile files loaded
  std::uint64_t rejected = 0;  // files that failed a check
  std::uint64_t write_failed = 0;  // tile writes that failed (each attempt)
  std::uint64_t pruned = 0;        // stale .tmp / surplus .rejected files removed
};

class FileTileStore final : public TileStore {
 public:
  static constexpr std::size_t kKeepRejected = 16;

  // Creates `directory` if needed and locks it (throws std::runtime_error naming it when
  // either fails: "... is in use by another process (pid N)" when locked), then prunes it.
  // `resolution` [m/cell] must match the stored tiles'. Cell times are converted through the
  // map's time origin (set_clock before the first save/load).
  FileTileStore(std::filesystem::path directory, double resolution, std::size_t keep_rejected = kKeepRejected);
  ~FileTileStore() override;
  FileTileStore(const FileTileStore&) = delete;
  FileTileStore& operator=(const FileTileStore&) = delete;

  // The map whose time origin converts cell times; must outlive the store's use.
  void set_clock(const ElevationMap* map) { clock_ = map; }

  bool load(const TileKey& key, Tile& out) override;
  // Writes the tile now (eviction): one crash-safe file. False when the write failed.
  bool save(const Tile& tile) override;
  // Writes every resident tile of `map` changed (revision or newest_t) since it was last written
  // (fsync per file, one folder fsync at the end). Returns how many were written.
  std::size_t flush(const ElevationMap& map);

  // Keys of the tile files present (valid or not, by name).
  std::vector<TileKey> keys() const;
  // Reads and checks one file; "" when it is a valid tile, else the reason.
  std::string check(const std::filesystem::path& file, Tile* out = nullptr) const;

  std::filesystem::path path_of(const TileKey& key) const;
  const std::filesystem::path& directory() const { return dir_; }
  const StoreCounters& counters() const { return counters_; }
  const std::string& last_rejection() const { return last_rejection_; }
  // Why the last failed write failed ("" before any), e.g. "tile_3_-1.dzt: write: No space left on device".
  const std::string& last_write_error() const { return last_write_error_; }
  // True while the newest write attempt failed.
  bool failing() const { return failing_; }
  // Removes stale "*.tmp" files and all but the newest keep_rejected "*.rejected" ones.
  // Returns how many files were removed.
  std::size_t prune();

  // Audit of eviction and restore (tests and the in-process worksite run, off by default): while
  // on, every tile handed to save() (an eviction) is kept in memory as it was (elevation,
  // variance, count: 9 bytes per cell), and the next load() of its key compares the tile read
  // back with it cell by cell, within the file's precision (elevation 1 mm, variance one code of
  // the log scale, count saturated at 255, the same cells observed); then the kept copy goes.
  struct Audit {
    std::uint64_t compared = 0;   // loads of an audited tile
    std::uint64_t equal = 0;      // of those: every cell within the file's precision
    double max_dz = 0.0;          // [m] largest |Δz| of an observed cell seen
    double max_dvar_rel = 0.0;    // largest |Δvariance| / variance seen
    std::size_t kept = 0;         // tiles kept now
    std::size_t kept_bytes = 0;   // [bytes] their memory
  };
  void set_audit(bool on) { audit_on_ = on; }
  const Audit& audit() const { return audit_; }

  // The file's bytes for a tile (exposed for tests): the format above.
  std::vector<std::uint8_t> serialize(const Tile& tile) const;
  // Parses bytes into `out`; "" or why not.
  std::string parse(const std::vector<std::uint8_t>& bytes, const TileKey* expected, Tile& out) const;

 private:
  bool write_file(const Tile& tile, bool sync_dir);
  void sync_directory();
  double origin() const { return clock_ != nullptr ? clock_->time_origin() : 0.0; }

  std::filesystem::path dir_;
  double res_;
  std::size_t keep_rejected_;
  int lock_fd_ = -1;
  std::string last_write_error_;
  bool failing_ = false;
  const ElevationMap* clock_ = nullptr;
  std::map<TileKey, std::pair<std::uint64_t, float>> written_;  // revision, newest_t
  StoreCounters counters_;
  std::string last_rejection_;
  struct Kept {
    std::vector<float> z, variance;
    std::vector<std::uint8_t> count;
  };
  void audit_save(const Tile& tile);
  void audit_load(const Tile& tile);
  bool audit_on_ = false;
  Audit audit_;
  std::map<TileKey, Kept> kept_;
};

}  // namespace dozer::mapping
