#pragma once
// Internal to the core: the mean and median of a range of values, as the thesis' robust
// filters (VOdometry, PrecipiceDetector) and the interval controller use them.
#include "mvnav/vodometry.hpp"

#include <algorithm>
#include <cstddef>
#include <span>

namespace mvnav::detail {

/// Median of a non-empty range (the mean of the middle two for an even count); reorders it.
[[nodiscard]] inline double median_in_place(std::span<double> xs) noexcept {
  const std::size_t n = xs.size();
  const auto mid = xs.begin() + static_cast<std::ptrdiff_t>(n / 2);
  std::nth_element(xs.begin(), mid, xs.end());
  const double upper = *mid;
  if (n % 2 == 1) return upper;
  return 0.5 * (*std::max_element(xs.begin(), mid) + upper);
}

/// Mean or median of a non-empty range (reorders it for the median).
[[nodiscard]] inline double filter_in_place(std::span<double> xs, RobustFilter filter) noexcept {
  if (filter == RobustFilter::kMedian) return median_in_place(xs);
  double sum = 0.0;
  for (const double x : xs) sum += x;
  return sum / static_cast<double>(xs.size());
}

}  // namespace mvnav::detail
