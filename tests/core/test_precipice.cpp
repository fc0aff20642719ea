// Precipice detection (thesis §5 "Approach to Precipice Detection", Fig 5.8, Eq 6.1-6.2) on
// motion fields built from the exact camera model, with hand-made edges: blocks beyond the
// edge lose their vectors (white paper: no texture) or carry the motion a lower floor gives
// (a floor H below reads h/(h+H) of the true step through the flat-floor table).
#include "catch.hpp"
#include "synthetic_field.hpp"

#include "mvnav/camera.hpp"
#include "mvnav/error.hpp"
#include "mvnav/geometry.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/precipice.hpp"
#include "mvnav/vodometry.hpp"

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

using mvnav::Band;
using mvnav::CliffState;
using mvnav::DangerReason;
using mvnav::MotionClass;
using mvnav::PrecipiceParams;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

mvnav::OdometryStep forward_step(double dx_m) {
  return {mvnav::StepStatus::kOk, MotionClass::kForward, 100, dx_m, 0.0};
}
mvnav::OdometryStep stop_step() { return {mvnav::StepStatus::kTooFewValid, MotionClass::kStop, 0, 0.0, 0.0}; }

/// The exact quarter-pel field of a forward step dx_m with frame index/time set.
mvnav::MotionField flat(const mvnav::CameraModel& cam, double dx_m, std::int64_t index, double fps = 10.0) {
  auto f = mvnav::testing::exact_field(cam, dx_m, 0.0, 0.0, 4);
  f.set_frame_index(index);
  f.set_time_s(static_cast<double>(index) / fps);
  return f;
}

/// Keeps the vectors of `f` for which keep(band, patch) is true (cells outside the bands kept).
mvnav::MotionField without(const mvnav::MotionField& f, const std::function<bool(int band, int patch)>& drop) {
  const auto layout = mvnav::PrecipiceLayout::for_frame(f.width_px(), f.height_px());
  mvnav::MotionField out = f;
  out.mutable_vectors().clear();
  for (const auto& v : f.vectors()) {
    int b = -1, p = -1;
    if (layout.locate(v.dst_x / 16, v.dst_y / 16, b, p) && drop(b, p)) continue;
    out.add(v);
  }
  return out;
}

/// Bands made invalid: their patches 0-2 (more than half) without vectors (white paper
/// over them); patches 3 and 4 keep theirs, so the field never runs out of vectors.
mvnav::MotionField blank_bands(const mvnav::MotionField& f, bool watching, bool warning, bool panic) {
  return without(f, [&](int b, int p) {
    return p < 3 && ((b == 0 && watching) || (b == 1 && warning) || (b == 2 && panic));
  });
}

enum class Beyond { kPaper, kDrop };

/// The field of a forward step dx_m with a straight edge at right angles to the heading,
/// edge_m ahead of the camera's foot point: blocks whose floor point lies beyond the edge
/// show white paper (no vector) or a floor drop_m lower (the step a lower floor gives).
mvnav::MotionField approach(const mvnav::CameraModel& cam, const mvnav::LookupTable& lut, double dx_m,
                            double edge_m, Beyond kind, double drop_m, std::int64_t index) {
  const double h = cam.setup().height_m;
  const auto up = flat(cam, dx_m, index);
  const auto low = flat(cam, dx_m * h / (h + drop_m), index);
  mvnav::MotionField out = up;
  out.mutable_vectors().clear();
  for (std::size_t i = 0; i < up.size(); ++i) {
    const auto& v = up.vectors()[i];
    const auto y = lut.distance_m(v.dst_y);
    if (y && *y > edge_m) {
      if (kind == Beyond::kPaper) continue;
      for (const auto& w : low.vectors())
        if (w.dst_x == v.dst_x && w.dst_y == v.dst_y) out.add(w);
      continue;
    }
    out.add(v);
  }
  return out;
}

struct Run {
  std::vector<mvnav::PrecipiceReport> reports;
  /// Edge distance at the first PANIC, or NaN.
  double panic_edge_m = std::numeric_limits<double>::quiet_NaN();
};

/// Drives at dx_m per frame from an edge start_m ahead until it is passed (plus some frames).
Run drive_to_edge(const mvnav::CameraModel& cam, const PrecipiceParams& params, double dx_m, double start_m,
                  Beyond kind, double drop_m) {
  const mvnav::LookupTable lut(cam.setup());
  mvnav::PrecipiceDetector det(lut, params);
  Run run;
  std::int64_t i = 0;
  for (double edge = start_m; edge > 0.2; edge -= dx_m, ++i) {
    const auto f = approach(cam, lut, dx_m, edge, kind, drop_m, i);
    run.reports.push_back(det.update(f, forward_step(dx_m), {.commanded_forward = false}));
    if (run.reports.back().panic && std::isnan(run.panic_edge_m)) run.panic_edge_m = edge;
  }
  return run;
}

}  // namespace

