// Fuzz-target helpers: the tiles and paths of a plausible map, for seeds and for the mirror the
// path target checks against. The plane z = 1 + 0.1·x [m] in I, 64 × 64 cells of 0.2 m (the
// control's default map_check geometry), stamped 10 s before kNow.
#pragma once

#include <cstdint>

#include "dozer/maptile/msg.hpp"
#include "dozer/spline/msg.hpp"
#include "dozer_msgs/msg/MapTile.h"
#include "dozer_msgs/msg/NominalPath.h"

namespace dozer::fuzz {

inline constexpr std::int64_t kNow = 1'700'000'000'000'000'000;  // [ns Unix] receiver clock

inline dozer_msgs::msg::MapTile plane_tile(std::int32_t kx, std::int32_t ky, std::uint8_t version = 3) {
  maptile::TileLayers l;
  l.resize(64, 64);
  for (int iy = 0; iy < 64; ++iy) {
    for (int ix = 0; ix < 64; ++ix) {
      const std::size_t i = static_cast<std::size_t>(iy * 64 + ix);
      if ((ix * 7 + iy * 3) % 11 == 0) continue;  // some cells unobserved
      l.z[i] = static_cast<float>(1.0 + 0.1 * (kx * 12.8 + 0.2 * ix + 0.1));
      l.variance[i] = 1e-4F * static_cast<float>(1 + ix % 5);
      l.age[i] = 0.5F * static_cast<float>(iy % 7);
    }
  }
  dozer_msgs::msg::MapTile m;
  maptile::TilePlacement where;
  where.tile_ix = kx;
  where.tile_iy = ky;
  where.origin_x = kx * 12.8;
  where.origin_y = ky * 12.8;
  maptile::EncodeOptions options;
  options.version = version;
  (void)maptile::to_msg(l, where, m, options);
  m.revision(1);
  m.map_epoch(1);
  m.stamp().sec(static_cast<std::int32_t>(kNow / 1'000'000'000 - 10));
  return m;
}

// A path along +x from (1, 5) over the plane: z_G(s) = 1.11 + 0.1 s, s in [0, 10], stamped
// 0.2 s before kNow.
inline dozer_msgs::msg::NominalPath line_path() {
  spline::PiecewiseCubic c;
  const spline::Segment segs[2] = {{0.0, 1.11, 0.1, 0.0, 0.0}, {5.0, 1.61, 0.1, 0.0, 0.0}};
  (void)c.assign(segs, 2, 10.0);
  dozer_msgs::msg::NominalPath m;
  spline::to_msg(c, m);
  m.start().x(1.0);
  m.start().y(5.0);
  m.heading(0.0);
  m.valid(true);
  const std::int64_t stamp = kNow - 200'000'000;
  m.header().stamp().sec(static_cast<std::int32_t>(stamp / 1'000'000'000));
  m.header().stamp().nanosec(static_cast<std::uint32_t>(stamp % 1'000'000'000));
  return m;
}

}  // namespace dozer::fuzz
