// Fuzz-target helpers: raw bytes as a DDS sample arrives from the wire. A sample is the CDR
// encapsulation (4 bytes) plus the CDR body; it is decoded with the type's generated
// PubSubType (fastcdr), as a Fast DDS reader does before the service sees it.
#pragma once

#include <fastdds/rtps/common/SerializedPayload.h>

#include "dozer/dds/participant.hpp"

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

namespace dozer::fuzz {

// Decodes `bytes` into `out` as dozer's readers do (dds::detail::CheckedType over the
// generated PubSubType); false when the bytes do not decode (too short, a sequence longer than
// the bytes left, a bad encapsulation header): such a sample never reaches the service.
template <class PubSubType, class T>
bool from_cdr(std::span<const std::uint8_t> bytes, T& out) {
  dozer::dds::detail::CheckedType<PubSubType> type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
  if (!bytes.empty()) std::memcpy(payload.data, bytes.data(), bytes.size());
  payload.length = static_cast<std::uint32_t>(bytes.size());
  return type.deserialize(&payload, &out);
}

// The CDR sample of `msg` (encapsulation included), for seed corpora.
template <class PubSubType, class T>
std::vector<std::uint8_t> to_cdr(const T& msg) {
  PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(
      const_cast<T*>(&msg))());
  if (!type.serialize(const_cast<T*>(&msg), &payload)) return {};
  return {payload.data, payload.data + payload.length};
}

// Splits an input into samples: each is a little-endian u16 length followed by that many
// bytes; a last, shorter record is taken as it is. At most `max` samples.
inline std::vector<std::span<const std::uint8_t>> records(const std::uint8_t* data, std::size_t size,
                                                          std::size_t max = 64) {
  std::vector<std::span<const std::uint8_t>> out;
  std::size_t off = 0;
  while (off + 2 <= size && out.size() < max) {
    std::size_t n = static_cast<std::size_t>(data[off]) | (static_cast<std::size_t>(data[off + 1]) << 8);
    off += 2;
    if (n > size - off) n = size - off;
    out.emplace_back(data + off, n);
    off += n;
  }
  return out;
}

// Appends one record in the layout records() reads.
inline void append_record(std::vector<std::uint8_t>& to, const std::vector<std::uint8_t>& bytes) {
  to.push_back(static_cast<std::uint8_t>(bytes.size() & 0xFF));
  to.push_back(static_cast<std::uint8_t>(bytes.size() >> 8));
  to.insert(to.end(), bytes.begin(), bytes.end());
}

}  // namespace dozer::fuzz