TEST_CASE("precipice: layout of Fig 5.8 at 320x240 and scaled at 640x480", "[core][precipice]") {
  const auto l = mvnav::PrecipiceLayout::for_frame(320, 240);
  CHECK(l.mb_cols == 20);
  CHECK(l.mb_rows == 15);
  // Lower 8 MB rows: WATCHING rows 7-9 (4x3), WARNING 10-12 (4x3), PANIC 13-14 (4x2).
  for (int p = 0; p < 5; ++p) {
    const auto up = static_cast<std::size_t>(p);
    CHECK(l.bands[0][up] == mvnav::MbRect{4 * p, 4 * p + 4, 7, 10});
    CHECK(l.bands[1][up] == mvnav::MbRect{4 * p, 4 * p + 4, 10, 13});
    CHECK(l.bands[2][up] == mvnav::MbRect{4 * p, 4 * p + 4, 13, 15});
  }
  int b = -1, p = -1;
  CHECK_FALSE(l.locate(0, 6, b, p));
  REQUIRE(l.locate(19, 14, b, p));
  CHECK(b == 2);
  CHECK(p == 4);

  const auto l2 = mvnav::PrecipiceLayout::for_frame(640, 480);
  CHECK(l2.mb_cols == 40);
  CHECK(l2.mb_rows == 30);
  // Same image area: lower 16 MB rows, 6/6/4 rows, 8 MB wide patches.
  CHECK(l2.bands[0][0] == mvnav::MbRect{0, 8, 14, 20});
  CHECK(l2.bands[1][2] == mvnav::MbRect{16, 24, 20, 26});
  CHECK(l2.bands[2][4] == mvnav::MbRect{32, 40, 26, 30});
  CHECK_THROWS_AS(mvnav::PrecipiceLayout::for_frame(64, 240), mvnav::ConfigError);
  CHECK_THROWS_AS(mvnav::PrecipiceLayout::for_frame(320, 32), mvnav::ConfigError);
}

TEST_CASE("precipice: on a flat floor every patch reads the robot's step", "[core][precipice]") {
  for (const auto& size : {std::pair{320, 240}, std::pair{640, 480}}) {
    mvnav::CameraSetup s{};
    s.width_px = size.first;
    s.height_px = size.second;
    const mvnav::CameraModel cam(s);
    const mvnav::LookupTable lut(s);
    for (const double dx : {0.01, 0.03, 0.05}) {
      // Fine sub-pel scale: the implied step equals dx up to 1/131070 px rounding.
      auto f = mvnav::testing::exact_field(cam, dx, 0.0, 0.0, 65535);
      const auto ev = mvnav::evaluate_bands(f, lut, PrecipiceParams{});
      for (const auto& band : ev) {
        CHECK(band.valid);
        CHECK(band.valid_patches == 5);
        CHECK(band.mean_step_m == Approx(dx).epsilon(1e-3));
        for (std::size_t p = 0; p < 5; ++p) {
          CHECK(band.patch_step_m[p] == Approx(dx).epsilon(1e-3));
          CHECK(band.patch_vectors[p] > 0);
        }
      }
    }
  }
}

TEST_CASE("precipice: quantisation against half of the PANIC band (thesis) and the tighter ratio",
          "[core][precipice]") {
  const mvnav::CameraModel cam{mvnav::CameraSetup{}};
  const mvnav::LookupTable lut(cam.setup());
  const double dx = 0.03;
  // WATCHING band reads 0.6 of the step, as a floor 0.31*(1/0.6-1) = 20.7 cm lower would.
  const auto up = mvnav::testing::exact_field(cam, dx, 0.0, 0.0, 65535);
  const auto low = mvnav::testing::exact_field(cam, 0.6 * dx, 0.0, 0.0, 65535);
  mvnav::MotionField f = up;
  f.mutable_vectors().clear();
  const auto layout = mvnav::PrecipiceLayout::for_frame(320, 240);
  for (std::size_t i = 0; i < up.size(); ++i) {
    int b = -1, p = -1;
    const bool in = layout.locate(up.vectors()[i].dst_x / 16, up.vectors()[i].dst_y / 16, b, p);
    f.add(in && b == 0 ? low.vectors()[i] : up.vectors()[i]);
  }
  const auto thesis = mvnav::evaluate_bands(f, lut, PrecipiceParams::thesis());
  CHECK(thesis[0].mean_step_m == Approx(0.6 * dx).epsilon(1e-3));
  CHECK(thesis[0].valid);  // 0.6 >= 0.5: the thesis rule cannot see it
  const auto tight = mvnav::evaluate_bands(f, lut, PrecipiceParams{});
  CHECK_FALSE(tight[0].valid);  // 0.6 < 0.85
  CHECK(tight[0].valid_patches == 0);
  CHECK(tight[1].valid);
  CHECK(tight[2].valid);
  // An explicit reference: twice the true step makes every band invalid.
  const auto ref = mvnav::evaluate_bands(f, lut, PrecipiceParams{}, 2 * dx);
  for (const auto& band : ref) CHECK_FALSE(band.valid);
  // Far too long vectors (noise on a textureless surface) are no floor evidence by default.
  const auto fast = mvnav::testing::exact_field(cam, 2.0 * dx, 0.0, 0.0, 65535);
  mvnav::MotionField g = up;
  g.mutable_vectors().clear();
  for (std::size_t i = 0; i < up.size(); ++i) {
    int b = -1, p = -1;
    const bool in = layout.locate(up.vectors()[i].dst_x / 16, up.vectors()[i].dst_y / 16, b, p);
    g.add(in && b == 1 ? fast.vectors()[i] : up.vectors()[i]);
  }
  CHECK(mvnav::evaluate_bands(g, lut, PrecipiceParams::thesis())[1].valid);
  CHECK_FALSE(mvnav::evaluate_bands(g, lut, PrecipiceParams{})[1].valid);  // 2.0 > 1.6
  // A band baseline of 0.7 (learned encoder bias) lowers that band's threshold to 0.85 * 0.7.
  const auto based = mvnav::evaluate_bands(f, lut, PrecipiceParams{}, std::nan(""), {0.7, 1.0, 1.0});
  CHECK(based[0].valid);  // 0.6 >= 0.595
  CHECK(based[0].baseline_ratio == 0.7);
  // Two blank patches keep a band valid, three make it invalid (more than half are 0).
  const auto two = without(up, [](int b, int p) { return b == 1 && p < 2; });
  const auto three = without(up, [](int b, int p) { return b == 1 && p < 3; });
  CHECK(mvnav::evaluate_bands(two, lut, PrecipiceParams::thesis())[1].valid);
  CHECK(mvnav::evaluate_bands(two, lut, PrecipiceParams::thesis())[1].valid_patches == 3);
  CHECK_FALSE(mvnav::evaluate_bands(three, lut, PrecipiceParams::thesis())[1].valid);
}

