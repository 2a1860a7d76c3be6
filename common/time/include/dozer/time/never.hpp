// "No sample yet" as a time stamp: kNever = −∞ [s], on whatever clock the stamps are.
//
// Why −∞ rather than a large negative number: every comparison with a real stamp is ordered
// (kNever < t for every finite t), so "the newest stamp" (max) and "changed since" (!=) need no
// special case, and an age t − kNever is +∞, older than any limit, on any clock (a −1e9
// sentinel is a real instant on some clock, and telling it apart took threshold tests such
// as `t_last > -1e8`).
// The one trap: kNever − kNever is NaN, and NaN compares false with every limit, so it reads
// as fresh. Take ages with age(), which is +∞ whenever the stamp is kNever.
#pragma once

#include <limits>

namespace dozer {

inline constexpr double kNever = -std::numeric_limits<double>::infinity();  // [s]

// Age at t [s] of `stamp` [s]: t − stamp, +∞ when the stamp is kNever (whatever t is).
constexpr double age(double t, double stamp) {
  return stamp == kNever ? std::numeric_limits<double>::infinity() : t - stamp;
}

}  // namespace dozer
