#pragma once
// Internal to the core: the mean and median of a range of values, as the thesis' robust
// filters (VOdometry, PrecipiceDetector) and the interval controller use them.
#include "mvnav/vodometry.hpp"

#include <algorithm>
#include <cstddef>
#include <span>

namespace mvnav::detail {

/// The k-th smallest value of a range (k < size), as std::nth_element would put at position
/// k; reorders the range. Quickselect with a median-of-three pivot and a branch-free
/// partition (every element is swapped, the boundary moves by the comparison), so its cost
/// does not depend on how well the branches predict (timing: docs/decisions.md).
/// Values must be comparable (no NaN).
[[nodiscard]] inline double select_kth(std::span<double> xs, std::size_t k) noexcept {
  std::size_t lo = 0, hi = xs.size();  // the k-th lies in [lo, hi)
  while (hi - lo > 16) {
    double* a = xs.data();
    const std::size_t mid = lo + (hi - lo) / 2;
    // The median of the first, middle and last values as the pivot.
    const double x = a[lo], y = a[mid], z = a[hi - 1];
    const double pivot = std::max(std::min(x, y), std::min(std::max(x, y), z));
    // Elements < pivot to the front, then those == pivot after them (two branch-free passes).
    std::size_t j = lo;
    for (std::size_t i = lo; i < hi; ++i) {
      const double v = a[i];
      const bool less = v < pivot;
      a[i] = a[j];
      a[j] = v;
      j += less ? 1 : 0;
    }
    std::size_t e = j;
    for (std::size_t i = j; i < hi; ++i) {
      const double v = a[i];
      const bool eq = !(pivot < v);
      a[i] = a[e];
      a[e] = v;
      e += eq ? 1 : 0;
    }
    if (k < j) hi = j;
    else if (k < e) return pivot;
    else lo = e;
  }
  // A short range: insertion sort.
  for (std::size_t i = lo + 1; i < hi; ++i) {
    const double v = xs[i];
    std::size_t m = i;
    while (m > lo && v < xs[m - 1]) {
      xs[m] = xs[m - 1];
      --m;
    }
    xs[m] = v;
  }
  return xs[k];
}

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