TEST_CASE("precipice: 3-frame persistence, PANIC checked every frame, recovery after 3 valid frames",
          "[core][precipice]") {
  const mvnav::CameraModel cam{mvnav::CameraSetup{}};
  for (const auto& params : {PrecipiceParams::thesis(), PrecipiceParams{}}) {
    mvnav::PrecipiceDetector det(cam.setup(), params);
    const double dx = 0.02;
    std::int64_t i = 0;
    auto feed = [&](bool watching, bool warning, bool panic) {
      const auto f = blank_bands(flat(cam, dx, i), watching, warning, panic);
      ++i;
      return det.update(f, forward_step(dx));
    };
    for (int k = 0; k < 5; ++k) CHECK(feed(false, false, false).state == CliffState::kClear);
    // WATCHING band invalid: flagged on the 3rd consecutive frame, not before.
    CHECK(feed(true, false, false).state == CliffState::kClear);
    CHECK(feed(true, false, false).state == CliffState::kClear);
    const auto w = feed(true, false, false);
    CHECK(w.state == CliffState::kWatching);
    CHECK(w.watching);
    CHECK(w.reason == DangerReason::kEdge);
    CHECK(w.band(Band::kWatching).invalid_run == 3);
    // WARNING band invalid too: 3 frames later WARNING; the PANIC band is still fine.
    CHECK(feed(true, true, false).state == CliffState::kWatching);
    CHECK(feed(true, true, false).state == CliffState::kWatching);
    CHECK(feed(true, true, false).state == CliffState::kWarning);
    CHECK(feed(true, true, false).state == CliffState::kWarning);
    // PANIC band invalid: PANIC in that very frame (no persistence).
    const auto p = feed(true, true, true);
    CHECK(p.state == CliffState::kPanic);
    CHECK(p.panic);
    CHECK(p.reason == DangerReason::kEdge);
    // PANIC follows the PANIC band frame by frame while WARNING holds.
    CHECK_FALSE(feed(true, true, false).panic);
    CHECK(feed(true, true, true).panic);
    // Recovery: everything valid again; flags clear after 3 consecutive valid frames.
    CHECK(feed(false, false, false).state == CliffState::kWarning);
    CHECK(feed(false, false, false).state == CliffState::kWarning);
    const auto r = feed(false, false, false);
    CHECK(r.state == CliffState::kClear);
    CHECK_FALSE(r.watching);
    CHECK_FALSE(r.warning);
    // An interrupted run does not count: 2 invalid, 1 valid, 2 invalid never raises WATCHING.
    CHECK(feed(true, false, false).state == CliffState::kClear);
    CHECK(feed(true, false, false).state == CliffState::kClear);
    CHECK(feed(false, false, false).state == CliffState::kClear);
    CHECK(feed(true, false, false).state == CliffState::kClear);
    CHECK(feed(true, false, false).state == CliffState::kClear);
    CHECK(feed(false, false, false).state == CliffState::kClear);
    // WARNING needs WATCHING: the WARNING band alone, however long, raises nothing.
    for (int k = 0; k < 6; ++k) CHECK(feed(false, true, false).state == CliffState::kClear);
    // ... and without WARNING a blank PANIC band is no PANIC.
    for (int k = 0; k < 3; ++k) CHECK_FALSE(feed(false, false, true).panic);
  }
}

TEST_CASE("precipice: the trench: PANIC although WATCHING has recovered", "[core][precipice]") {
  const mvnav::CameraModel cam{mvnav::CameraSetup{}};
  mvnav::PrecipiceDetector det(cam.setup(), PrecipiceParams::thesis());
  const double dx = 0.02;
  std::int64_t i = 0;
  auto feed = [&](bool watching, bool warning, bool panic) {
    const auto f = blank_bands(flat(cam, dx, i), watching, warning, panic);
    ++i;
    return det.update(f, forward_step(dx));
  };
  for (int k = 0; k < 3; ++k) feed(false, false, false);
  // The trench enters WATCHING, then WARNING; the far floor reappears in WATCHING.
  for (int k = 0; k < 3; ++k) feed(true, false, false);
  for (int k = 0; k < 3; ++k) feed(true, true, false);
  REQUIRE(det.last_report().warning);
  for (int k = 0; k < 3; ++k) feed(false, true, false);
  const auto& before = det.last_report();
  CHECK_FALSE(before.watching);  // WATCHING recovered after 3 valid frames
  CHECK(before.warning);         // WARNING still flagged (its band is still invalid)
  const auto p = feed(false, true, true);
  CHECK(p.panic);
  CHECK_FALSE(p.watching);
  CHECK(p.state == CliffState::kPanic);
}

