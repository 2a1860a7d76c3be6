// libFuzzer target: MapTile codec data (the `data` of a MapTile from DDS, a stored tile) through
// maptile::decode, every codec version (1, 2 and 3; the header says which). The CRC-32C is
// computed over the input, so the fuzzer reaches the decoder instead of stopping at the
// checksum; a second call with the tile geometry dozer-control expects (64 × 64) covers the
// dimension check. Property: a decoded tile has consistent layers, and a tile that the encoder
// takes back (version 3) decodes again with the same cells observed.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <vector>

#include "dozer/maptile/codec.hpp"
#include "dozer/maptile/crc32c.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  using namespace dozer::maptile;
  const std::span<const std::uint8_t> bytes(data, size);
  const std::uint32_t crc = crc32c(bytes);
  TileLayers expected;
  (void)decode(bytes, crc, expected, 64, 64);
  (void)decode(bytes, crc ^ 1u, expected);  // a wrong checksum is refused before decoding
  TileLayers tile;
  if (!decode(bytes, crc, tile)) return 0;
  const std::size_t n = static_cast<std::size_t>(tile.cells_x) * tile.cells_y;
  if (n == 0 || n > kMaxCells || tile.z.size() != n || tile.variance.size() != n ||
      tile.age.size() != n) {
    std::abort();
  }
  std::size_t observed = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isnan(tile.z[i])) continue;
    ++observed;
    if (!std::isfinite(tile.z[i]) || !(tile.variance[i] >= 0.0F) || !(tile.age[i] >= 0.0F)) {
      std::abort();
    }
  }
  std::vector<std::uint8_t> again;
  std::uint32_t again_crc = 0;
  if (!encode(tile, again, again_crc)) return 0;  // e.g. a variance beyond the v3 code range
  TileLayers back;
  if (!decode(again, again_crc, back)) std::abort();
  std::size_t observed_back = 0;
  for (const float z : back.z) observed_back += std::isnan(z) ? 0 : 1;
  if (back.cells_x != tile.cells_x || back.cells_y != tile.cells_y || observed_back != observed) {
    std::abort();
  }
  return 0;
}
