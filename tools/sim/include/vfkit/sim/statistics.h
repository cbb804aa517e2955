#pragma once
/// @file statistics.h
/// The one quantile of vfkit's reports (`vfkit run`, `vfkit bench`, `vfkit serve --bench`, the
/// Python module's benchmark, the Google Benchmark programs): linear interpolation between order statistics, Hyndman and
/// Fan's type 7 (numpy's and R's default), so every tool reports the same median of the same
/// samples.

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>

namespace vfkit {

/// The p-quantile (p in [0, 1]) of samples sorted in ascending order: sorted[(n - 1) p],
/// interpolated linearly between its neighbours. NaN for no samples.
inline double quantile_of_sorted(std::span<const double> sorted, double p) noexcept {
  if (sorted.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double pos = std::clamp(p, 0.0, 1.0) * static_cast<double>(sorted.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(sorted.size() - 1, lo + 1);
  return sorted[lo] + (pos - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

}  // namespace vfkit
