#include "dozer/rt/stats.hpp"

#include <algorithm>
#include <cmath>

namespace dozer::rt {

void DurationHistogram::record(std::int64_t ns) {
  if (ns < 0) ns = -ns;
  const std::int64_t bin = std::min<std::int64_t>(ns / kBinNs, static_cast<std::int64_t>(kBins) - 1);
  ++bins_[static_cast<std::size_t>(bin)];
  ++count_;
  sum_ns_ += ns;
  max_ns_ = std::max(max_ns_, ns);
  min_ns_ = std::min(min_ns_, ns);
}

void DurationHistogram::reset() { *this = DurationHistogram{}; }

std::int64_t DurationHistogram::quantile_ns(double q) const {
  if (count_ == 0) return 0;
  q = std::clamp(q, 0.0, 1.0);
  // Smallest bin b such that at least ceil(q * count) samples lie in bins <= b.
  const auto rank = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_))));
  std::uint64_t seen = 0;
  for (std::size_t b = 0; b < kBins; ++b) {
    seen += bins_[b];
    if (seen >= rank) {
      if (b == kBins - 1) return max_ns_;
      return std::min(max_ns_, static_cast<std::int64_t>(b + 1) * kBinNs);
    }
  }
  return max_ns_;
}

}  // namespace dozer::rt