TEST_CASE("precipice: PANIC only while FORWARD, flags are frozen otherwise", "[core][precipice]") {
  const mvnav::CameraModel cam{mvnav::CameraSetup{}};
  mvnav::PrecipiceDetector det(cam.setup(), PrecipiceParams::thesis());
  const double dx = 0.02;
  std::int64_t i = 0;
  auto feed = [&](bool w, bool wa, bool p, const mvnav::OdometryStep& step) {
    const auto f = blank_bands(flat(cam, dx, i), w, wa, p);
    ++i;
    return det.update(f, step);
  };
  for (int k = 0; k < 3; ++k) feed(true, false, false, forward_step(dx));
  for (int k = 0; k < 3; ++k) feed(true, true, false, forward_step(dx));
  REQUIRE(det.last_report().warning);
  // The same PANIC-band evidence while the odometry says LEFT, RIGHT, BACKWARD: no PANIC.
  for (const auto m : {MotionClass::kLeft, MotionClass::kRight, MotionClass::kBackward}) {
    const auto r = feed(true, true, true, {mvnav::StepStatus::kOk, m, 100, 0.0, 0.1});
    CHECK_FALSE(r.panic);
    CHECK_FALSE(r.forward);
    CHECK_FALSE(r.judged);
    CHECK(r.warning);  // frozen, not cleared
    CHECK(r.state == CliffState::kWarning);
  }
  // Many valid frames while turning do not clear the flags (nothing is judged).
  for (int k = 0; k < 5; ++k) feed(false, false, false, {mvnav::StepStatus::kOk, MotionClass::kLeft, 100, 0.0, 0.1});
  CHECK(det.last_report().warning);
  // FORWARD again: PANIC at once.
  CHECK(feed(true, true, true, forward_step(dx)).panic);
}

