// ReferenceIntervalController ("adaptive frame rate" by the reference interval) against a
// simulated robot moving s px per camera frame: the measured step is then s * interval
// (optionally truncated at an encoder's search range).
#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/reference_interval.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

using mvnav::ReferenceIntervalController;
using mvnav::ReferenceIntervalParams;

namespace {

/// The median a robot moving s px/frame gives over k frames; an encoder with a search range
/// `range_px` (> 0) truncates it there.
double simulated_median(double s_px, int k, double range_px = 0.0) {
  const double m = s_px * k;
  return range_px > 0.0 ? std::min(m, range_px) : m;
}

/// s from 0.02 to 20 px/frame, log-spaced (61 speeds).
std::vector<double> speeds() {
  std::vector<double> out;
  for (int i = 0; i <= 60; ++i) out.push_back(0.02 * std::pow(1000.0, i / 60.0));
  return out;
}

/// Whether some interval in [1, max_interval] puts s * k inside [min, max].
bool reachable(const ReferenceIntervalParams& p, double s_px) {
  for (int k = 1; k <= p.max_interval; ++k)
    if (s_px * k >= p.min_motion_px && s_px * k <= p.max_motion_px) return true;
  return false;
}

}  // namespace

TEST_CASE("reference interval: a robot at any speed converges into the band and stays", "[core][refint]") {
  for (const int max_interval : {256, 60}) {
    // The geometry of the policy alone: no "still" rule (still_motion_px 0).
    const ReferenceIntervalParams p{
        .min_motion_px = 2.0, .max_motion_px = 8.0, .max_interval = max_interval, .still_motion_px = 0.0};
    const double target = std::sqrt(p.min_motion_px * p.max_motion_px);
    int worst_updates = 0;
    for (const double s : speeds()) {
      CAPTURE(max_interval, s);
      ReferenceIntervalController c(p);
      // Converge: at most 6 updates (x4 per step: 1 -> 4 -> 16 -> 64 -> 256, then one correction).
      int updates = 0;
      int before_last = 1;
      for (; updates < 6; ++updates) {
        const double m = simulated_median(s, c.interval());
        if (m >= p.min_motion_px && m <= p.max_motion_px) break;
        before_last = c.interval();
        c.update(m);
        REQUIRE(c.interval() >= 1);
        REQUIRE(c.interval() <= p.max_interval);
      }
      worst_updates = std::max(worst_updates, updates);
      const int settled = c.interval();
      const double m = simulated_median(s, settled);
      if (reachable(p, s)) {
        CHECK(m >= p.min_motion_px);
        CHECK(m <= p.max_motion_px);
        // A proportional jump (not capped at x4 or max_interval) lands within half a frame's motion of the
        // band's geometric middle; a capped one anywhere in the band.
        if (settled > 1 && settled != 4 * before_last && settled < p.max_interval) CHECK(std::abs(m - target) <= s / 2.0 + 1e-9);
      } else if (s * p.max_interval < p.min_motion_px) {
        CHECK(settled == p.max_interval);  // too slow even at the longest interval
      } else {
        CHECK(settled == 1);  // too fast even at every frame
      }
      // Stays: 50 more updates change nothing.
      for (int i = 0; i < 50; ++i) {
        c.update(simulated_median(s, c.interval()));
        REQUIRE(c.interval() == settled);
      }
    }
    std::printf("reference interval (max %d): worst case %d updates to settle over s = 0.02..20 px/frame\n",
                max_interval, worst_updates);
  }
}

TEST_CASE("reference interval: a still robot grows the interval only to still_max_interval", "[core][refint]") {
  const ReferenceIntervalParams p{.max_interval = 100};
  REQUIRE(p.still_max_interval == 4);
  ReferenceIntervalController c(p);
  REQUIRE(c.interval() == 1);
  CHECK(c.update(0.0) == 4);
  for (int i = 0; i < 20; ++i) CHECK(c.update(0.0) == p.still_max_interval);
  // Subnormal and tiny medians behave like zero.
  CHECK(c.update(std::numeric_limits<double>::denorm_min()) == p.still_max_interval);
  CHECK(c.update(0.1) == p.still_max_interval);
  // Visible but small motion grows on (x4 per step) to the cap ...
  CHECK(c.update(0.25) == 16);
  CHECK(c.update(1.0) == 64);
  CHECK(c.update(1.5) == 100);
  // ... and a robot that stops at a long interval comes back to still_max_interval at once.
  CHECK(c.update(0.0) == p.still_max_interval);
  // A slow robot (0.08 px per camera frame: zero vectors at k = 1) still reaches the band.
  ReferenceIntervalController slow(p);
  for (int i = 0; i < 8; ++i) (void)slow.update(std::round(0.08 * slow.interval() * 4.0) / 4.0);  // quarter-pel
  const double m = 0.08 * slow.interval();
  CHECK(m >= p.min_motion_px);
  CHECK(m <= p.max_motion_px);
}

