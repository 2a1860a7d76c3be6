// libFuzzer target: dozer-control's MapTile intake (DdsIntake::on_tile: the mirror's geometry,
// stamp, distance and writer checks, then maptile::decode) with records (cdr.hpp) of CDR
// MapTile samples as they arrive from DDS; the record's first byte picks one of three writers.
// After each sample the mirror is looked up along a line through the machine's position.
// To let random bytes reach the decoder, the sample's checksum field is replaced by the
// CRC-32C of its data when the record's first byte has bit 7 set. Receiver clock: fixed.
// Property: every refused tile is counted under one reason; lookups are NaN or finite.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "cdr.hpp"
#include "dozer/control_rt/dds_intake.hpp"
#include "dozer/maptile/crc32c.hpp"
#include "dozer_msgs/msg/MapTilePubSubTypes.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  using namespace dozer::control_rt;
  constexpr std::int64_t kNow = 1'700'000'000'000'000'000;
  static const MapCheckParams params{};
  DdsIntake intake(params);
  intake.set_machine(6.4, 6.4);
  std::uint64_t received = 0;
  for (const auto& r : dozer::fuzz::records(data, size, 16)) {
    if (r.empty()) continue;
    dozer_msgs::msg::MapTile tile;
    if (!dozer::fuzz::from_cdr<dozer_msgs::msg::MapTilePubSubType>(r.subspan(1), tile)) continue;
    if ((r[0] & 0x80u) != 0) tile.checksum(dozer::maptile::crc32c(tile.data()));
    WriterId writer;
    writer.guid[15] = static_cast<std::uint8_t>(r[0] % 3);
    (void)intake.on_tile(tile, kNow, writer);
    ++received;
  }
  const DdsIntakeCounters& c = intake.counters();
  if (c.tiles_received != received ||
      c.tiles_rejected != c.tiles_rejected_geometry + c.tiles_rejected_far + c.tiles_rejected_stamp +
                              c.tiles_rejected_writer + c.tiles_rejected_full +
                              c.tiles_rejected_decode) {
    std::abort();
  }
  for (double x = -20.0; x <= 40.0; x += 0.37) {
    const double z = intake.mirror().elevation(x, 0.5 * x);
    if (!std::isnan(z) && !std::isfinite(z)) std::abort();
  }
  return 0;
}