TEST_CASE("precipice: fail-safe on missing data, stale frames and gaps", "[core][precipice]") {
  const mvnav::CameraModel cam{mvnav::CameraSetup{}};
  const double dx = 0.02;
  const mvnav::PrecipiceContext commanded{.commanded_forward = true};

  SECTION("commanded forward, the field says STOP (too few vectors)") {
    mvnav::PrecipiceDetector det(cam.setup());
    for (std::int64_t i = 0; i < 3; ++i) CHECK_FALSE(det.update(flat(cam, dx, i), forward_step(dx), commanded).panic);
    mvnav::MotionField empty_p = flat(cam, dx, 3);
    empty_p.mutable_vectors().resize(10);  // 10 vectors, none in the bands
    const auto r = det.update(empty_p, stop_step(), commanded);
    CHECK(r.panic);
    CHECK(r.state == CliffState::kPanic);
    CHECK(r.reason == DangerReason::kTooFewVectors);
    // A standing robot that is not commanded forward: no danger.
    mvnav::PrecipiceDetector idle(cam.setup());
    mvnav::MotionField still(320, 240);
    still.reset(0, 0.0, mvnav::PictureType::kP, 320, 240);
    for (std::int64_t i = 0; i < 5; ++i) {
      still.set_frame_index(i);
      still.set_time_s(0.1 * static_cast<double>(i));
      CHECK_FALSE(idle.update(still, stop_step()).panic);
    }
  }
  SECTION("forward belief outlives a few STOP frames when nothing is commanded") {
    mvnav::PrecipiceDetector det(cam.setup(), PrecipiceParams{.forward_hold_frames = 2});
    for (std::int64_t i = 0; i < 3; ++i) det.update(flat(cam, dx, i), forward_step(dx));
    auto blank = without(flat(cam, dx, 3), [](int, int) { return true; });  // no vector in the bands
    CHECK(det.update(blank, stop_step()).reason == DangerReason::kTooFewVectors);
    blank.set_frame_index(4);
    blank.set_time_s(0.4);
    CHECK(det.update(blank, stop_step()).panic);
    blank.set_frame_index(5);
    blank.set_time_s(0.5);
    CHECK_FALSE(det.update(blank, stop_step()).panic);  // the hold has run out: a stop
  }
  SECTION("commanded forward, the field says another motion for too long") {
    mvnav::PrecipiceDetector det(cam.setup(), PrecipiceParams{.max_mismatch_frames = 2});
    const mvnav::OdometryStep back{mvnav::StepStatus::kOk, MotionClass::kBackward, 100, -dx, 0.0};
    CHECK_FALSE(det.update(flat(cam, dx, 0), back, commanded).panic);
    CHECK(det.last_report().judged);  // the bands are still judged
    CHECK_FALSE(det.update(flat(cam, dx, 1), back, commanded).panic);
    const auto r = det.update(flat(cam, dx, 2), back, commanded);
    CHECK(r.panic);
    CHECK(r.reason == DangerReason::kMotionMismatch);
    CHECK_FALSE(det.update(flat(cam, dx, 3), forward_step(dx), commanded).panic);
    CHECK_FALSE(det.update(flat(cam, dx, 4), back, commanded).panic);  // the count starts again
  }
  SECTION("commanded forward, the odometry says STOP but the bands hold enough vectors") {
    mvnav::PrecipiceDetector det(cam.setup());
    const auto r = det.update(flat(cam, dx, 0), stop_step(), commanded);
    CHECK_FALSE(r.panic);
    CHECK(r.judged);
  }
  SECTION("stale frame") {
    mvnav::PrecipiceDetector det(cam.setup(), PrecipiceParams{.max_frame_age_s = 0.2});
    CHECK_FALSE(det.update(flat(cam, dx, 0), forward_step(dx), {.frame_age_s = 0.05}).panic);
    const auto r = det.update(flat(cam, dx, 1), forward_step(dx), {.frame_age_s = 0.5});
    CHECK(r.panic);
    CHECK(r.reason == DangerReason::kStaleFrame);
    // Not forward: a stale frame is no danger.
    CHECK_FALSE(det.update(flat(cam, dx, 2), {mvnav::StepStatus::kOk, MotionClass::kLeft, 100, 0.0, 0.1},
                           {.frame_age_s = 0.5})
                    .panic);
  }
  SECTION("gap in frame indices or time") {
    mvnav::PrecipiceDetector det(cam.setup(), PrecipiceParams{.max_skipped_frames = 1, .max_frame_interval_s = kInf});
    CHECK_FALSE(det.update(flat(cam, dx, 0), forward_step(dx)).panic);
    CHECK_FALSE(det.update(flat(cam, dx, 2), forward_step(dx)).panic);  // one skipped: tolerated
    const auto r = det.update(flat(cam, dx, 5), forward_step(dx));      // two skipped
    CHECK(r.panic);
    CHECK(r.reason == DangerReason::kFrameGap);
    CHECK_FALSE(r.judged);
    CHECK(det.update(flat(cam, dx, 4), forward_step(dx)).reason == DangerReason::kFrameGap);  // backwards
    CHECK_FALSE(det.update(flat(cam, dx, 5), forward_step(dx)).panic);

    mvnav::PrecipiceDetector timed(cam.setup(), PrecipiceParams{.max_frame_interval_s = 0.25});
    auto f0 = flat(cam, dx, 0);
    auto f1 = flat(cam, dx, 1);
    f1.set_time_s(0.5);  // consecutive indices, but half a second apart
    CHECK_FALSE(timed.update(f0, forward_step(dx)).panic);
    CHECK(timed.update(f1, forward_step(dx)).reason == DangerReason::kFrameGap);
  }
  SECTION("a gap of more than max_frame_gap_frames periods: PANIC while it lasts and at its end") {
    // The interval limit off: only the period-based one (3 periods by default) applies.
    mvnav::PrecipiceDetector det(cam.setup(), PrecipiceParams{.max_frame_interval_s = kInf});
    const mvnav::PrecipiceContext at_10hz{.frame_period_s = 0.1};
    const auto at = [&](std::int64_t i, double t) {
      auto f = flat(cam, dx, i);
      f.set_time_s(t);
      return f;
    };
    CHECK(det.overdue_at_s(at_10hz) == kInf);  // no field yet
    CHECK_FALSE(det.update(at(0, 0.0), forward_step(dx), at_10hz).panic);
    CHECK_FALSE(det.update(at(1, 0.1), forward_step(dx), at_10hz).panic);
    CHECK(det.overdue_at_s(at_10hz) == Approx(0.4));
    CHECK_FALSE(det.overdue(0.39, at_10hz));  // under 3 periods since the last field
    const auto o = det.overdue(0.45, at_10hz);
    REQUIRE(o);
    CHECK(o->panic);
    CHECK(o->state == CliffState::kPanic);
    CHECK(o->reason == DangerReason::kFrameGap);
    CHECK(o->frame_index == 1);
    CHECK(o->time_s == Approx(0.45));
    CHECK_FALSE(o->judged);
    CHECK(det.overdue(1.05, at_10hz));         // still, while it lasts
    CHECK_FALSE(det.last_report().panic);      // the detector's state is untouched
    CHECK_FALSE(det.overdue(1.05, {}));        // period unknown (and no interval limit): unchecked
    // The field that ends the gap: consecutive index, 1 s later.
    const auto r = det.update(at(2, 1.1), forward_step(dx), at_10hz);
    CHECK(r.panic);
    CHECK(r.reason == DangerReason::kFrameGap);
    CHECK_FALSE(det.update(at(3, 1.2), forward_step(dx), at_10hz).panic);
    // 2.5 periods is no gap; at 5 Hz the limit is 0.6 s.
    CHECK_FALSE(det.update(at(4, 1.45), forward_step(dx), at_10hz).panic);
    const mvnav::PrecipiceContext at_5hz{.frame_period_s = 0.2};
    CHECK_FALSE(det.update(at(5, 2.0), forward_step(dx), at_5hz).panic);
    CHECK(det.update(at(6, 2.7), forward_step(dx), at_5hz).reason == DangerReason::kFrameGap);
    // The interval limit still applies without a period, and caps it with one.
    mvnav::PrecipiceDetector capped(cam.setup(), PrecipiceParams{.max_frame_interval_s = 0.25});
    CHECK_FALSE(capped.update(at(0, 0.0), forward_step(dx)).panic);
    CHECK(capped.overdue_at_s() == Approx(0.25));
    CHECK(capped.overdue(0.3));
    CHECK(capped.overdue_at_s(at_5hz) == Approx(0.25));

    // Not forward: a silent camera is no danger, unless the robot is commanded forward.
    mvnav::PrecipiceDetector still(cam.setup());
    (void)still.update(at(0, 0.0), stop_step(), at_10hz);
    CHECK_FALSE(still.overdue(5.0, at_10hz));
    const auto c = still.overdue(5.0, {.commanded_forward = true, .frame_period_s = 0.1});
    REQUIRE(c);
    CHECK(c->reason == DangerReason::kFrameGap);
  }
  SECTION("I-frames repeat the previous judgement, then count as no data") {
    mvnav::PrecipiceDetector det(cam.setup(), PrecipiceParams{.max_blind_frames = 1});
    for (std::int64_t i = 0; i < 3; ++i) det.update(flat(cam, dx, i), forward_step(dx));
    mvnav::MotionField intra(320, 240);
    intra.reset(3, 0.3, mvnav::PictureType::kI, 320, 240);
    const mvnav::OdometryStep istep{mvnav::StepStatus::kIntraFrame, MotionClass::kStop, 0, 0.0, 0.0};
    const auto r1 = det.update(intra, istep);
    CHECK_FALSE(r1.panic);
    CHECK_FALSE(r1.judged);
    CHECK(r1.frame_index == 3);
    intra.reset(4, 0.4, mvnav::PictureType::kI, 320, 240);
    const auto r2 = det.update(intra, istep);
    CHECK(r2.panic);
    CHECK(r2.reason == DangerReason::kNoData);
    CHECK_FALSE(det.update(flat(cam, dx, 5), forward_step(dx)).panic);
  }
}