TEST_CASE("reference interval: a sudden speed-up returns to every frame within 3 updates", "[core][refint]") {
  struct Case {
    int max_interval;
    double encoder_range_px;     // truncation of the simulated vectors (0 = none)
    double controller_range_px;  // what the controller is told (0 = unknown)
  };
  for (const Case& cs : {Case{60, 0, 0}, Case{256, 0, 0}, Case{60, 16, 0}, Case{256, 16, 0}, Case{256, 16, 16},
                         Case{256, 12, 12}}) {
    CAPTURE(cs.max_interval, cs.encoder_range_px, cs.controller_range_px);
    // The dynamics with the band of the first releases, [2, 8] px (a search range of 12 px
    // fits below it: 0.75 x 12 > 8).
    ReferenceIntervalController c(
        {.min_motion_px = 2.0, .max_motion_px = 8.0, .max_interval = cs.max_interval, .search_range_px = cs.controller_range_px});
    for (int i = 0; i < 20; ++i) c.update(simulated_median(0.05, c.interval(), cs.encoder_range_px));
    const int slow = c.interval();
    const double slow_m = simulated_median(0.05, slow);
    CHECK((slow == cs.max_interval || (slow_m >= 2.0 && slow_m <= 8.0)));
    int updates = 0;
    while (c.interval() > 1 && updates < 10) {
      c.update(simulated_median(10.0, c.interval(), cs.encoder_range_px));
      ++updates;
    }
    CHECK(c.interval() == 1);
    CHECK(updates <= 3);
    if (cs.controller_range_px > 0) CHECK(updates == 1);  // a near-limit median resets at once
  }
}

TEST_CASE("reference interval: noisy medians keep the step inside the band", "[core][refint]") {
  // Quarter-pel rounding of the median, plus 0.1 px noise: the step stays within [min, max].
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.1);
  const ReferenceIntervalParams p{.max_interval = 256};
  // (Below still_motion_px / still_max_interval = 1/32 px per frame a robot looks still: the
  // interval then stays at still_max_interval, by design.)
  for (const double s : {0.04, 0.1, 0.4, 1.5}) {
    ReferenceIntervalController c(p);
    for (int i = 0; i < 10; ++i) c.update(s * c.interval());
    for (int i = 0; i < 200; ++i) {
      const double truth = s * c.interval();
      CHECK(truth >= p.min_motion_px);
      CHECK(truth <= p.max_motion_px);
      c.update(std::max(0.0, std::round(4.0 * (truth + noise(rng))) / 4.0));
    }
  }
}

TEST_CASE("reference interval: unknown medians keep the interval, reset returns to 1", "[core][refint]") {
  ReferenceIntervalController c;
  c.update(0.5);
  const int k = c.interval();
  REQUIRE(k > 1);
  CHECK(c.update(std::numeric_limits<double>::quiet_NaN()) == k);
  CHECK(c.update(-1.0) == k);
  CHECK(c.update(std::numeric_limits<double>::infinity()) == k);
  c.reset();
  CHECK(c.interval() == 1);
  // max_interval 1: never skips.
  ReferenceIntervalController off({.max_interval = 1});
  for (int i = 0; i < 5; ++i) CHECK(off.update(0.0) == 1);
}

TEST_CASE("reference interval: invalid parameters name the field", "[core][refint]") {
  using Catch::Matchers::Contains;
  CHECK_THROWS_WITH(ReferenceIntervalController({.min_motion_px = 0.0}), Contains("min_motion_px"));
  CHECK_THROWS_WITH(ReferenceIntervalController({.min_motion_px = std::nan("")}), Contains("min_motion_px"));
  CHECK_THROWS_WITH(ReferenceIntervalController({.min_motion_px = 4.0, .max_motion_px = 4.0}),
                    Contains("max_motion_px"));
  CHECK_THROWS_WITH(ReferenceIntervalController({.max_interval = 0}), Contains("max_interval"));
  CHECK_THROWS_WITH(ReferenceIntervalController({.search_range_px = -1.0}), Contains("search_range_px"));
  CHECK_THROWS_WITH(ReferenceIntervalController({.search_range_px = 16.0}), Contains("search_range_px"));  // 0.75 x 16 = max 12
  CHECK_THROWS_AS(ReferenceIntervalParams{.max_interval = -3}.validate(), mvnav::ConfigError);
  CHECK_NOTHROW(ReferenceIntervalController({.search_range_px = 24.0}));
}

