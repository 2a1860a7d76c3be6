#include "dozer/maptile/msg.hpp"

#include <string>

#include "dozer_msgs/msg/MapTile.h"

namespace dozer::maptile {

Result to_msg(const TileLayers& layers, const TilePlacement& where, dozer_msgs::msg::MapTile& msg,
              int zstd_level) {
  (void)zstd_level;
  return to_msg(layers, where, msg, EncodeOptions{});
}

Result to_msg(const TileLayers& layers, const TilePlacement& where, dozer_msgs::msg::MapTile& msg,
              const EncodeOptions& options) {
  std::uint32_t crc = 0;
  Result r = encode(layers, msg.data(), crc, options);
  if (!r) return r;
  if (msg.data().size() > dozer_msgs::msg::MapTile_Constants::MAX_DATA_BYTES) {
    return Result{Error::kBadInput, std::to_string(msg.data().size()) + " bytes exceed MAX_DATA_BYTES"};
  }
  msg.tile_ix(where.tile_ix);
  msg.tile_iy(where.tile_iy);
  msg.origin_x(where.origin_x);
  msg.origin_y(where.origin_y);
  msg.resolution(where.resolution);
  msg.cells_x(layers.cells_x);
  msg.cells_y(layers.cells_y);
  msg.encoding(dozer_msgs::msg::MapTile_Constants::ENCODING_Q_DELTA_ZSTD);
  msg.checksum(crc);
  return r;
}

Result from_msg(const dozer_msgs::msg::MapTile& msg, TileLayers& layers) {
  if (msg.encoding() != dozer_msgs::msg::MapTile_Constants::ENCODING_Q_DELTA_ZSTD) {
    return Result{Error::kBadHeader, "encoding " + std::to_string(msg.encoding()) + " is not Q_DELTA_ZSTD"};
  }
  if (msg.cells_x() == 0 || msg.cells_y() == 0) {
    return Result{Error::kWrongSize, "message has zero cells"};
  }
  return decode(msg.data(), msg.checksum(), layers, msg.cells_x(), msg.cells_y());
}

}  // namespace dozer::maptile
