// Cubic spline interpolation through points (s_i, z_i) [m] into a PiecewiseCubic (C2 inside,
// hence C1 as the paper's §III.C asks). Start and end conditions:
//   start kNatural:      z'' = 0 at s_0
//   start kClamped:      z(s_0) = start_z and z'(s_0) = start_dzds replace the first point's z:
//                        the previous nominal path's elevation and gradient at the new start,
//                        so successive paths join C1 (paper §III.C);
//   end   kNatural:      z'' = 0 at s_n
//   end   kNotAKnot:     z''' continuous across the last interior knot (reproduces a cubic
//                        exactly together with a clamped start).
// Solves the tridiagonal system for the knot second derivatives (Thomas algorithm) on stack
// arrays: no allocation.
#pragma once

#include <cstddef>
#include <span>
#include <string_view>

#include "dozer/spline/piecewise_cubic.hpp"

namespace dozer::spline {

enum class StartCondition { kNatural, kClamped };
enum class EndCondition { kNatural, kNotAKnot };

struct FitOptions {
  StartCondition start = StartCondition::kNatural;
  double start_z = 0.0;     // [m] used with kClamped
  double start_dzds = 0.0;  // [1] used with kClamped
  EndCondition end = EndCondition::kNatural;
};

enum class FitError {
  kNone,
  kTooFewPoints,     // fewer than 2 points (3 for kNotAKnot)
  kTooManyPoints,    // more than kMaxSegments + 1
  kSizeMismatch,     // s and z differ in length
  kNotIncreasing,    // s not strictly increasing
  kNotFinite,        // a NaN/Inf input
};
std::string_view to_string(FitError e);

// Fits and replaces `out`. On error `out` is left empty.
FitError fit(std::span<const double> s, std::span<const double> z, const FitOptions& options,
             PiecewiseCubic& out);

}  // namespace dozer::spline
