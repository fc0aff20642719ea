// mvnav::av::IntervalEncoder: frame selection, held pictures, and the re-measurement of a long
// step that failed, against the simulator's ground truth (a turn that starts at once from rest,
// the odometry bench's failing case: carpet, 7 deg/s at 10 fps).
#include "catch.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/image_io.hpp"
#include "mvnav/av/interval_encoder.hpp"
#include "mvnav/error.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/sim/procedural.hpp"
#include "mvnav/sim/simulator.hpp"

#include <cmath>
#include <memory>
#include <string>
#include <numbers>
#include <vector>

using namespace mvnav;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct TurnResult {
  double turn_rad = 0.0;
  double truth_rad = 0.0;
  std::int64_t remeasured = 0;
  std::vector<std::int64_t> indices;  ///< camera frame of every field used, in order
  int lost_steps = 0;                 ///< P fields used without an estimate while turning
};

/// One odometry-bench run (its floor, seed and start pose): a left turn of `angle_deg` at
/// 7 deg/s starting at once after 0.5 s at rest, measured with PlanarOdometry on an
/// automatic IntervalEncoder.
struct BenchRun {
  std::shared_ptr<const sim::Surface> floor;
  std::uint64_t seed;
  double x_m, y_m, yaw_deg, angle_deg;
};

/// Carpet L 90 deg run 0 (lost 15.6 %: the first steps of the turn were mostly intra blocks).
BenchRun carpet_run() {
  return {sim::make_procedural_surface(sim::SurfaceKind::kCarpet, 101), 8624587268849426002ULL, 1.84142, 2.96904,
          16.994, 90.0};
}
/// Brick L 180 deg run 0 (read -8 deg: the first step of the turn matched wrong bricks, and the
/// interval then grew on that wrong motion).
BenchRun brick_run() {
  const auto image = av::read_image_gray(std::string(MVNAV_SOURCE_DIR) + "/examples/data/brick.png");
  return {sim::make_image_surface(image, 0.002), 431562013641575080ULL, 2.65188, 2.98823, -104.136, 180.0};
}

TurnResult run_turn(const BenchRun& run, bool remeasure) {
  av::set_ffmpeg_log_quiet(true);
  sim::SimParams sp;
  sp.frame_rate_hz = 10.0;
  sp.seed = run.seed;  // the bench run's seed (sensor noise)
  sp.sensor.noise_sigma_levels = 1.5;
  auto surface = sim::make_moved_surface(run.floor, run.x_m, run.y_m, run.yaw_deg * kDeg);
  const double rate = 7.0 * kDeg;
  sim::Simulator simulator(sp, sim::Trajectory({{0.0, rate, run.angle_deg / 7.0}}, 0.5, 0.5), surface);
  av::IntervalEncoderOptions io;
  io.automatic = true;
  io.remeasure_failed_steps = remeasure;
  io.width_px = sp.scene.camera.width_px;
  io.height_px = sp.scene.camera.height_px;
  io.frame_rate_hz = sp.frame_rate_hz;
  av::IntervalEncoder enc(io);
  PlanarOdometry odo(sp.scene.camera);
  TurnResult out;
  GrayImage image;
  MotionField field;
  const std::int64_t n = simulator.frame_count();
  auto use = [&](const MotionField& f) {
    const PlanarStep st = odo.measure(f);
    const std::int64_t i = f.frame_index();
    if (i > 0 && f.type() == PictureType::kP && enc.failed(st) &&
        std::abs(simulator.truth(i).pose.yaw_rad - simulator.truth(i - 1).pose.yaw_rad) > 0.0)
      ++out.lost_steps;
    (void)odo.apply(st);
    out.indices.push_back(i);
    return st;
  };
  for (std::int64_t i = 0; i < n; ++i) {
    simulator.render(i, image);
    const double t = static_cast<double>(i) / sp.frame_rate_hz;
    if (!enc.due(i, i == n - 1)) {
      enc.hold(i, t, image);
      continue;
    }
    enc.encode(i, t, image, field);
    REQUIRE(field.frame_index() == i);
    const PlanarStep m = odo.measure(field);
    if (enc.should_remeasure(m, field)) {
      const auto& steps = enc.remeasure();
      REQUIRE_FALSE(steps.empty());
      REQUIRE(steps.back().field.frame_index() == i);
      PlanarStep last;
      for (const auto& s : steps) {
        REQUIRE(s.picture.width_px == io.width_px);
        last = use(s.field);
      }
      enc.feedback(last, steps.back().field);
    } else {
      enc.feedback(use(field), field);
    }
  }
  out.turn_rad = odo.turn_rad();
  out.truth_rad = simulator.truth(n - 1).pose.yaw_rad;
  out.remeasured = enc.remeasured_steps();
  return out;
}

}  // namespace

