// libFuzzer target: a file of dozer-mapping's map store (services/mapping/store, layout in
// file_store.hpp) read back as on a restart: FileTileStore::load() of "tile_0_0.dzt" in a
// private folder, which checks the file and renames a bad one to "*.rejected". The file is
// written twice per input: as given, and with its three CRC-32C fields recomputed (header, codec
// data, counts) when the sizes allow it, so the fuzzer reaches the tile decoder and the cell
// conversion. Property: a loaded tile is the key its name says, with finite cells or empty ones.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "dozer/mapping/file_store.hpp"
#include "dozer/maptile/crc32c.hpp"

namespace {

namespace fs = std::filesystem;
using dozer::mapping::FileTileStore;

FileTileStore& store() {
  static std::unique_ptr<FileTileStore> s = [] {
    const fs::path dir = fs::temp_directory_path() / ("dozer_fuzz_store_" + std::to_string(getpid()));
    fs::remove_all(dir);
    return std::make_unique<FileTileStore>(dir, 0.2, 2);
  }();
  return *s;
}

void put_u32(std::vector<std::uint8_t>& b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint32_t get_u32(const std::vector<std::uint8_t>& b, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t{b[at + static_cast<std::size_t>(i)]} << (8 * i);
  return v;
}

void load(const std::vector<std::uint8_t>& bytes) {
  FileTileStore& s = store();
  const dozer::mapping::TileKey key{0, 0};
  {
    std::ofstream out(s.path_of(key), std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }
  dozer::mapping::Tile t;
  if (!s.load(key, t)) return;
  if (!(t.key == key)) std::abort();
  for (const auto& c : t.cells) {
    if (c.observed() && (!std::isfinite(c.z) || !std::isfinite(c.variance))) std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  std::vector<std::uint8_t> bytes(data, data + size);
  load(bytes);
  constexpr std::size_t kHeader = 48, kCells = 64 * 64;
  if (bytes.size() < kHeader + kCells + 4) return 0;
  const std::size_t n_data = get_u32(bytes, 36);
  if (n_data > bytes.size() - kHeader - kCells - 4) return 0;
  bytes.resize(kHeader + n_data + kCells + 4);  // the size the header says
  using dozer::maptile::crc32c;
  put_u32(bytes, 40, crc32c({bytes.data() + kHeader, n_data}));
  put_u32(bytes, 44, crc32c({bytes.data(), 44}));
  put_u32(bytes, bytes.size() - 4, crc32c({bytes.data() + kHeader + n_data, kCells}));
  load(bytes);
  return 0;
}
