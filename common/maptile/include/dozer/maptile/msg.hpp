// Thin adapter between the tile codec and dozer_msgs::msg::MapTile: fills the message's
// geometry, encoding (ENCODING_Q_DELTA_ZSTD), data and checksum, and decodes it back after
// checking that the message's own fields agree with the encoded header.
#pragma once

#include <cstdint>

#include "dozer/maptile/codec.hpp"
#include "dozer_msgs/msg/MapTile.h"

namespace dozer::maptile {

// Where a tile sits in I: its key and its lower-left corner, resolution [m/cell].
struct TilePlacement {
  std::int32_t tile_ix = 0;
  std::int32_t tile_iy = 0;
  double origin_x = 0.0;  // [m]
  double origin_y = 0.0;  // [m]
  float resolution = 0.2F;  // [m/cell]
};

// Encodes `layers` into `msg` (key, geometry, encoding, data, checksum). Stamp, epoch and
// revision are the caller's. Fails when the encoder fails or the data exceed MAX_DATA_BYTES.
// The encoding field keeps ENCODING_Q_DELTA_ZSTD for every codec version (the data's own
// header says which version, 1–3, and decode() reads them all).
Result to_msg(const TileLayers& layers, const TilePlacement& where, dozer_msgs::msg::MapTile& msg,
              const EncodeOptions& options);
// The default format (codec.hpp encode(): version 3; zstd_level is for the v2 API only).
Result to_msg(const TileLayers& layers, const TilePlacement& where, dozer_msgs::msg::MapTile& msg,
              int zstd_level = kDefaultZstdLevel);

// Decodes `msg`: rejects an unknown encoding (kBadHeader), dims that disagree with the header
// (kWrongSize), then whatever decode() rejects.
Result from_msg(const dozer_msgs::msg::MapTile& msg, TileLayers& layers);

}  // namespace dozer::maptile