namespace {

/// A 320x240 P field of 16x16 blocks with motion (mx, my) px (quarter-pel), every block of
/// the grid or only those with row >= `first_row`.
mvnav::MotionField grid_field(double mx, double my, int first_row = 0) {
  mvnav::MotionField f;
  f.reset(1, 0.1, mvnav::PictureType::kP, 320, 240);
  for (int r = first_row; r < 15; ++r)
    for (int c = 0; c < 20; ++c) {
      mvnav::BlockVector v;
      v.dst_x = static_cast<std::int16_t>(16 * c + 8);
      v.dst_y = static_cast<std::int16_t>(16 * r + 8);
      v.motion_scale = 4;
      v.motion_x = static_cast<std::int32_t>(std::lround(4 * mx));
      v.motion_y = static_cast<std::int32_t>(std::lround(4 * my));
      f.add(v);
    }
  return f;
}

}  // namespace

TEST_CASE("reference interval: median |motion| of a field", "[core][refint]") {
  CHECK(std::isnan(mvnav::median_motion_px(grid_field(0, 0, 15))));  // no vectors
  CHECK(mvnav::median_motion_px(grid_field(0, 0)) == 0.0);
  CHECK(mvnav::median_motion_px(grid_field(3, 4)) == Approx(5.0).epsilon(1e-12));
  // Rows 0..7 move 1 px, rows 8..14 move 10 px: 160 vs 140 vectors, median of 300 = mean
  // of the 150th and 151st smallest = 1 px.
  mvnav::MotionField f = grid_field(1, 0);
  for (auto& v : f.mutable_vectors())
    if (v.dst_y > 128) v.motion_x = 40;
  CHECK(mvnav::median_motion_px(f) == Approx(1.0));
  // Future references do not count.
  mvnav::MotionField g = grid_field(2, 0);
  g.mutable_vectors()[0].source = 1;
  g.mutable_vectors()[0].motion_x = 400;
  CHECK(mvnav::median_motion_px(g) == Approx(2.0));
}

TEST_CASE("reference interval: share of the area near the search range", "[core][refint]") {
  // Evaluated area from 0.4 H = 96 px: rows whose centre is >= 96 (rows 6..14, 9 of 15).
  CHECK(mvnav::search_limit_share(grid_field(3, 0), 0.0, 0.4) == 0.0);   // range unknown
  CHECK(mvnav::search_limit_share(grid_field(3, 0), 16.0, 0.4) == 0.0);  // well inside
  CHECK(mvnav::search_limit_share(grid_field(15, 0), 16.0, 0.4) == 1.0); // within 1 px of it
  CHECK(mvnav::search_limit_share(grid_field(0, -15.5), 16.0, 0.4) == 1.0);
  // Blocks missing (intra-coded) count as beyond the range: rows 6..9 missing = 4 of 9 rows.
  CHECK(mvnav::search_limit_share(grid_field(3, 0, 10), 16.0, 0.4) == Approx(4.0 / 9.0));
  // Rows above the area do not matter.
  mvnav::MotionField f = grid_field(3, 0);
  for (auto& v : f.mutable_vectors())
    if (v.dst_y < 96) v.motion_x = 4 * 15;
  CHECK(mvnav::search_limit_share(f, 16.0, 0.4) == 0.0);
  // Half the area's blocks at the limit.
  for (auto& v : f.mutable_vectors())
    if (v.dst_y >= 96 && v.dst_x < 160) v.motion_x = 4 * 15;
  CHECK(mvnav::search_limit_share(f, 16.0, 0.4) == Approx(0.5));
}

TEST_CASE("near_search_range: motion above half the range, or a fifth of the area near it", "[refint]") {
  CHECK_FALSE(mvnav::near_search_range(grid_field(3, 0), 3.0, 16.0, 0.4));
  CHECK(mvnav::near_search_range(grid_field(3, 0), 8.5, 16.0, 0.4));    // the motion given decides
  CHECK_FALSE(mvnav::near_search_range(grid_field(3, 0), 8.0, 16.0, 0.4));  // exactly half: not above
  CHECK(mvnav::near_search_range(grid_field(15, 0), std::nan(""), 16.0, 0.4));  // area at the limit
  CHECK(mvnav::near_search_range(grid_field(3, 0, 10), 3.0, 16.0, 0.4));       // 4 of 9 rows intra
  CHECK_FALSE(mvnav::near_search_range(grid_field(15, 0), 15.0, 0.0, 0.4));   // range unknown
  mvnav::MotionField intra = grid_field(15, 0);
  intra.set_type(mvnav::PictureType::kI);
  CHECK_FALSE(mvnav::near_search_range(intra, 15.0, 16.0, 0.4));  // only P fields
}
