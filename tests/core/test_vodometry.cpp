// Visual odometry (thesis Chapter V-VI) on motion fields built from the exact camera model.
#include "catch.hpp"
#include "synthetic_field.hpp"

#include "mvnav/camera.hpp"
#include "mvnav/error.hpp"
#include "mvnav/geometry.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/pose2.hpp"
#include "mvnav/vodometry.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <vector>

using mvnav::deg_to_rad;
using mvnav::MotionClass;
using mvnav::StepStatus;

namespace {

/// The exact quarter-pel field of forward dx then yaw dpsi (tests/support/synthetic_field.hpp).
mvnav::MotionField exact_field(const mvnav::CameraModel& cam, double dx_m, double dpsi_rad,
                               mvnav::PictureType type = mvnav::PictureType::kP) {
  return mvnav::testing::exact_field(cam, dx_m, 0.0, dpsi_rad, 4, type);
}

/// Replaces a share of the evaluated area's vectors (v >= H/2) by uniform random vectors of
/// up to +-max_px in each component (quarter-pel).
mvnav::MotionField with_outliers(mvnav::MotionField f, double share, double max_px, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pick(0.0, 1.0);
  const int max_q = static_cast<int>(max_px * 4);
  std::uniform_int_distribution<int> q(-max_q, max_q);
  std::vector<std::size_t> area;
  for (std::size_t i = 0; i < f.size(); ++i)
    if (f.vectors()[i].dst_y >= f.height_px() / 2) area.push_back(i);
  std::shuffle(area.begin(), area.end(), rng);
  const auto n = static_cast<std::size_t>(std::lround(share * static_cast<double>(area.size())));
  for (std::size_t k = 0; k < n; ++k) {
    auto& v = f.mutable_vectors()[area[k]];
    v.motion_x = q(rng);
    v.motion_y = q(rng);
  }
  return f;
}

/// Mirror image (u -> W - u) of a field: a left turn becomes a right turn.
mvnav::MotionField mirrored(mvnav::MotionField f) {
  for (auto& v : f.mutable_vectors()) {
    v.dst_x = static_cast<std::int16_t>(f.width_px() - v.dst_x);
    v.motion_x = -v.motion_x;
  }
  return f;
}

/// Independent oracle of the LUT-implied translation: mean over MB rows of the row means of
/// Y(ref) - Y(cur), with Y from CameraModel (not the LUT), over the evaluated area's vectors
/// whose reference block stays inside the frame.
double oracle_translation(const mvnav::CameraModel& cam, const mvnav::MotionField& f) {
  const double off = cam.setup().offset_m;
  std::vector<double> sum(static_cast<std::size_t>(f.mb_rows()), 0.0);
  std::vector<int> n(sum.size(), 0);
  for (const auto& v : f.vectors()) {
    if (v.dst_y < f.height_px() / 2 || v.is_zero()) continue;
    const auto ref = v.reference_px();
    if (ref.x() < 8 || ref.x() > f.width_px() - 8 || ref.y() < 8 || ref.y() > f.height_px() - 8) continue;
    const double y_cur = cam.floor_point_robot(v.center_px())->x() - off;
    const double y_ref = cam.floor_point_robot(ref)->x() - off;
    sum[static_cast<std::size_t>(v.dst_y / 16)] += y_ref - y_cur;
    ++n[static_cast<std::size_t>(v.dst_y / 16)];
  }
  double total = 0.0;
  int rows = 0;
  for (std::size_t r = 0; r < sum.size(); ++r)
    if (n[r] > 0) {
      total += sum[r] / n[r];
      ++rows;
    }
  return total / rows;
}

int count_kept(const mvnav::Classification& c) {
  int k = 0;
  for (const auto& r : c.vectors) k += r.kept ? 1 : 0;
  return k;
}

}  // namespace

// ---------------------------------------------------------------------------------------
// Translation

TEST_CASE("vodometry: a forward field votes FORWARD and yields the LUT-implied distance", "[core][vodometry]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  for (const double dx : {0.005, 0.01, 0.02, 0.05}) {
    CAPTURE(dx);
    const auto field = exact_field(cam, dx, 0.0);
    REQUIRE(field.size() == 300);
    mvnav::StepDebug dbg;
    const auto step = mvnav::estimate_step(field, lut, {}, &dbg);
    CHECK(step.status == StepStatus::kOk);
    CHECK(step.motion == MotionClass::kForward);
    // Every vector of the lower 8 MB rows (v >= 120) votes FORWARD and is kept.
    CHECK(dbg.classification.votes_for(MotionClass::kForward) == 160);
    CHECK(dbg.classification.winner_votes == 160);
    CHECK(step.valid_blocks == 160);
    CHECK(step.yaw_rad == 0.0);
    // The heading (mean hit x on the top side) of a pure forward field is the vanishing point.
    CHECK(std::abs(dbg.classification.gate_center_px) < 1.0);
    // The LUT-implied value, against an oracle built on CameraModel.
    CHECK(step.forward_m == Approx(oracle_translation(cam, field)).epsilon(1e-12));
    // The truth, within the quarter-pel rounding of the reference rows: at most 1/8 px times
    // dY/dv, 0.3 mm (bottom) to 0.9 mm (row 120) per row; the worst frame measured 0.32 mm.
    CHECK(step.forward_m == Approx(dx).margin(0.0004));
    const auto median = mvnav::estimate_step(field, lut, {.filter = mvnav::RobustFilter::kMedian});
    CHECK(median.motion == MotionClass::kForward);
    CHECK(median.forward_m == Approx(dx).margin(0.0004));
  }
}

