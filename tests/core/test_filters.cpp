// The core's internal selection and median helpers (libmvnav/src/core/filters.hpp).
#include "catch.hpp"

#include "filters.hpp"

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

TEST_CASE("select_kth returns what std::nth_element puts at k, for every k", "[core][filters]") {
  std::mt19937 rng(7);
  // Sizes around the insertion-sort cut-off and the planar estimator's ~170 residuals;
  // continuous values, heavy ties (few distinct values), sorted and reversed inputs.
  for (const std::size_t n : {1u, 2u, 3u, 16u, 17u, 18u, 33u, 170u, 289u}) {
    for (int kind = 0; kind < 5; ++kind) {
      std::vector<double> base(n);
      std::uniform_real_distribution<double> u(-5.0, 50.0);
      std::uniform_int_distribution<int> few(0, 3);
      for (std::size_t i = 0; i < n; ++i)
        base[i] = kind == 1 ? few(rng) : kind == 2 ? static_cast<double>(i) : kind == 3 ? -static_cast<double>(i) : u(rng);
      if (kind == 4) std::fill(base.begin(), base.end(), 2.5);
      std::vector<double> sorted = base;
      std::sort(sorted.begin(), sorted.end());
      for (std::size_t k = 0; k < n; ++k) {
        std::vector<double> xs = base;
        INFO("n " << n << " kind " << kind << " k " << k);
        REQUIRE(mvnav::detail::select_kth(xs, k) == sorted[k]);
        // It only reorders: the same values are still there.
        std::sort(xs.begin(), xs.end());
        REQUIRE(xs == sorted);
      }
    }
  }
}

TEST_CASE("median_in_place: middle value, or the mean of the middle two", "[core][filters]") {
  std::vector<double> odd{5.0, -1.0, 3.0, 9.0, 4.0};
  CHECK(mvnav::detail::median_in_place(odd) == 4.0);
  std::vector<double> even{8.0, 1.0, 2.0, 10.0};
  CHECK(mvnav::detail::median_in_place(even) == 5.0);
}
