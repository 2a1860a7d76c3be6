// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78, init and final xor 0xFFFFFFFF), the
// checksum of dozer_msgs::msg::MapTile.data. Check value: crc32c("123456789") = 0xE3069283.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace dozer::maptile {

std::uint32_t crc32c(std::span<const std::uint8_t> data);
// Continues a CRC over more data: crc32c(a ++ b) == crc32c_extend(crc32c(a), b).
std::uint32_t crc32c_extend(std::uint32_t crc, std::span<const std::uint8_t> data);

}  // namespace dozer::maptile