TEST_CASE("precipice: approach to white paper: both methods PANIC before the edge leaves the view",
          "[core][precipice]") {
  const mvnav::CameraModel cam{mvnav::CameraSetup{}};
  const double bottom_m = mvnav::derive_geometry(cam.setup()).bottom_distance_m;  // 0.52 m
  for (const auto& params : {PrecipiceParams::thesis(), PrecipiceParams{}, PrecipiceParams::slope()}) {
    for (const double dx : {0.005, 0.02, 0.05}) {
      const auto run = drive_to_edge(cam, params, dx, 1.4, Beyond::kPaper, 0.0);
      INFO("method " << to_string(params.method) << " dx " << dx);
      REQUIRE_FALSE(std::isnan(run.panic_edge_m));
      // PANIC while the edge is still in view or at most one step past its bottom row.
      CHECK(run.panic_edge_m >= bottom_m - dx - 1e-9);
      CHECK(run.panic_edge_m <= 0.75);
    }
  }
}

TEST_CASE("precipice: a stair step: the thesis rule misses it, the held reference sees 10 cm and more",
          "[core][precipice]") {
  const mvnav::CameraModel cam{mvnav::CameraSetup{}};
  const double bottom_m = mvnav::derive_geometry(cam.setup()).bottom_distance_m;
  for (const double dx : {0.005, 0.02, 0.05}) {
    INFO("dx " << dx);
    const auto thesis = drive_to_edge(cam, PrecipiceParams::thesis(), dx, 1.4, Beyond::kDrop, 0.18);
    CHECK(std::isnan(thesis.panic_edge_m));
    for (const double drop : {0.10, 0.18, 1.0}) {
      INFO("drop " << drop);
      const auto held = drive_to_edge(cam, PrecipiceParams{}, dx, 1.4, Beyond::kDrop, drop);
      REQUIRE_FALSE(std::isnan(held.panic_edge_m));
      CHECK(held.panic_edge_m >= bottom_m - dx - 1e-9);
      // Once the edge has left the view (only the lower floor is seen) PANIC stays raised.
      CHECK(held.reports.back().panic);
    }
    // A 4 cm step reads 0.89 of the step: above the 0.85 ratio, not a precipice.
    const auto small = drive_to_edge(cam, PrecipiceParams{}, dx, 1.4, Beyond::kDrop, 0.04);
    CHECK(std::isnan(small.panic_edge_m));
  }
}

TEST_CASE("precipice: layout scaling: the same approach PANICs at 640x480", "[core][precipice]") {
  mvnav::CameraSetup s{};
  s.width_px = 640;
  s.height_px = 480;
  const mvnav::CameraModel cam(s);
  const double bottom_m = mvnav::derive_geometry(s).bottom_distance_m;
  for (const auto kind : {Beyond::kPaper, Beyond::kDrop}) {
    const auto run = drive_to_edge(cam, PrecipiceParams{}, 0.02, 1.4, kind, 0.18);
    REQUIRE_FALSE(std::isnan(run.panic_edge_m));
    CHECK(run.panic_edge_m >= bottom_m - 0.02 - 1e-9);
    CHECK(run.panic_edge_m <= 0.75);
  }
}

TEST_CASE("precipice: no alarm on a flat floor at any speed, with speed changes", "[core][precipice]") {
  const mvnav::CameraModel cam{mvnav::CameraSetup{}};
  for (const auto& params : {PrecipiceParams::thesis(), PrecipiceParams{}, PrecipiceParams::slope()}) {
    mvnav::PrecipiceDetector det(cam.setup(), params);
    std::int64_t i = 0;
    // Accelerate 0.5 -> 5 cm per frame and back, quarter-pel fields.
    for (int k = 0; k < 60; ++k, ++i) {
      const double dx = 0.005 + 0.045 * (k < 30 ? k : 59 - k) / 29.0;
      const auto r = det.update(flat(cam, dx, i), forward_step(dx), {.commanded_forward = true});
      INFO("method " << to_string(params.method) << " frame " << k);
      CHECK(r.state == CliffState::kClear);
    }
  }
}

