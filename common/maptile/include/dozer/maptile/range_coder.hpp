// dozer::maptile — adaptive binary range coder, the entropy stage of tile codec version 3
// (docs/mapping.md §Tile codec). Written for this codec; small enough to read in one sitting.
//
// Arithmetic: the coder keeps an interval [low, low + range) of a 2^32 code space. A binary
// decision with probability p0 = P(bit = 0) in 1/65536 units splits range at
// bound = (range >> 16)·p0: bit 0 keeps [low, low + bound), bit 1 [low + bound, low + range).
// When range falls below 2^24 the top byte of low is settled and shifted out; a carry out of
// low (low + bound ≥ 2^32) is propagated into the bytes not yet written (one cached byte plus a
// count of pending 0xFF bytes). The encoder's flush writes 5 more bytes; the decoder reads 5 to
// start and one per shift, so a stream of S shifts is exactly S + 5 bytes and the decoder can
// insist on consuming every byte, no more (truncation and trailing garbage are both caught).
//
// A direct bit (probability 1/2, no context) halves range; bit 1 takes the upper half.
//
// Probabilities adapt per context (`Bit`): p0 moves towards the observed bit by 1/(n + 2) of
// the distance, n the number of bits seen so far, until n reaches kBitCountLimit (then the rate
// stays 1/(limit + 2)) — a counting estimate while a context is young, a slowly forgetting one
// later. p0 stays within [kProbMin, 65536 − kProbMin] so no decision ever costs more than
// 11 bits and both interval parts stay non-empty.
//
// The decoder never reads out of bounds: past the end it takes zero bytes and counts them;
// `finished()` says whether the stream was consumed exactly.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace dozer::maptile::rc {

inline constexpr std::uint32_t kProbBits = 16;
inline constexpr std::uint32_t kProbOne = 1U << kProbBits;
inline constexpr std::uint32_t kProbMin = 32;  // p0 ∈ [32, 65504]: at most log2(65536/32) = 11 bits
inline constexpr std::uint32_t kBitCountLimit = 120;
inline constexpr std::uint32_t kTop = 1U << 24;

namespace detail {
// 65536 / (n + 2) for n = 0 … kBitCountLimit.
constexpr std::array<std::uint32_t, kBitCountLimit + 1> make_rates() {
  std::array<std::uint32_t, kBitCountLimit + 1> r{};
  for (std::uint32_t n = 0; n <= kBitCountLimit; ++n) r[n] = kProbOne / (n + 2);
  return r;
}
inline constexpr auto kRates = make_rates();
}  // namespace detail

// One adaptive binary context.
struct Bit {
  std::uint16_t p0 = kProbOne / 2;  // P(bit = 0) [1/65536]
  std::uint8_t n = 0;               // bits seen, saturating at kBitCountLimit

  void update(unsigned bit) {
    const auto rate = static_cast<std::int32_t>(detail::kRates[n]);
    const std::int32_t target = bit != 0 ? 0 : static_cast<std::int32_t>(kProbOne);
    std::int32_t p = p0;
    p += static_cast<std::int32_t>((static_cast<std::int64_t>(target - p) * rate) >> kProbBits);
    if (p < static_cast<std::int32_t>(kProbMin)) p = kProbMin;
    if (p > static_cast<std::int32_t>(kProbOne - kProbMin)) p = kProbOne - kProbMin;
    p0 = static_cast<std::uint16_t>(p);
    if (n < kBitCountLimit) ++n;
  }
};

class Encoder {
 public:
  explicit Encoder(std::vector<std::uint8_t>& out) : out_(out) {}

  void encode(Bit& b, unsigned bit) {
    encode_p0(b.p0, bit);
    b.update(bit);
  }
  // A bit of probability 1/2 (no context): range halves, bit 1 takes the upper half.
  void encode_direct(unsigned bit) {
    range_ >>= 1;
    if (bit != 0) low_ += range_;
    while (range_ < kTop) {
      range_ <<= 8;
      shift_low();
    }
  }
  void encode_direct(std::uint64_t value, unsigned bits) {
    for (unsigned k = bits; k-- > 0;) encode_direct(static_cast<unsigned>((value >> k) & 1U));
  }
  // Writes the remaining state; the encoder must not be used afterwards.
  void flush() {
    for (int k = 0; k < 5; ++k) shift_low();
  }

