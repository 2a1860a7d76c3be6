// Fixed-size timing statistics for a real-time loop: a histogram with 1 µs bins (no allocation,
// no lock; one writer), plus count, max and overruns. Values are nanoseconds.
#pragma once

#include <array>
#include <cstdint>

namespace dozer::rt {

// Histogram of durations [ns] in 1 µs bins from 0 to kBins-1 µs; larger values go to the last
// bin (and are still reflected exactly in max_ns). Real-time safe: record() is a few integer ops.
class DurationHistogram {
 public:
  static constexpr std::size_t kBins = 4096;       // 0 .. 4.095 ms, last bin = overflow
  static constexpr std::int64_t kBinNs = 1000;     // [ns] bin width

  void record(std::int64_t ns);
  void reset();
  std::uint64_t count() const { return count_; }
  std::int64_t max_ns() const { return max_ns_; }
  std::int64_t min_ns() const { return count_ == 0 ? 0 : min_ns_; }
  double mean_ns() const { return count_ == 0 ? 0.0 : static_cast<double>(sum_ns_) / static_cast<double>(count_); }
  // Upper edge [ns] of the bin holding the q-quantile (q in [0, 1]); 0 when empty. Resolution
  // is one bin (1 µs); the overflow bin reports max_ns().
  std::int64_t quantile_ns(double q) const;

 private:
  std::array<std::uint32_t, kBins> bins_{};
  std::uint64_t count_ = 0;
  std::int64_t sum_ns_ = 0;
  std::int64_t max_ns_ = 0;
  std::int64_t min_ns_ = INT64_MAX;
};

// What a periodic loop measures per cycle.
struct LoopStats {
  DurationHistogram jitter;    // |wake-up time - deadline| [ns]
  DurationHistogram compute;   // wake-up to end of the cycle's work [ns]
  std::uint64_t cycles = 0;
  std::uint64_t overruns = 0;  // cycles whose work ended after the next deadline
  std::uint64_t skipped = 0;   // deadlines skipped to catch up after overruns
  void reset() { *this = LoopStats{}; }
};

}  // namespace dozer::rt