TEST_CASE("vodometry: a backward field votes BACKWARD with a negative distance", "[core][vodometry]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  for (const double dx : {-0.01, -0.02, -0.05}) {
    CAPTURE(dx);
    const auto field = exact_field(cam, dx, 0.0);
    mvnav::StepDebug dbg;
    const auto step = mvnav::estimate_step(field, lut, {}, &dbg);
    CHECK(step.status == StepStatus::kOk);
    CHECK(step.motion == MotionClass::kBackward);
    CHECK(dbg.classification.votes_for(MotionClass::kForward) == 0);
    // The bottom row's (and the diverging side columns') references leave the frame.
    CHECK(step.valid_blocks >= 100);
    CHECK(step.valid_blocks < 160);
    CHECK(step.forward_m < 0.0);
    CHECK(step.forward_m == Approx(oracle_translation(cam, field)).epsilon(1e-12));
    CHECK(step.forward_m == Approx(dx).margin(0.0004));
  }
}

TEST_CASE("vodometry: translation over a sweep of steps is unbiased", "[core][vodometry]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  for (const auto filter : {mvnav::RobustFilter::kMean, mvnav::RobustFilter::kMedian}) {
    double worst = 0.0;
    double sum = 0.0;
    int n = 0;
    for (int k = 4; k <= 120; ++k) {  // 2 mm .. 6 cm per frame, both directions
      for (const double sign : {1.0, -1.0}) {
        const double dx = sign * k * 0.0005;
        const auto step = mvnav::estimate_step(exact_field(cam, dx, 0.0), lut, {.filter = filter});
        REQUIRE(step.motion == (sign > 0 ? MotionClass::kForward : MotionClass::kBackward));
        worst = std::max(worst, std::abs(step.forward_m - dx));
        sum += sign * (step.forward_m - dx);
        ++n;
      }
    }
    CHECK(worst < 0.0004);                   // measured 0.32 mm (mean), 0.36 mm (median)
    CHECK(std::abs(sum / n) < 0.00002);      // measured -0.004 mm, +0.003 mm
  }
}

TEST_CASE("vodometry: RowWeighting::kDisplacement weights each row by its mean vector length",
          "[core][vodometry]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  const double dx = 0.01;
  // A near-exact field (1/65535 px) whose short top row (v = 120, ~1.4 px) was rounded a
  // quarter pel long (+18 %), as a codec's sub-pel rounding does.
  auto field = mvnav::testing::exact_field(cam, dx, 0.0, 0.0, 65535);
  for (auto& v : field.mutable_vectors())
    if (v.dst_y == 120) v.motion_y -= 65535 / 4;  // forward: the reference lies above, motion_y < 0
  mvnav::StepDebug dbg;
  const auto equal = mvnav::estimate_step(field, lut, {}, &dbg);
  const auto weighted = mvnav::estimate_step(field, lut, {.row_weighting = mvnav::RowWeighting::kDisplacement});
  REQUIRE(equal.status == StepStatus::kOk);
  REQUIRE(weighted.status == StepStatus::kOk);
  // Oracle from the per-vector records: per row the mean value and the mean |motion_y|.
  std::map<int, std::pair<double, double>> sum;  // row -> (sum value, sum |my| px)
  std::map<int, int> count;
  const auto vs = field.vectors();
  for (std::size_t i = 0; i < vs.size(); ++i) {
    const auto& rec = dbg.classification.vectors[i];
    if (!rec.kept) continue;
    sum[vs[i].dst_y].first += rec.value;
    sum[vs[i].dst_y].second += std::abs(vs[i].motion_px().y());
    ++count[vs[i].dst_y];
  }
  REQUIRE(sum.size() == 8);
  double mean_of_rows = 0.0, num = 0.0, den = 0.0;
  for (const auto& [row, sv] : sum) {
    const double n = count[row];
    mean_of_rows += sv.first / n / 8.0;
    num += (sv.second / n) * (sv.first / n);
    den += sv.second / n;
  }
  CHECK(equal.forward_m == Approx(mean_of_rows).epsilon(1e-12));
  CHECK(weighted.forward_m == Approx(num / den).epsilon(1e-12));
  // The long rows dilute the short row's rounding error.
  CHECK(std::abs(weighted.forward_m - dx) < 0.7 * std::abs(equal.forward_m - dx));  // measured 0.61
  // The median filter ignores the weighting.
  const auto med = mvnav::estimate_step(field, lut, {.filter = mvnav::RobustFilter::kMedian});
  const auto med_w = mvnav::estimate_step(
      field, lut, {.filter = mvnav::RobustFilter::kMedian, .row_weighting = mvnav::RowWeighting::kDisplacement});
  CHECK(med.forward_m == med_w.forward_m);
}

TEST_CASE("vodometry: the biases scale the estimate", "[core][vodometry]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  const auto fw = exact_field(cam, 0.02, 0.0);
  const auto bw = exact_field(cam, -0.02, 0.0);
  const auto left = exact_field(cam, 0.0, deg_to_rad(1.0));
  const mvnav::VOdometryParams biased{.fw_bias = 0.97, .bw_bias = 1.1, .turn_bias = 0.75};
  CHECK(mvnav::estimate_step(fw, lut, biased).forward_m == Approx(0.97 * mvnav::estimate_step(fw, lut).forward_m));
  CHECK(mvnav::estimate_step(bw, lut, biased).forward_m == Approx(1.1 * mvnav::estimate_step(bw, lut).forward_m));
  CHECK(mvnav::estimate_step(left, lut, biased).yaw_rad == Approx(0.75 * mvnav::estimate_step(left, lut).yaw_rad));
}

// ---------------------------------------------------------------------------------------
// Rotation