 private:
  void encode_p0(std::uint32_t p0, unsigned bit) {
    const std::uint32_t bound = (range_ >> kProbBits) * p0;
    const std::uint32_t mask = 0U - (bit != 0 ? 1U : 0U);
    low_ += bound & mask;
    range_ = (bound & ~mask) | ((range_ - bound) & mask);
    while (range_ < kTop) {
      range_ <<= 8;
      shift_low();
    }
  }
  void shift_low() {
    if (static_cast<std::uint32_t>(low_) < 0xFF000000U || (low_ >> 32) != 0) {
      const auto carry = static_cast<std::uint8_t>(low_ >> 32);
      std::uint8_t byte = cache_;
      do {
        out_.push_back(static_cast<std::uint8_t>(byte + carry));
        byte = 0xFF;
      } while (--pending_ != 0);
      cache_ = static_cast<std::uint8_t>(low_ >> 24);
    }
    ++pending_;
    low_ = (low_ & 0x00FFFFFFU) << 8;
  }

  std::vector<std::uint8_t>& out_;
  std::uint64_t low_ = 0;
  std::uint32_t range_ = 0xFFFFFFFFU;
  std::uint8_t cache_ = 0;
  std::uint64_t pending_ = 1;  // bytes owed: the cache plus 0xFF bytes a carry may still change
};

class Decoder {
 public:
  // The first byte of every stream is the encoder's initial cache, 0; `ok()` is false otherwise.
  explicit Decoder(std::span<const std::uint8_t> in) : p_(in.data()), end_(in.data() + in.size()) {
    first_ = next();
    for (int k = 0; k < 4; ++k) code_ = (code_ << 8) | next();
  }

  unsigned decode(Bit& b) {
    const unsigned bit = decode_p0(b.p0);
    b.update(bit);
    return bit;
  }
  unsigned decode_direct() {
    range_ >>= 1;
    const std::uint32_t bit = code_ >= range_ ? 1U : 0U;
    code_ -= range_ & (0U - bit);
    normalize();
    return bit;
  }
  std::uint64_t decode_direct(unsigned bits) {
    std::uint64_t v = 0;
    for (unsigned k = 0; k < bits; ++k) v = (v << 1) | decode_direct();
    return v;
  }

  bool ok() const { return first_ == 0 && overrun_ == 0; }
  std::size_t overrun() const { return overrun_; }  // zero bytes taken past the end
  // True when every byte was consumed and none invented: the stream ended where it should.
  bool finished() const { return ok() && p_ == end_; }
  std::size_t left() const { return static_cast<std::size_t>(end_ - p_); }

 private:
  // Branch-free split (the decoded bits are unpredictable; a mispredicted branch per bit
  // would cost more than the arithmetic).
  unsigned decode_p0(std::uint32_t p0) {
    const std::uint32_t bound = (range_ >> kProbBits) * p0;
    const std::uint32_t bit = code_ >= bound ? 1U : 0U;
    const std::uint32_t mask = 0U - bit;
    code_ -= bound & mask;
    range_ = (bound & ~mask) | ((range_ - bound) & mask);
    normalize();
    return bit;
  }
  void normalize() {
    while (range_ < kTop) {
      range_ <<= 8;
      code_ = (code_ << 8) | next();
    }
  }
  std::uint32_t next() {
    if (p_ != end_) return *p_++;
    ++overrun_;
    return 0;
  }

  const std::uint8_t* p_;
  const std::uint8_t* end_;
  std::uint32_t code_ = 0;
  std::uint32_t range_ = 0xFFFFFFFFU;
  std::uint32_t first_ = 0;
  std::size_t overrun_ = 0;
};

}  // namespace dozer::maptile::rc
