// What security_probe writes into its samples and tests/security/attack_test.cpp looks for in a
// capture of the link: ASCII markers and the little-endian bytes of two doubles (CDR, as Fast DDS
// serializes them on x86-64).
#pragma once

#include <cstddef>

namespace dozer::security_test {

inline constexpr const char* kOperatorTopic = "rt/dozer/operator/command";
inline constexpr const char* kTileTopic = "rt/dozer/map/tiles";
inline constexpr const char* kPathTopic = "rt/dozer/reference/nominal_path";

// The tile's data bytes: this string repeated (48 KiB of raw cells each sample).
inline constexpr char kTileMarker[] = "DOZER-TILE-PLAINTEXT-MARKER:";
inline constexpr std::size_t kTileMarkerLen = sizeof kTileMarker - 1;
inline constexpr double kOriginX = 4321.8765;  // [m] the tile's origin_x
// The path's invalid_reason and its first segment's g0.
inline constexpr const char* kPathMarker = "DOZER-PATH-PLAINTEXT-MARKER";
inline constexpr double kPathG0 = -1234.56789;  // [m]

}  // namespace dozer::security_test