TEST_CASE("vodometry: a pure turn's yaw matches the truth with turn_bias 1", "[core][vodometry]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  for (const auto filter : {mvnav::RobustFilter::kMean, mvnav::RobustFilter::kMedian}) {
    double worst = 0.0;
    double worst_rel = 0.0;
    double sum = 0.0;
    int n = 0;
    for (int k = 1; k <= 100; ++k) {  // 0.05 .. 5 deg per frame (thesis turns: 7 deg/s at 10 fps)
      for (const double sign : {1.0, -1.0}) {
        const double dpsi = sign * deg_to_rad(k * 0.05);
        const auto step = mvnav::estimate_step(exact_field(cam, 0.0, dpsi), lut, {.filter = filter});
        REQUIRE(step.status == StepStatus::kOk);
        REQUIRE(step.motion == (sign > 0 ? MotionClass::kLeft : MotionClass::kRight));
        CHECK(step.forward_m == 0.0);
        const double err = step.yaw_rad - dpsi;
        worst = std::max(worst, std::abs(err));
        if (k >= 6) worst_rel = std::max(worst_rel, std::abs(err / dpsi));
        sum += sign * err;
        ++n;
      }
    }
    // Quarter-pel rounding only: measured worst 0.0030 deg (mean) / 0.0070 deg (median) per
    // frame; from 0.3 deg/frame on within 0.18 % / 0.27 %; mean signed error 1e-5 deg.
    CHECK(mvnav::rad_to_deg(worst) < 0.008);
    CHECK(worst_rel < 0.003);
    CHECK(std::abs(mvnav::rad_to_deg(sum / n)) < 0.0002);
  }
  // The thesis' uncorrected linear model would be ~36 % high (its turn_bias 0.75); at
  // 0.7 deg/frame the exact model is within 0.1 %.
  const auto step = mvnav::estimate_step(exact_field(cam, 0.0, deg_to_rad(0.7)), lut);
  CHECK(mvnav::rad_to_deg(step.yaw_rad) == Approx(0.7).epsilon(0.001));
}

TEST_CASE("vodometry: a mirrored turn field flips LEFT/RIGHT and the angle's sign", "[core][vodometry]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  for (const double deg : {0.5, 1.0, 3.0}) {
    CAPTURE(deg);
    const auto left_field = exact_field(cam, 0.0, deg_to_rad(deg));
    const auto left = mvnav::estimate_step(left_field, lut);
    const auto right = mvnav::estimate_step(mirrored(left_field), lut);
    CHECK(left.motion == MotionClass::kLeft);
    CHECK(right.motion == MotionClass::kRight);
    CHECK(left.yaw_rad > 0.0);  // counter-clockwise positive
    CHECK(right.yaw_rad == Approx(-left.yaw_rad).epsilon(1e-12));
    CHECK(right.valid_blocks == left.valid_blocks);
    // The mirror image is the exact field of the opposite turn.
    CHECK(mvnav::estimate_step(exact_field(cam, 0.0, deg_to_rad(-deg)), lut).yaw_rad ==
          Approx(right.yaw_rad).epsilon(1e-12));
  }
}

TEST_CASE("vodometry: a LEFT turn's vectors point left and their reference blocks leave on the left",
          "[core][vodometry]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  const auto field = exact_field(cam, 0.0, deg_to_rad(1.0));
  mvnav::StepDebug dbg;
  const auto step = mvnav::estimate_step(field, lut, {.leaving_tolerance_px = 0.0}, &dbg);
  REQUIRE(step.motion == MotionClass::kLeft);
  int leaving = 0;
  for (std::size_t i = 0; i < field.size(); ++i) {
    const auto& v = field.vectors()[i];
    const auto& rec = dbg.classification.vectors[i];
    if (v.dst_y < 120) {
      CHECK(rec.use == mvnav::VectorUse::kOutsideArea);
      continue;
    }
    CHECK(v.motion_x < 0);
    if (rec.use == mvnav::VectorUse::kLeavesFrame) {
      ++leaving;
      CHECK((v.dst_x == 8 || v.dst_y == 232));  // the leftmost column and the bottom row
    }
  }
  CHECK(leaving > 8);
  CHECK(leaving < 20);
  // The default 2 px overhang tolerance keeps the bottom row (it overhangs by < 2 px) and
  // still drops the leftmost column (the turn moves its references ~8 px out).
  mvnav::StepDebug tol;
  const auto tolerant = mvnav::estimate_step(field, lut, {}, &tol);
  REQUIRE(tolerant.motion == MotionClass::kLeft);
  int leaving_tol = 0;
  for (std::size_t i = 0; i < field.size(); ++i) {
    if (tol.classification.vectors[i].use != mvnav::VectorUse::kLeavesFrame) continue;
    ++leaving_tol;
    CHECK(field.vectors()[i].dst_x == 8);
  }
  CHECK(leaving_tol == 8);
  // With drop_leaving_blocks off (the thesis), they vote as well.
  mvnav::StepDebug all;
  const auto thesis = mvnav::estimate_step(field, lut, {.drop_leaving_blocks = false}, &all);
  CHECK(all.classification.votes_for(MotionClass::kLeft) == 160);
  CHECK(thesis.yaw_rad == Approx(step.yaw_rad).epsilon(0.01));
}

// ---------------------------------------------------------------------------------------
// Robustness