namespace {

/// The WARNING band's patches 0-2 read `ratio` of the step (the encoder's short-vector bias
/// at low speed: in the closed loop one such frame during a start from rest made the
/// detector hold its reference).
mvnav::MotionField short_warning(const mvnav::CameraModel& cam, const mvnav::MotionField& f, double dx_m,
                                 double ratio) {
  const auto layout = mvnav::PrecipiceLayout::for_frame(f.width_px(), f.height_px());
  const auto low = flat(cam, ratio * dx_m, f.frame_index());
  mvnav::MotionField out = f;
  out.mutable_vectors().clear();
  for (const auto& v : f.vectors()) {
    int b = -1, p = -1;
    if (layout.locate(v.dst_x / 16, v.dst_y / 16, b, p) && b == 1 && p < 3) continue;
    out.add(v);
  }
  for (const auto& w : low.vectors()) {
    int b = -1, p = -1;
    if (layout.locate(w.dst_x / 16, w.dst_y / 16, b, p) && b == 1 && p < 3) out.add(w);
  }
  return out;
}

/// A start from rest as in the closed loop: 5 still frames, then 300 mm/s^2 at 10 fps (the
/// step grows 3 mm per frame) to 50 cm/s (5 cm per frame), then `cruise` frames at that
/// speed. commanded_forward switches on once the step is half the final one (before that
/// the odometry's FORWARD class decides). Frame `short_frame` (counted from the first moving
/// frame; -1: none) has a short WARNING band. `edge_m`: an edge that far ahead of the camera
/// at the start (infinity: none). Returns the reports and sets panic_edge_m.
Run start_from_rest(const mvnav::CameraModel& cam, const PrecipiceParams& params, int short_frame, int cruise,
                    double edge_m = kInf, Beyond kind = Beyond::kPaper, double drop_m = 0.0) {
  const mvnav::LookupTable lut(cam.setup());
  mvnav::PrecipiceDetector det(lut, params);
  Run run;
  std::int64_t i = 0;
  for (; i < 5; ++i) run.reports.push_back(det.update(flat(cam, 0.0, i), stop_step()));
  const double top = 0.05, accel_step = 0.3 * 0.1 * 0.1;  // m per frame, m per frame per frame
  double travelled = 0.0;
  for (int k = 1; k <= 200; ++k, ++i) {
    const double dx = std::min(top, accel_step * k);
    const int ramp_frames = static_cast<int>(std::ceil(top / accel_step));
    if (k > ramp_frames + cruise) break;
    travelled += dx;
    const double edge = edge_m - travelled;
    if (edge < 0.2) break;
    auto f = std::isinf(edge_m) ? flat(cam, dx, i) : approach(cam, lut, dx, edge, kind, drop_m, i);
    if (k - 1 == short_frame) f = short_warning(cam, f, dx, 0.55);
    run.reports.push_back(det.update(f, forward_step(dx), {.commanded_forward = dx >= 0.5 * top}));
    if (run.reports.back().panic && std::isnan(run.panic_edge_m)) run.panic_edge_m = edge;
  }
  return run;
}

}  // namespace

TEST_CASE("precipice: no PANIC while speeding up from rest, a held reference follows the speed",
          "[core][precipice]") {
  const mvnav::CameraModel cam{mvnav::CameraSetup{}};
  // One short WARNING frame anywhere in the ramp (0.3 ... 5 cm per frame), or none.
  int reanchored = 0;
  for (int short_frame = -1; short_frame < 17; ++short_frame) {
    INFO("short WARNING band in ramp frame " << short_frame);
    const auto run = start_from_rest(cam, PrecipiceParams{}, short_frame, 20);
    REQUIRE(run.reports.size() == 5 + 17 + 20);
    for (const auto& r : run.reports) {
      INFO("frame " << r.frame_index << " state " << to_string(r.state) << " ref " << r.reference_step_m);
      CHECK_FALSE(r.panic);
      CHECK(r.state != CliffState::kWarning);
      if (r.reference_reanchored) {
        ++reanchored;
        CHECK_FALSE(r.reference_held);
      }
    }
    // At cruise the reference is the true step, held or not.
    CHECK(run.reports.back().reference_step_m == Approx(0.05).epsilon(0.02));
    CHECK(run.reports.back().state == CliffState::kClear);
  }
  CHECK(reanchored > 0);  // the hold was taken and dropped on the way up
  // The failure this guards against: without the re-anchor, a hold taken early in the ramp
  // lags the speed until every patch is above patch_upper_ratio x the held step.
  const auto stale = start_from_rest(cam, PrecipiceParams{.speedup_ratio = kInf}, 2, 20);
  bool stale_panic = false;
  for (const auto& r : stale.reports) stale_panic = stale_panic || (r.panic && r.reason == DangerReason::kEdge);
  CHECK(stale_panic);
}

TEST_CASE("precipice: after a start from rest a stair step and white paper still PANIC in view",
          "[core][precipice]") {
  const mvnav::CameraModel cam{mvnav::CameraSetup{}};
  const double bottom_m = mvnav::derive_geometry(cam.setup()).bottom_distance_m;
  for (const int short_frame : {-1, 3, 12}) {
    for (const auto& [kind, drop] : {std::pair{Beyond::kPaper, 0.0}, std::pair{Beyond::kDrop, 0.18},
                                     std::pair{Beyond::kDrop, 0.10}, std::pair{Beyond::kDrop, 1.5}}) {
      INFO("short frame " << short_frame << " drop " << drop);
      // 1.6 m ahead: the ramp takes 41 cm, the edge enters WATCHING (~1 m) at cruise speed.
      const auto run = start_from_rest(cam, PrecipiceParams{}, short_frame, 100, 1.6, kind, drop);
      REQUIRE_FALSE(std::isnan(run.panic_edge_m));
      CHECK(run.panic_edge_m >= bottom_m - 0.05 - 1e-9);
      CHECK(run.panic_edge_m <= 0.75);
      CHECK(run.reports.back().panic);  // still PANIC once only the lower floor / paper is seen
    }
    // A 4 cm step is no precipice, accelerating or not.
    const auto small = start_from_rest(cam, PrecipiceParams{}, short_frame, 100, 1.6, Beyond::kDrop, 0.04);
    CHECK(std::isnan(small.panic_edge_m));
  }
}