TEST_CASE("IntervalEncoder re-measures a long step that failed frame by frame", "[av][interval][sim]") {
  const bool brick = GENERATE(false, true);
  const BenchRun run = brick ? brick_run() : carpet_run();
  const TurnResult with = run_turn(run, true);
  const TurnResult without = run_turn(run, false);
  CAPTURE(brick, with.turn_rad / kDeg, without.turn_rad / kDeg, with.truth_rad / kDeg, with.remeasured);
  REQUIRE(with.truth_rad == Approx(run.angle_deg * kDeg));
  // The case exercises the feature: without it a step of the turn start has no estimate.
  CHECK(without.remeasured == 0);
  CHECK(without.lost_steps >= 1);
  // (Brick without: more than 2 % off with the SAD encoder of stop 4, 177.2 deg with the
  // SATD + diamond 4 default: fewer wrong matches, but still three times the 0.5 % target.)
  CHECK(std::abs(without.turn_rad - without.truth_rad) > 0.01 * without.truth_rad);
  // With it: re-measured, no step of the turn lost, the turn within 0.5 %.
  CHECK(with.remeasured >= 1);
  CHECK(with.lost_steps == 0);
  CHECK(std::abs(with.turn_rad - with.truth_rad) < 0.005 * with.truth_rad);
  // Every field used is a later camera frame than the one before (re-measured steps included).
  for (std::size_t k = 1; k < with.indices.size(); ++k) REQUIRE(with.indices[k] > with.indices[k - 1]);
  CHECK(with.indices.front() == 0);
}

TEST_CASE("IntervalEncoder with a fixed interval encodes every k-th frame and the last", "[av][interval]") {
  av::set_ffmpeg_log_quiet(true);
  av::IntervalEncoderOptions io;
  io.fixed_interval = 3;
  io.width_px = 64;
  io.height_px = 48;
  io.frame_rate_hz = 10.0;
  av::IntervalEncoder enc(io);
  GrayImage img(64, 48, 128);
  MotionField f;
  std::vector<std::int64_t> encoded;
  for (std::int64_t i = 0; i < 8; ++i) {
    for (int x = 0; x < 64; ++x) img.at(x, static_cast<int>(i) % 48) = static_cast<std::uint8_t>(x * 4);
    if (!enc.due(i, i == 7)) {
      enc.hold(i, 0.1 * static_cast<double>(i), img);
      continue;
    }
    enc.encode(i, 0.1 * static_cast<double>(i), img, f);
    CHECK(f.frame_index() == i);
    CHECK(f.time_s() == Approx(0.1 * static_cast<double>(i)));
    // Not automatic: nothing is held, nothing re-measured, even for a step without estimate.
    const PlanarStep none;  // model_motion_px NaN
    CHECK(enc.failed(none));
    CHECK_FALSE(enc.should_remeasure(none, f));
    enc.feedback(none, f);
    PlanarStep good;  // an estimate whose vectors fit one rigid motion
    good.model_motion_px = 5.0;
    good.sigma_px = 0.3;
    CHECK_FALSE(enc.failed(good));
    PlanarStep poor = good;  // vectors that do not (sigma above max_sigma_px 3)
    poor.sigma_px = 3.5;
    CHECK(enc.failed(poor));
    CHECK(enc.interval() == 3);
    encoded.push_back(i);
  }
  CHECK(encoded == std::vector<std::int64_t>{0, 3, 6, 7});
  CHECK(enc.frames_encoded() == 4);
  CHECK(enc.mean_interval() == Approx(7.0 / 3.0));
  CHECK(enc.remeasured_steps() == 0);
  av::IntervalEncoderOptions bad;
  bad.fixed_interval = 0;
  CHECK_THROWS_AS(av::IntervalEncoder(bad), ConfigError);
}