TEST_CASE("vodometry: up to 30 % random vectors leave the vote and (median) estimate intact",
          "[core][vodometry]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  const double dx = 0.02;
  const double dpsi = deg_to_rad(1.0);
  const auto clean_fw = exact_field(cam, dx, 0.0);
  const auto clean_turn = exact_field(cam, 0.0, dpsi);
  for (const double share : {0.2, 0.3}) {
    double worst_fw[2] = {0.0, 0.0};
    double worst_yaw[2] = {0.0, 0.0};
    for (unsigned seed = 1; seed <= 50; ++seed) {
      // Uniformly random vectors up to +-12 px in each component replace `share` of the
      // evaluated area's blocks.
      const auto fw = with_outliers(clean_fw, share, 12.0, seed);
      const auto turn = with_outliers(mirrored(clean_turn), share, 12.0, seed + 1000);
      for (int f = 0; f < 2; ++f) {
        const mvnav::VOdometryParams p{.filter = f == 0 ? mvnav::RobustFilter::kMean : mvnav::RobustFilter::kMedian};
        const auto a = mvnav::estimate_step(fw, lut, p);
        const auto b = mvnav::estimate_step(turn, lut, p);
        REQUIRE(a.motion == MotionClass::kForward);
        REQUIRE(b.motion == MotionClass::kRight);
        worst_fw[f] = std::max(worst_fw[f], std::abs(a.forward_m - dx) / dx);
        worst_yaw[f] = std::max(worst_yaw[f], std::abs(b.yaw_rad + dpsi) / dpsi);
      }
    }
    CAPTURE(share, worst_fw[0], worst_fw[1], worst_yaw[0], worst_yaw[1]);
    // Median: the outliers change nothing beyond the clean field's rounding (0.37 %, 0.06 %).
    CHECK(worst_fw[1] < 0.005);
    CHECK(worst_yaw[1] < 0.003);
    // Mean: gated outliers still pull it (measured at 30 %: 6.5 % and 3.2 %).
    CHECK(worst_fw[0] < 0.08);
    CHECK(worst_yaw[0] < 0.04);
  }
}

TEST_CASE("vodometry: the outlier gate rejects voters far from the mean hit point", "[core][vodometry]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  auto field = exact_field(cam, 0.02, 0.0);
  // Five blocks of the bottom row now point at x = +140 px on the top side: still FORWARD
  // votes, but 140 px from the heading.
  const double v_f = lut.geometry().vanishing_y_px;
  std::vector<std::size_t> bad;
  for (std::size_t i = 0; i < field.size() && bad.size() < 5; ++i) {
    auto& v = field.mutable_vectors()[i];
    if (v.dst_y != 232 || v.dst_x < 100) continue;
    const double x = v.dst_x - 160.0;
    const double y = 120.0 - v.dst_y;
    const double len = 0.05;  // 5 % of the way to the top side
    v.motion_x = static_cast<std::int32_t>(std::lround((140.0 - x) * len * 4));
    v.motion_y = static_cast<std::int32_t>(std::lround(-(v_f - y) * len * 4));
    bad.push_back(i);
  }
  REQUIRE(bad.size() == 5);
  mvnav::StepDebug dbg;
  const auto step = mvnav::estimate_step(field, lut, {}, &dbg);
  CHECK(step.motion == MotionClass::kForward);
  CHECK(dbg.classification.votes_for(MotionClass::kForward) == 160);
  CHECK(step.valid_blocks == 155);
  for (const auto i : bad) {
    CHECK(dbg.classification.vectors[i].vote == MotionClass::kForward);
    CHECK(dbg.classification.vectors[i].gate_px == Approx(140.0).margin(5.0));
    CHECK_FALSE(dbg.classification.vectors[i].kept);
  }
  CHECK(step.forward_m == Approx(0.02).margin(0.0004));
}

// ---------------------------------------------------------------------------------------
// The classifier on single vectors

TEST_CASE("vodometry: single vectors vote by the side of the virtual square they hit", "[core][vodometry]") {
  const mvnav::CameraSetup s{};
  const auto g = mvnav::derive_geometry(s);
  const double v_f = g.vanishing_y_px;  // ~154.9 px
  const mvnav::VOdometryParams p{.min_valid_blocks = 1};
  auto one = [&](int dst_x, int dst_y, double mx_px, double my_px, std::int32_t source = -1) {
    mvnav::MotionField f(320, 240);
    f.reset(0, 0.0, mvnav::PictureType::kP, 320, 240);
    mvnav::BlockVector v;
    v.source = source;
    v.dst_x = static_cast<std::int16_t>(dst_x);
    v.dst_y = static_cast<std::int16_t>(dst_y);
    v.motion_scale = 4;
    v.motion_x = static_cast<std::int32_t>(std::lround(mx_px * 4));
    v.motion_y = static_cast<std::int32_t>(std::lround(my_px * 4));
    f.add(v);
    return mvnav::classify_motion(f, g, p);
  };
  // Image plane: x = u - 160, y = 120 - v (up); the MPEG vector m = (motion_x, -motion_y).
  {
    const auto c = one(160, 200, 0.0, -8.0);  // straight up, toward the vanishing point
    CHECK(c.motion == MotionClass::kForward);
    CHECK(c.vectors[0].gate_px == 0.0);
  }
  CHECK(one(160, 200, 0.0, 8.0).motion == MotionClass::kBackward);  // down: flipped, hits the top
  CHECK(one(160, 200, -8.0, 0.0).motion == MotionClass::kLeft);
  CHECK(one(160, 200, 8.0, 0.0).motion == MotionClass::kRight);
  {
    // From (-120, -80) along (4, 4): the top (s = 58.7) before the right side (s = 68.7).
    const auto c = one(40, 200, 4.0, -4.0);
    CHECK(c.motion == MotionClass::kForward);
    CHECK(c.vectors[0].gate_px == Approx(-120.0 + (v_f + 80.0)).epsilon(1e-12));
  }
  {
    // Along (8, 2): the right side first. Gate: base moved to (-120, 0), hit y = 2 (v_f + 120) / 8.
    const auto c = one(40, 200, 8.0, -2.0);
    CHECK(c.motion == MotionClass::kRight);
    CHECK(c.vectors[0].gate_px == Approx(2.0 * (v_f + 120.0) / 8.0).epsilon(1e-12));
  }
  {
    // Pointing down-left, too shallow for the flipped ray to reach the top; the unflipped ray
    // leaves through the bottom: votes by m_x, LEFT.
    const auto c = one(160, 200, -8.0, 4.0);
    CHECK(c.motion == MotionClass::kLeft);
    CHECK(c.vectors[0].gate_px == Approx(-4.0 * v_f / 8.0).epsilon(1e-12));
  }
  {
    // Pointing down-right steeply: the flipped ray reaches the top: BACKWARD, gated on its hit x.
    const auto c = one(160, 200, 1.0, 4.0);
    CHECK(c.motion == MotionClass::kBackward);
    CHECK(c.vectors[0].gate_px == Approx(-(v_f + 80.0) / 4.0).epsilon(1e-12));
  }
  {
    const auto c = one(160, 200, 0.0, 0.0);
    CHECK(c.motion == MotionClass::kStop);
    CHECK(c.vectors[0].use == mvnav::VectorUse::kZero);
  }
  CHECK(one(160, 40, 0.0, -8.0).vectors[0].use == mvnav::VectorUse::kOutsideArea);
  CHECK(one(160, 200, 0.0, -8.0, 1).vectors[0].use == mvnav::VectorUse::kFutureRef);
  CHECK(one(312, 200, 8.0, 0.0).vectors[0].use == mvnav::VectorUse::kLeavesFrame);
  CHECK(one(300, 200, 4.0, 0.0).motion == MotionClass::kRight);  // reference block 296..312 stays inside
  CHECK(one(312, 200, 0.0, -8.0).motion == MotionClass::kForward);  // touching the edge is inside
  {
    // leaving_tolerance_px: the block 308..324 overhangs by 4 px.
    auto with_tolerance = [&](double tol) {
      mvnav::MotionField f(320, 240);
      f.reset(0, 0.0, mvnav::PictureType::kP, 320, 240);
      mvnav::BlockVector v;
      v.dst_x = 312;
      v.dst_y = 200;
      v.motion_scale = 4;
      v.motion_x = 16;  // 4 px right
      f.add(v);
      return mvnav::classify_motion(f, g, {.min_valid_blocks = 1, .leaving_tolerance_px = tol});
    };
    CHECK(with_tolerance(3.75).vectors[0].use == mvnav::VectorUse::kLeavesFrame);
    CHECK(with_tolerance(4.0).motion == MotionClass::kRight);
  }
}