TEST_CASE("precipice: least-squares trend over the last 10 band values (Eq 6.1-6.2)", "[core][precipice]") {
  const mvnav::CameraModel cam{mvnav::CameraSetup{}};
  mvnav::PrecipiceDetector det(cam.setup(), PrecipiceParams{.trend_frames = 10});
  // A steady acceleration: the step grows 1 mm per frame; every band reads the step.
  for (int k = 0; k < 15; ++k) {
    const double dx = 0.01 + 0.001 * k;
    auto f = mvnav::testing::exact_field(cam, dx, 0.0, 0.0, 65535);
    f.set_frame_index(k);
    f.set_time_s(0.1 * k);
    const auto& r = det.update(f, forward_step(dx));
    const int n = std::min(k + 1, 10);
    for (const auto& band : r.bands) {
      CHECK(band.trend.count == n);
      if (n >= 2) {
        CHECK(band.trend.slope_m_per_frame == Approx(0.001).epsilon(2e-3));
        // Newest value at x = n - 1 is the current step; prediction one frame ahead.
        CHECK(band.trend.intercept_m + band.trend.slope_m_per_frame * (n - 1) == Approx(dx).epsilon(1e-3));
        CHECK(band.trend.predicted_next_m() == Approx(dx + 0.001).epsilon(1e-3));
        CHECK(band.relative_step == Approx(1.0).epsilon(1e-3));  // every band reads the PANIC band's step
        CHECK(std::abs(band.relative_slope_per_frame) < 1e-3);
      }
    }
  }
}

TEST_CASE("precipice: with estimate_step on exact fields the default detector stays clear", "[core][precipice]") {
  const mvnav::CameraModel cam{mvnav::CameraSetup{}};
  const mvnav::LookupTable lut(cam.setup());
  mvnav::PrecipiceState state{};
  const PrecipiceParams params{};
  for (std::int64_t i = 0; i < 12; ++i) {
    const auto f = flat(cam, 0.015, i);
    const auto step = mvnav::estimate_step(f, lut);
    REQUIRE(step.motion == MotionClass::kForward);
    const auto r = mvnav::precipice_step(state, f, step, lut, params, {.commanded_forward = true});
    CHECK(r.state == CliffState::kClear);
    CHECK(r.judged);
    CHECK(r.odometry_step_m == Approx(0.015).epsilon(0.02));
  }
  // A field of another frame size is refused.
  mvnav::MotionField wrong(640, 480);
  wrong.reset(12, 1.2, mvnav::PictureType::kP, 640, 480);
  wrong.add(mvnav::BlockVector{});
  CHECK_THROWS_AS(mvnav::precipice_step(state, wrong, forward_step(0.01), lut, params), mvnav::ConfigError);
}

TEST_CASE("precipice: parameter validation names the field", "[core][precipice]") {
  CHECK_NOTHROW(PrecipiceParams{}.validate());
  CHECK_NOTHROW(PrecipiceParams::thesis().validate());
  CHECK_NOTHROW(PrecipiceParams::slope().validate());
  CHECK(PrecipiceParams::thesis().patch_ratio == 0.5);
  CHECK(PrecipiceParams::thesis().method == mvnav::PrecipiceMethod::kThesis);
  const std::vector<std::pair<PrecipiceParams, std::string>> bad{
      {PrecipiceParams{.patch_ratio = 0.0}, "patch_ratio"},
      {PrecipiceParams{.patch_ratio = 1.5}, "patch_ratio"},
      {PrecipiceParams{.patch_ratio = std::nan("")}, "patch_ratio"},
      {PrecipiceParams{.persistence_frames = 0}, "persistence_frames"},
      {PrecipiceParams{.recovery_frames = 0}, "recovery_frames"},
      {PrecipiceParams{.trend_frames = 1}, "trend_frames"},
      {PrecipiceParams{.trend_frames = 65}, "trend_frames"},
      {PrecipiceParams{.slope_threshold_per_frame = -1.0}, "slope_threshold_per_frame"},
      {PrecipiceParams{.min_vectors = -1}, "min_vectors"},
      {PrecipiceParams{.max_skipped_frames = -1}, "max_skipped_frames"},
      {PrecipiceParams{.max_frame_interval_s = 0.0}, "max_frame_interval_s"},
      {PrecipiceParams{.max_frame_gap_frames = 0}, "max_frame_gap_frames"},
      {PrecipiceParams{.max_frame_age_s = std::nan("")}, "max_frame_age_s"},
      {PrecipiceParams{.max_blind_frames = -1}, "max_blind_frames"},
      {PrecipiceParams{.forward_hold_frames = -2}, "forward_hold_frames"},
      {PrecipiceParams{.max_mismatch_frames = -1}, "max_mismatch_frames"},
      {PrecipiceParams{.patch_upper_ratio = 0.9}, "patch_upper_ratio"},
      {PrecipiceParams{.min_baseline_ratio = 0.0}, "min_baseline_ratio"},
      {PrecipiceParams{.speedup_ratio = 0.99}, "speedup_ratio"},
      {PrecipiceParams{.speedup_ratio = std::nan("")}, "speedup_ratio"},
  };
  for (const auto& [p, field] : bad) {
    INFO(field);
    try {
      p.validate();
      FAIL("no exception");
    } catch (const mvnav::ConfigError& e) {
      CHECK(std::string(e.what()).find(field) != std::string::npos);
    }
    CHECK_THROWS_AS(mvnav::PrecipiceDetector(mvnav::CameraSetup{}, p), mvnav::ConfigError);
  }
  CHECK(to_string(CliffState::kWatching) == "WATCHING");
  CHECK(to_string(CliffState::kPanic) == "PANIC");
  CHECK(to_string(CliffState::kClear) == "CLEAR");
  CHECK(to_string(CliffState::kWarning) == "WARNING");
  CHECK(to_string(DangerReason::kFrameGap) == "frame gap");
}
