#pragma once
// CDR → JSON: walks one serialized sample against its TypeNode and writes it as a JSON object.
//
// The wire format is what Fast CDR 1.x (Fast DDS 2.9) writes: a 4-byte encapsulation header
// (0x00 0x00 big-endian CDR, 0x00 0x01 little-endian CDR) followed by plain (XCDR1) CDR — every
// primitive aligned to its own size (at most 8) relative to the first byte after the header;
// strings as uint32 length including the terminating NUL, then the bytes; sequences as uint32
// count, then the elements; arrays as their elements only; @appendable adds nothing on the wire
// in Fast CDR 1.x. The walker checks every read against the buffer end, every sequence count
// against its bound and the bytes left, and nesting depth, so a corrupt or hostile sample is
// rejected with a message, never read past its end.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "dozer/spy/type_model.hpp"

namespace dozer::spy {

struct JsonOptions {
  // Byte sequences/arrays (uint8/octet) up to this length are written as a base64 string;
  // longer ones as {"len": N, "crc32c": "xxxxxxxx"} (CRC-32C as in MapTile.checksum).
  std::size_t max_inline_bytes = 256;
};

struct DecodeResult {
  bool ok = false;
  std::string json;   // the sample as one JSON object (when ok)
  std::string error;  // what was wrong and at which byte offset (when !ok)
};

// Decodes `payload` (encapsulation header included) as one sample of `type`.
DecodeResult decode_to_json(const TypeNode& type, std::span<const uint8_t> payload,
                            const JsonOptions& options = {});

// Helpers shared with the CLI and tests.
std::string json_escape(const std::string& text);  // with the surrounding quotes
std::string base64(std::span<const uint8_t> bytes);

}  // namespace dozer::spy