// ---------------------------------------------------------------------------------------
// Frames without (usable) vectors

TEST_CASE("vodometry: empty, intra and still fields", "[core][vodometry]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  mvnav::MotionField empty(320, 240);
  empty.reset(3, 0.3, mvnav::PictureType::kP, 320, 240);
  auto step = mvnav::estimate_step(empty, lut);
  CHECK(step.status == StepStatus::kNoVectors);
  CHECK(step.motion == MotionClass::kStop);
  CHECK(step.forward_m == 0.0);
  CHECK(step.yaw_rad == 0.0);
  empty.set_type(mvnav::PictureType::kI);
  CHECK(mvnav::estimate_step(empty, lut).status == StepStatus::kIntraFrame);
  empty.set_type(mvnav::PictureType::kUnknown);  // no side data at all: treated as intra
  CHECK(mvnav::estimate_step(empty, lut).status == StepStatus::kIntraFrame);
  // A standing robot: every vector is zero, nothing votes.
  mvnav::StepDebug dbg;
  step = mvnav::estimate_step(exact_field(cam, 0.0, 0.0), lut, {}, &dbg);
  CHECK(step.status == StepStatus::kTooFewValid);
  CHECK(step.motion == MotionClass::kStop);
  CHECK(dbg.classification.winner_votes == 0);
  CHECK(dbg.classification.winner == MotionClass::kStop);
  // A sparse field: 34 FORWARD votes < min_valid_blocks = 35.
  auto sparse = exact_field(cam, 0.02, 0.0);
  auto& vs = sparse.mutable_vectors();
  std::erase_if(vs, [](const mvnav::BlockVector& v) { return v.dst_y < 120; });
  vs.resize(34);
  step = mvnav::estimate_step(sparse, lut, {}, &dbg);
  CHECK(step.status == StepStatus::kTooFewValid);
  CHECK(step.motion == MotionClass::kStop);
  CHECK(dbg.classification.winner == MotionClass::kForward);
  CHECK(dbg.classification.winner_votes == 34);
  CHECK(mvnav::estimate_step(sparse, lut, {.min_valid_blocks = 34}).motion == MotionClass::kForward);
}

TEST_CASE("vodometry: B-frame future-reference vectors are ignored", "[core][vodometry]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  const auto past = exact_field(cam, 0.02, 0.0);
  // The same blocks' future references see the next frame: the opposite vectors.
  auto b = past;
  b.set_type(mvnav::PictureType::kB);
  const auto next = exact_field(cam, -0.02, 0.0);
  for (const auto& v : next.vectors()) {
    auto f = v;
    f.source = 1;
    b.add(f);
  }
  REQUIRE(b.size() == 600);
  mvnav::StepDebug dbg;
  const auto step = mvnav::estimate_step(b, lut, {}, &dbg);
  CHECK(step == mvnav::estimate_step(past, lut));
  CHECK(dbg.classification.votes_for(MotionClass::kBackward) == 0);
  for (std::size_t i = 300; i < 600; ++i) CHECK(dbg.classification.vectors[i].use == mvnav::VectorUse::kFutureRef);
  // Future references only: nothing usable.
  auto future_only = b;
  std::erase_if(future_only.mutable_vectors(), [](const mvnav::BlockVector& v) { return v.source < 0; });
  CHECK(mvnav::estimate_step(future_only, lut).status == StepStatus::kTooFewValid);
}

TEST_CASE("vodometry: debug records and the allocation-free estimator", "[core][vodometry]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  mvnav::VOdometryEstimator est(s);
  const std::vector<mvnav::MotionField> fields = {exact_field(cam, 0.02, 0.0), exact_field(cam, 0.0, deg_to_rad(2.0)),
                                                  exact_field(cam, -0.01, 0.0),
                                                  exact_field(cam, 0.0, deg_to_rad(-1.0))};
  for (int round = 0; round < 3; ++round)
    for (const auto& f : fields) {
      mvnav::StepDebug dbg;
      const auto a = est.estimate(f);
      const auto b = mvnav::estimate_step(f, lut, {}, &dbg);
      CHECK(a == b);
      // The records: one per vector, kept == valid_blocks, values only on kept vectors, and
      // the estimate is the mean over MB rows of the kept values' row means.
      const auto& c = dbg.classification;
      REQUIRE(c.vectors.size() == f.size());
      int kept = 0;
      std::vector<double> row_sum(15, 0.0);
      std::vector<int> row_n(15, 0);
      for (std::size_t i = 0; i < f.size(); ++i) {
        const auto& r = c.vectors[i];
        if (!r.kept) {
          CHECK(std::isnan(r.value));
          continue;
        }
        ++kept;
        REQUIRE_FALSE(std::isnan(r.value));
        row_sum[static_cast<std::size_t>(f.vectors()[i].dst_y / 16)] += r.value;
        ++row_n[static_cast<std::size_t>(f.vectors()[i].dst_y / 16)];
      }
      CHECK(kept == b.valid_blocks);
      CHECK(kept == c.kept);
      double total = 0.0;
      int rows = 0;
      for (std::size_t r = 0; r < 15; ++r)
        if (row_n[r] > 0) {
          total += row_sum[r] / row_n[r];
          ++rows;
        }
      CHECK(b.forward_m + b.yaw_rad == Approx(total / rows).epsilon(1e-12));
    }
  // Steady state: the estimator's buffers are not reallocated.
  const auto* data = est.last_classification().vectors.data();
  for (const auto& f : fields) (void)est.estimate(f);
  CHECK(est.last_classification().vectors.data() == data);
}

TEST_CASE("vodometry: the pipeline's parts compose to estimate_step", "[core][vodometry]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  const mvnav::VOdometryParams p{};
  const auto fw = exact_field(cam, 0.03, 0.0);
  auto c = mvnav::classify_motion(fw, lut.geometry(), p);
  CHECK(c.motion == MotionClass::kForward);
  CHECK(c.kept == 0);
  CHECK_FALSE(mvnav::estimate_rotation(fw, c, lut, p));  // not a turn
  CHECK(mvnav::reject_outliers(c, p) == 160);
  const auto t = mvnav::estimate_translation(fw, c, lut, p);
  REQUIRE(t);
  CHECK(*t == mvnav::estimate_step(fw, lut, p).forward_m);
  const auto turn = exact_field(cam, 0.0, deg_to_rad(1.5));
  mvnav::classify_motion(turn, lut.geometry(), p, c);  // reuses c
  CHECK(c.motion == MotionClass::kLeft);
  const int kept = mvnav::reject_outliers(c, p);
  CHECK(kept == count_kept(c));
  CHECK(kept > 100);
  CHECK_FALSE(mvnav::estimate_translation(turn, c, lut, p));
  const auto r = mvnav::estimate_rotation(turn, c, lut, p);
  REQUIRE(r);
  CHECK(*r == mvnav::estimate_step(turn, lut, p).yaw_rad);
}

// ---------------------------------------------------------------------------------------
// The accumulator

TEST_CASE("vodometry: VOdometry repeats the previous motion on an I-frame", "[core][vodometry]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  mvnav::VOdometry vo(s);
  CHECK(vo.last_step().motion == MotionClass::kStop);
  // An I-frame first: the previous motion is STOP.
  mvnav::MotionField intra(320, 240);
  intra.reset(0, 0.0, mvnav::PictureType::kI, 320, 240);
  CHECK(vo.update(intra).motion == MotionClass::kStop);
  CHECK(vo.distance_m() == 0.0);
  const auto& s1 = vo.update(exact_field(cam, 0.02, 0.0));
  REQUIRE(s1.motion == MotionClass::kForward);
  const double d1 = s1.forward_m;
  const auto& s2 = vo.update(intra);
  CHECK(s2.status == StepStatus::kIntraFrame);
  CHECK(s2.motion == MotionClass::kForward);
  CHECK(s2.forward_m == d1);
  CHECK(vo.distance_m() == Approx(2 * d1));
  CHECK(vo.pose().x_m == Approx(2 * d1));
  // A P-frame with too few vectors is STOP: a zero step; a following I-frame repeats STOP.
  auto sparse = exact_field(cam, 0.02, 0.0);
  sparse.mutable_vectors().resize(10);
  CHECK(vo.update(sparse).motion == MotionClass::kStop);
  CHECK(vo.update(intra).motion == MotionClass::kStop);
  CHECK(vo.distance_m() == Approx(2 * d1));
  // Turns repeat as well.
  const auto& t = vo.update(exact_field(cam, 0.0, deg_to_rad(2.0)));
  REQUIRE(t.motion == MotionClass::kLeft);
  const double y1 = t.yaw_rad;
  CHECK(vo.update(intra).yaw_rad == y1);
  CHECK(vo.turn_rad() == Approx(2 * y1));
  CHECK(vo.frames() == 7);
  vo.reset();
  CHECK(vo.frames() == 0);
  CHECK(vo.distance_m() == 0.0);
  CHECK(vo.pose() == mvnav::Pose2{});
  CHECK(vo.update(intra).motion == MotionClass::kStop);
}

TEST_CASE("vodometry: VOdometry integrates the pose of the rotation centre", "[core][vodometry]") {
  const mvnav::CameraSetup s{};
  mvnav::VOdometry vo(s);
  auto fw = [](double m) { return mvnav::OdometryStep{StepStatus::kOk, MotionClass::kForward, 100, m, 0.0}; };
  auto turn = [](double rad) { return mvnav::OdometryStep{StepStatus::kOk, MotionClass::kLeft, 100, 0.0, rad}; };
  for (int i = 0; i < 10; ++i) (void)vo.apply(fw(0.1));
  for (int i = 0; i < 9; ++i) (void)vo.apply(turn(deg_to_rad(10.0)));
  for (int i = 0; i < 5; ++i) (void)vo.apply(fw(0.1));
  CHECK(vo.pose().x_m == Approx(1.0).margin(1e-12));
  CHECK(vo.pose().y_m == Approx(0.5).margin(1e-12));
  CHECK(vo.pose().yaw_rad == Approx(std::numbers::pi / 2).margin(1e-12));
  CHECK(vo.distance_m() == Approx(1.5).margin(1e-12));
  CHECK(vo.turn_rad() == Approx(std::numbers::pi / 2).margin(1e-12));
  // Backward and right.
  for (int i = 0; i < 9; ++i) (void)vo.apply(turn(deg_to_rad(-10.0)));
  (void)vo.apply(fw(-0.5));
  CHECK(vo.pose().x_m == Approx(0.5).margin(1e-12));
  CHECK(vo.pose().y_m == Approx(0.5).margin(1e-12));
  CHECK(vo.pose().yaw_rad == Approx(0.0).margin(1e-12));
  CHECK(vo.distance_m() == Approx(1.0).margin(1e-12));
  // A full circle: the turn accumulates, the pose's yaw wraps.
  for (int i = 0; i < 36; ++i) (void)vo.apply(turn(deg_to_rad(10.0)));
  CHECK(vo.turn_rad() == Approx(2 * std::numbers::pi).margin(1e-9));
  CHECK(std::abs(vo.pose().yaw_rad) < 1e-9);
  // Non-ok steps apply as STOP whatever they carry.
  (void)vo.apply(mvnav::OdometryStep{StepStatus::kTooFewValid, MotionClass::kForward, 3, 0.5, 0.0});
  CHECK(vo.last_step().forward_m == 0.0);
  CHECK(vo.distance_m() == Approx(1.0).margin(1e-12));
}

TEST_CASE("vodometry: a forward run on exact fields", "[core][vodometry]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  mvnav::VOdometry vo(s);
  // 1 m at 10 cm/s and 10 fps with an I-frame every 30 frames (thesis), then a 90 deg turn at 7 deg/s.
  for (int i = 0; i < 100; ++i) {
    auto f = exact_field(cam, 0.01, 0.0, i % 30 == 29 ? mvnav::PictureType::kI : mvnav::PictureType::kP);
    if (f.type() == mvnav::PictureType::kI) f.mutable_vectors().clear();
    (void)vo.update(f);
  }
  CHECK(vo.distance_m() == Approx(1.0).epsilon(0.03));  // per-frame rounding does not average across equal frames
  CHECK(vo.pose().y_m == 0.0);
  for (int i = 0; i < 129; ++i) (void)vo.update(exact_field(cam, 0.0, deg_to_rad(0.7)));
  CHECK(mvnav::rad_to_deg(vo.turn_rad()) == Approx(90.3).epsilon(0.002));
}

// ---------------------------------------------------------------------------------------
// Parameters

TEST_CASE("vodometry: params validation names the field", "[core][vodometry]") {
  CHECK_NOTHROW(mvnav::VOdometryParams{}.validate());
  auto bad = [](mvnav::VOdometryParams p, const char* name) {
    CAPTURE(name);
    CHECK_THROWS_AS(p.validate(), mvnav::ConfigError);
    CHECK_THROWS_WITH(p.validate(), Catch::Contains(name));
  };
  bad({.fw_bias = 0.0}, "fw_bias");
  bad({.bw_bias = -1.0}, "bw_bias");
  bad({.turn_bias = std::nan("")}, "turn_bias");
  bad({.threshold_px = 0.0}, "threshold_px");
  bad({.min_valid_blocks = 0}, "min_valid_blocks");
  bad({.eval_top_fraction = 1.0}, "eval_top_fraction");
  bad({.eval_top_fraction = -0.1}, "eval_top_fraction");
  bad({.filter = static_cast<mvnav::RobustFilter>(7)}, "filter");
  bad({.row_weighting = static_cast<mvnav::RowWeighting>(9)}, "row_weighting");
  bad({.leaving_tolerance_px = -0.5}, "leaving_tolerance_px");
  mvnav::CameraSetup s{};
  CHECK_THROWS_WITH(mvnav::VOdometry(s, {.fw_bias = 0.0}), Catch::Contains("fw_bias"));
}

TEST_CASE("vodometry: a frame too small for the evaluated area is refused", "[core][vodometry]") {
  mvnav::CameraSetup small{};
  small.width_px = 64;
  small.height_px = 48;  // lower half: 2 MB rows x 4 = 8 macroblocks < 35
  const auto g = mvnav::derive_geometry(small);
  CHECK_THROWS_WITH(mvnav::VOdometryParams{}.validate_for(g), Catch::Contains("min_valid_blocks"));
  CHECK_THROWS_AS(mvnav::VOdometry(small), mvnav::ConfigError);
  CHECK_THROWS_AS(mvnav::VOdometryEstimator(small), mvnav::ConfigError);
  CHECK_NOTHROW(mvnav::VOdometryParams{.min_valid_blocks = 8}.validate_for(g));
  const auto thesis = mvnav::derive_geometry(mvnav::CameraSetup{});
  CHECK_NOTHROW(mvnav::VOdometryParams{}.validate_for(thesis));
  CHECK_THROWS_WITH(mvnav::VOdometryParams{.eval_top_fraction = 0.99}.validate_for(thesis),
                    Catch::Contains("eval_top_fraction") && Catch::Contains("no macroblock row"));
  // A camera whose horizon lies inside the frame: the area must start below it.
  mvnav::CameraSetup far{};
  far.axis_distance_m = 3.0;
  const auto gf = mvnav::derive_geometry(far);
  REQUIRE(gf.horizon_v_px > 56.0);
  CHECK_THROWS_WITH(mvnav::VOdometryParams{.eval_top_fraction = 0.2}.validate_for(gf), Catch::Contains("horizon"));
  CHECK_NOTHROW(mvnav::VOdometryParams{}.validate_for(gf));
}

TEST_CASE("vodometry: a field of another frame size is a configuration error", "[core][vodometry]") {
  const mvnav::CameraSetup s{};
  const mvnav::LookupTable lut(s);
  mvnav::CameraSetup other = s;
  other.width_px = 640;
  other.height_px = 480;
  const auto f = exact_field(mvnav::CameraModel(other), 0.02, 0.0);
  CHECK_THROWS_WITH(mvnav::estimate_step(f, lut), Catch::Contains("frame size"));
}

TEST_CASE("vodometry: calibrate_bias and names", "[core][vodometry]") {
  CHECK(mvnav::calibrate_bias(1.03, 1.0) == Approx(1.0 / 1.03));
  CHECK(mvnav::calibrate_bias(-0.5, -0.6) == Approx(1.2));
  CHECK_THROWS_WITH(mvnav::calibrate_bias(0.0, 1.0), Catch::Contains("measured"));
  CHECK_THROWS_WITH(mvnav::calibrate_bias(1.0, 0.0), Catch::Contains("truth"));
  CHECK_THROWS_WITH(mvnav::calibrate_bias(1.0, -1.0), Catch::Contains("sign"));
  CHECK_THROWS_AS(mvnav::calibrate_bias(std::nan(""), 1.0), mvnav::ConfigError);
  CHECK(std::string(mvnav::to_string(MotionClass::kLeft)) == "LEFT");
  CHECK(std::string(mvnav::to_string(MotionClass::kStop)) == "STOP");
  CHECK(std::string(mvnav::to_string(StepStatus::kIntraFrame)) == "intra frame");
}

// ---------------------------------------------------------------------------------------
// Cost (hidden from ctest: run with `mvnav_test_core "[bench]"`)

TEST_CASE("vodometry: estimate_step cost on a 300-vector field", "[.][bench]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  mvnav::VOdometryEstimator est(s);
  const auto fw = exact_field(cam, 0.02, 0.0);
  const auto turn = exact_field(cam, 0.0, deg_to_rad(0.7));
  REQUIRE(fw.size() == 300);
  REQUIRE(turn.size() == 300);
  constexpr int kIters = 20000;
  auto time_us = [&](auto&& fn) {
    double sink = 0.0;
    for (int i = 0; i < 200; ++i) sink += fn();  // warm up
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < kIters; ++i) sink += fn();
    const auto t1 = std::chrono::steady_clock::now();
    CHECK(std::isfinite(sink));
    return std::chrono::duration<double, std::micro>(t1 - t0).count() / kIters;
  };
  const double est_fw = time_us([&] { return est.estimate(fw).forward_m; });
  const double est_turn = time_us([&] { return est.estimate(turn).yaw_rad; });
  const double free_fw = time_us([&] { return mvnav::estimate_step(fw, lut).forward_m; });
  const double free_turn = time_us([&] { return mvnav::estimate_step(turn, lut).yaw_rad; });
  mvnav::VOdometryEstimator med(s, {.filter = mvnav::RobustFilter::kMedian});
  const double med_turn = time_us([&] { return med.estimate(turn).yaw_rad; });
  std::printf("estimate_step, 300 vectors (us/frame): estimator forward %.2f, turn %.2f, median turn %.2f; "
              "free function forward %.2f, turn %.2f\n",
              est_fw, est_turn, med_turn, free_fw, free_turn);
}

TEST_CASE("vodometry: the value gate drops vectors matched one texture period off", "[core][vodometry]") {
  // A brick floor lets the encoder match some blocks a brick length off along the rows:
  // same direction (the heading gate keeps them), five times too long.
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  for (const double dpsi : {deg_to_rad(0.7), deg_to_rad(-1.5)}) {
    mvnav::MotionField f = exact_field(cam, 0.0, dpsi);
    int changed = 0;
    for (std::size_t i = 0; i < f.size(); i += 5) {
      auto& v = f.mutable_vectors()[i];
      v.motion_x *= 5;
      v.motion_y *= 5;
      ++changed;
    }
    REQUIRE(changed > 20);
    const auto gated = mvnav::estimate_step(f, lut, {});
    const auto thesis = mvnav::estimate_step(f, lut, {.value_gate_sigma = 0.0});
    REQUIRE(gated.status == StepStatus::kOk);
    CHECK(std::abs(gated.yaw_rad - dpsi) < 0.01 * std::abs(dpsi));
    CHECK(std::abs(thesis.yaw_rad - dpsi) > 0.05 * std::abs(dpsi));  // without it the mean is pulled off
    CHECK(gated.valid_blocks < thesis.valid_blocks);
  }
  // The same for translation.
  mvnav::MotionField fw = exact_field(cam, 0.02, 0.0);
  for (std::size_t i = 0; i < fw.size(); i += 5) fw.mutable_vectors()[i].motion_y *= 4;
  const auto gated = mvnav::estimate_step(fw, lut, {});
  CHECK(gated.forward_m == Approx(0.02).epsilon(0.01));
  CHECK(std::abs(mvnav::estimate_step(fw, lut, {.value_gate_sigma = 0.0}).forward_m - 0.02) > 0.001);
}
