// bench_odometry: the thesis' odometry experiment (Chapter VII, Tables 7.1-7.4), re-run in
// simulation, with the planar estimator side by side (issue 6, part 4).
//
//   build/tests/bench/mvnav_bench_odometry [--runs N] [--surfaces brick,carpet,tile,corridor]
//       [--quick] [--threads T] [--methods thesis,planar] [--speeds LIST]
//       [--kinds translation,rotation,arcs,slow] [--calibrate-on SURFACE] [--seed S]
//       [--out-csv FILE] [--svg-dir DIR] [--layout surface|thesis|both]
//       [--brick-texel-mm X] [--noise X] [--glare X]
//
// Experiment (as in the thesis, speeds extended to 50 cm/s):
//  - translations forward and backward of 100 cm at 5, 10, ..., 50 cm/s (--speeds);
//  - rotations left and right of 90, 180, 270, 360 deg at 7 deg/s;
//  - N runs of each (default 10), every run with its own seed (sensor noise) and a random
//    start position and heading on the floor; standing still 0.5 s before and after;
//  - the thesis camera (camera.hpp defaults), 320x240 at 10 fps, mpeg4 (quarter-pel),
//    every frame encoded and its motion field fed to two VOdometry instances, mean filter
//    and median filter, and to one PlanarOdometry (library defaults; it takes no biases);
//  - error % = (measured - true) / true * 100 of the end result (true = the simulator's
//    exact distance or turn of the rotation centre; left turns positive, right negative,
//    so a positive error always means "too long / too much"). Measured: VOdometry /
//    PlanarOdometry distance_m() for translations, turn_rad() for rotations.
// Beyond the thesis (ALGORITHMS.md §7):
//  - arcs (v and w together): arc-left / arc-right at every speed, radius 1 m (w = v / 1 m),
//    100 cm of path (57.3 deg of turn). Error = end-point error as % of the path length
//    (mvnav::end_point_error on the pose sequences: VOdometry::pose() / PlanarOdometry::pose()
//    against the simulator truth relative to the start pose). Always >= 0: MAE and max only.
//    The thesis method cannot do arcs (one motion per frame); its numbers show that.
//  - any speed: "slow" runs, 1 cm/s forward and backward over 30 cm at 30 fps. The encoder
//    gets only every k-th camera frame, k chosen by mvnav::ReferenceIntervalController
//    (library defaults) from the planar step's median |motion| (an I-frame counts as
//    unknown); the last camera frame is always encoded so the run's end is measured. The
//    same runs with the interval fixed at 1 ("interval 1" rows) show what the controller
//    gains. Only encoded frames are rendered.
// Surfaces (mirroring Fig 7.1), each with mild sensor noise (1.5 grey levels):
//  - brick    ("lab"):      examples/data/brick.png tiled at 2 mm per texel (1.02 m period);
//  - carpet:                procedural carpet (well textured);
//  - tile:                  procedural 30 cm tiles, little texture, plus a camera-fixed glare
//                           spot (centre u 230, v 140 px, sigma 22 px, peak 40 grey levels)
//                           reaching into the evaluated (lower) half of the image;
//  - corridor (or glossy):  procedural glossy, low-contrast floor.
// Calibration (as the thesis did, thesis method only): the calibration surface (default
// brick) is run with biases 1.0; fw_bias = mean(true/measured) over its forward runs (the
// speed list, not the slow runs), bw_bias over its backward runs, turn_bias over all its
// rotations, all with the mean filter (the thesis calibrated on the mean filter); those
// biases are then applied to every surface and both filters. Both the uncalibrated and the
// calibrated numbers are printed. The planar method is uncalibrated only.
//
// Every surface's runs reuse one floor (one seed per surface), like the thesis' four real
// floors; runs differ in start offset and sensor noise. Calibrated results of the
// calibration surface come from replaying its recorded per-frame steps with the biases
// (exact: the biases only scale the filtered step, see vodometry.hpp); for the other
// surfaces a calibrated VOdometry runs live on the same fields and the replay is checked
// against it.
//
// Output (thesis method): per surface, filter and calibration a table in the layout of
// Tables 7.1/7.2 (speed rows; FW/BW std %, MAE % and the signed mean %) and of Tables
// 7.3/7.4 (angle rows; LEFT/RIGHT likewise), then Tables 7.1-7.4 in the thesis' own layout
// ("std (MAE)" per speed/angle and surface, mean and median filter, calibrated and
// uncalibrated), then how often a moving frame was classified STOP or as the wrong motion.
// Then, per surface, the summary of issue 6's "done when": one row per cell (FW/BW per
// speed, L/R per angle, arcs per speed, slow), columns planar MAE % (uncalibrated), thesis
// mean filter MAE % uncalibrated and calibrated (each with its max |error|), and per method
// the worst cell and the mean of the cells; last the same over all surfaces, with the
// done-when figures (translation MAE, rotation MAE, worst arc, slow cells).
//
// Cost: ~8 ms of CPU per rendered frame (rendering ~6 ms, mpeg4 encode + decode, 5
// estimators). Frames per run set (one run of every cell on one surface, default lists):
// FW+BW 1392, L+R 2656, arcs 1392, slow interval 1: 1862, slow adaptive ~40: ~7340. The full
// run (4 surfaces x 10 runs: 2080 runs, ~294k rendered frames) is ~2300-2400 CPU-seconds:
// about 20 minutes on two idle cores (the 5-25 cm/s thesis-only bench was 147k frames).
// Measured on a 2-core machine shared with two other builds (load 3-7):
//   --quick (4 surfaces x 2 runs, 10/25/50 cm/s, 90/180 deg; 160 runs, 27.9k frames):
//       239 s wall, 222 CPU-s (7.9 ms/frame);
//   --surfaces carpet --runs 2 (brick is also run, as the calibration surface; 208 runs,
//       29.3k frames): 210 s wall, 231 CPU-s (7.9 ms/frame).
#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/image_io.hpp"
#include "mvnav/av/mv_encoder.hpp"
#include "mvnav/camera.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/pose2.hpp"
#include "mvnav/av/interval_encoder.hpp"
#include "mvnav/reference_interval.hpp"
#include "mvnav/sim/procedural.hpp"
#include "mvnav/sim/simulator.hpp"
#include "mvnav/sim/surface.hpp"
#include "mvnav/sim/trajectory.hpp"
#include "mvnav/trajectory_metrics.hpp"
#include "mvnav/vodometry.hpp"

#include "bench_charts.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>
#include <optional>
#include <random>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <tuple>
#include <vector>

#ifndef MVNAV_SOURCE_DIR
#define MVNAV_SOURCE_DIR "."
#endif

namespace {

using Clock = std::chrono::steady_clock;

constexpr double kFrameRateHz = 10.0;
constexpr double kStillS = 0.5;
constexpr double kDistanceM = 1.0;
constexpr double kTurnRateRadS = 7.0 * std::numbers::pi / 180.0;
constexpr double kArcRadiusM = 1.0;       ///< arcs: w = v / radius
constexpr double kSlowSpeedMS = 0.01;     ///< slow runs: 1 cm/s ...
constexpr double kSlowFrameRateHz = 30.0; ///< ... at 30 fps ...
constexpr double kSlowDistanceM = 0.30;   ///< ... over 30 cm
constexpr int kSlowLevel = 1;             ///< the slow runs' level (cm/s) in tables and CSV

/// How the floors look (command-line knobs; the defaults are the experiment's).
struct LookOptions {
  double brick_texel_m = 0.002;   ///< brick.png texel size, m
  double noise_levels = 1.5;      ///< sensor noise on every surface, grey levels
  double glare_levels = 40.0;     ///< peak of the tile floor's glare spot, grey levels (0 = none)
};

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// ---------------------------------------------------------------------------------------
struct SurfaceSpec {
  std::string name;   ///< as on the command line
  std::string label;  ///< thesis name
  std::shared_ptr<const mvnav::sim::Surface> surface;
  mvnav::sim::SensorParams sensor;
};

/// The canonical surface name for a command-line name (aliases: lab, tiles, glossy).
std::string canonical_surface(const std::string& name) {
  if (name == "lab") return "brick";
  if (name == "tiles") return "tile";
  if (name == "glossy") return "corridor";
  return name;
}

SurfaceSpec make_surface(const std::string& cli_name, const LookOptions& look) {
  using namespace mvnav::sim;
  const std::string name = canonical_surface(cli_name);
  SurfaceSpec spec;
  spec.name = name;
  spec.sensor.noise_sigma_levels = look.noise_levels;
  if (name == "brick") {
    spec.label = "Lab (brick)";
    const auto image = mvnav::av::read_image_gray(std::string(MVNAV_SOURCE_DIR) + "/examples/data/brick.png");
    spec.surface = make_image_surface(image, look.brick_texel_m);
  } else if (name == "carpet") {
    spec.label = "Carpet";
    spec.surface = make_procedural_surface(SurfaceKind::kCarpet, 101);
  } else if (name == "tile") {
    spec.label = look.glare_levels > 0.0 ? "Tile (glare)" : "Tile";
    spec.surface = make_procedural_surface(SurfaceKind::kTiles, 102);
    GlareSpot glare;  // a lamp's reflection that moves with the camera, in the evaluated half
    glare.u_px = 230.0;
    glare.v_px = 140.0;
    glare.radius_px = 22.0;
    glare.strength_levels = look.glare_levels;
    if (look.glare_levels > 0.0) spec.sensor.glare = glare;
  } else if (name == "corridor") {
    spec.label = "Corridor (glossy)";
    spec.surface = make_procedural_surface(SurfaceKind::kGlossy, 103);
  } else {
    throw std::invalid_argument(fmt::format("unknown surface '{}' (brick, carpet, tile, corridor)", cli_name));
  }
  return spec;
}

// ---------------------------------------------------------------------------------------
enum class Kind : std::uint8_t {
  kForward, kBackward, kLeft, kRight,  // the thesis' experiment
  kArcLeft, kArcRight,                 // v and w together, radius 1 m
  kSlowForward, kSlowBackward,         // 1 cm/s at 30 fps over 30 cm
};
constexpr std::array<Kind, 8> kKinds = {Kind::kForward,  Kind::kBackward, Kind::kLeft,        Kind::kRight,
                                        Kind::kArcLeft,  Kind::kArcRight, Kind::kSlowForward, Kind::kSlowBackward};
const char* kind_name(Kind k) {
  switch (k) {
    case Kind::kForward: return "forward";
    case Kind::kBackward: return "backward";
    case Kind::kLeft: return "left";
    case Kind::kRight: return "right";
    case Kind::kArcLeft: return "arc-left";
    case Kind::kArcRight: return "arc-right";
    case Kind::kSlowForward: return "slow-forward";
    case Kind::kSlowBackward: return "slow-backward";
  }
  return "?";
}
bool is_slow(Kind k) { return k == Kind::kSlowForward || k == Kind::kSlowBackward; }
bool is_arc(Kind k) { return k == Kind::kArcLeft || k == Kind::kArcRight; }
/// One of the thesis' four motions (its tables, classification counts and figures).
bool is_thesis_kind(Kind k) { return !is_slow(k) && !is_arc(k); }
/// Measured by the distance (straight forward or backward).
bool is_translation(Kind k) {
  return k == Kind::kForward || k == Kind::kBackward || is_slow(k);
}
double frame_rate_of(Kind k) { return is_slow(k) ? kSlowFrameRateHz : kFrameRateHz; }

constexpr std::array<const char*, 2> kFilterNames = {"mean", "median"};

/// Which estimators are reported (--methods).
struct Methods {
  bool thesis = true;
  bool planar = true;
};

struct Job {
  std::size_t surface = 0;  ///< index into the surface list
  Kind kind = Kind::kForward;
  int level = 0;            ///< speed cm/s or angle deg
  int run = 0;
  std::uint64_t seed = 0;
  bool live_calibrated = false;  ///< also run calibrated VOdometry instances (phase 2)
  bool interval1 = false;        ///< slow runs: reference interval fixed at 1 (no controller)
};

std::string job_kind_name(const Job& j) {
  return j.interval1 ? fmt::format("{}-interval1", kind_name(j.kind)) : kind_name(j.kind);
}

/// Per filter result of one run.
struct FilterResult {
  double measured_uncal = 0.0;
  double measured_cal_live = std::nan("");  ///< NaN unless live_calibrated
  std::vector<mvnav::OdometryStep> steps;   ///< uncalibrated steps as applied (for the replay)
  std::vector<mvnav::Pose2> poses;          ///< arcs: uncalibrated pose after every encoded frame
  int stop_moving_frames = 0;               ///< STOP while the robot moved
  int wrong_class_frames = 0;               ///< classified as another motion
};

struct PlanarResult {
  double measured = std::nan("");    ///< distance_m() or turn_rad()
  std::vector<mvnav::Pose2> poses;   ///< arcs: pose after every encoded frame
  int stop_moving_frames = 0;        ///< STOP (dominant motion) while the robot moved
  int wrong_class_frames = 0;        ///< dominant motion other than the true one (arcs: always)
  int not_ok_frames = 0;             ///< status other than kOk (after frame 0)
  int moving_frames = 0;             ///< steps over which the truth moved
};

struct RunResult {
  bool done = false;
  std::string error;
  double truth = 0.0;  ///< m (translation, signed) or rad (rotation, signed); arcs: path length, m
  mvnav::Pose2 start{};  ///< where on the floor the run started (floor frame)
  std::int64_t frames = 0;         ///< camera frames of the run
  std::int64_t encoded = 0;        ///< frames rendered and encoded
  std::int64_t moving_frames = 0;  ///< encoded frames over which the truth moved
  int max_interval = 1;            ///< longest reference interval used, camera frames
  int remeasured = 0;              ///< adaptive steps without an estimate re-measured frame by frame
  std::vector<mvnav::Pose2> ref;   ///< arcs: truth relative to the start, per encoded frame
  std::vector<mvnav::Pose2> planar_ref;  ///< arcs: the same at the planar method's frames
  std::array<FilterResult, 2> filters;
  PlanarResult planar;
  /// Mean reference interval, camera frames per encoded step.
  [[nodiscard]] double mean_interval() const {
    return encoded > 1 ? static_cast<double>(frames - 1) / static_cast<double>(encoded - 1) : 1.0;
  }
};

struct Biases {
  double fw = 1.0, bw = 1.0, turn = 1.0;
};

/// --row-weighting (set once by main before any run).
mvnav::RowWeighting g_row_weighting = mvnav::VOdometryParams{}.row_weighting;
/// --leaving-tolerance-px (set once by main before any run).
double g_leaving_tolerance_px = mvnav::VOdometryParams{}.leaving_tolerance_px;

mvnav::VOdometryParams make_params(mvnav::RobustFilter filter, const Biases& b) {
  mvnav::VOdometryParams p;
  p.filter = filter;
  p.row_weighting = g_row_weighting;
  p.leaving_tolerance_px = g_leaving_tolerance_px;
  p.fw_bias = b.fw;
  p.bw_bias = b.bw;
  p.turn_bias = b.turn;
  return p;
}
constexpr std::array<mvnav::RobustFilter, 2> kFilters = {mvnav::RobustFilter::kMean, mvnav::RobustFilter::kMedian};

/// The motion the truth performed between frames f-1 and f.
mvnav::MotionClass true_motion(const mvnav::Pose2& a, const mvnav::Pose2& b) {
  const double dyaw = b.yaw_rad - a.yaw_rad;
  if (std::abs(dyaw) > 1e-9) return dyaw > 0 ? mvnav::MotionClass::kLeft : mvnav::MotionClass::kRight;
  const double fwd = std::cos(a.yaw_rad) * (b.x_m - a.x_m) + std::sin(a.yaw_rad) * (b.y_m - a.y_m);
  if (std::abs(fwd) > 1e-9) return fwd > 0 ? mvnav::MotionClass::kForward : mvnav::MotionClass::kBackward;
  return mvnav::MotionClass::kStop;
}

double measured_of(Kind kind, const mvnav::VOdometry& odo) {
  return is_translation(kind) ? odo.distance_m() : odo.turn_rad();
}

/// --accel-mm-s2: translation acceleration and braking of the runs, m/s^2 (0 = instant).
double g_accel_m_s2 = 0.3;
/// --planar-interval: "auto" (the planar method picks its reference interval with
/// ReferenceIntervalController, on its own encoder) or fixed 1 (the thesis' fields).
bool g_planar_adaptive = true;
/// --codec-options: extra AVOptions of every mpeg4 encoder of the runs (EncoderOptions::codec_options).
std::string g_codec_options;
/// --trace-planar: every planar step on stderr (frame, status, fit, yaw and its truth).
bool g_trace_planar = false;

/// The run's path at constant speed (before the ramps of segments_of()).
mvnav::sim::Segment segment_of(const Job& job) {
  switch (job.kind) {
    case Kind::kForward:
    case Kind::kBackward: {
      const double v = job.level / 100.0;
      return {job.kind == Kind::kForward ? v : -v, 0.0, kDistanceM / v};
    }
    case Kind::kLeft:
    case Kind::kRight: {
      const double angle = job.level * std::numbers::pi / 180.0;
      return {0.0, job.kind == Kind::kLeft ? kTurnRateRadS : -kTurnRateRadS, angle / kTurnRateRadS};
    }
    case Kind::kArcLeft:
    case Kind::kArcRight: {
      const double v = job.level / 100.0;
      const double w = v / kArcRadiusM;
      return {v, job.kind == Kind::kArcLeft ? w : -w, kDistanceM / v};
    }
    case Kind::kSlowForward:
    case Kind::kSlowBackward:
      return {job.kind == Kind::kSlowForward ? kSlowSpeedMS : -kSlowSpeedMS, 0.0, kSlowDistanceM / kSlowSpeedMS};
  }
  return {};
}

/// The run's segments: segment_of() with the speed ramped up from rest and down to rest at
/// g_accel_m_s2 (a Pioneer 2AT's default TransAccel is 300 mm/s^2) in 50 ms steps, the radius
/// of an arc and the total distance kept. Rotations in place start at once (7 deg/s).
std::vector<mvnav::sim::Segment> segments_of(const Job& job) {
  const mvnav::sim::Segment c = segment_of(job);
  const double v = std::abs(c.v_m_s);
  if (g_accel_m_s2 <= 0.0 || v == 0.0) return {c};
  const double dist = v * c.duration_s;
  constexpr double kStepS = 0.05;
  std::vector<mvnav::sim::Segment> up;
  double d_up = 0.0;
  for (int k = 0;; ++k) {
    const double vk = g_accel_m_s2 * (k + 0.5) * kStepS;
    if (vk >= v || 2.0 * (d_up + vk * kStepS) > dist) break;
    up.push_back({std::copysign(vk, c.v_m_s), c.w_rad_s * vk / v, kStepS});
    d_up += vk * kStepS;
  }
  std::vector<mvnav::sim::Segment> out = up;
  out.push_back({c.v_m_s, c.w_rad_s, (dist - 2.0 * d_up) / v});
  out.insert(out.end(), up.rbegin(), up.rend());
  return out;
}

RunResult run_one(const Job& job, const SurfaceSpec& surf, const Biases& cal, const Methods& methods) {
  using namespace mvnav;
  RunResult result;
  std::mt19937_64 rng(job.seed);
  std::uniform_real_distribution<double> pos(0.0, 4.0), ang(-std::numbers::pi, std::numbers::pi);
  const double x0 = pos(rng), y0 = pos(rng), yaw0 = ang(rng);
  auto surface = mvnav::sim::make_moved_surface(surf.surface, x0, y0, yaw0);
  result.start = mvnav::Pose2{x0, y0, yaw0};

  const double fps = frame_rate_of(job.kind);
  sim::SimParams sp;
  sp.sensor = surf.sensor;
  sp.frame_rate_hz = fps;
  sp.seed = job.seed;
  sim::Simulator simulator(sp, sim::Trajectory(segments_of(job), kStillS, kStillS), surface);

  av::EncoderOptions eo;
  eo.codec = "mpeg4";
  eo.width_px = sp.scene.camera.width_px;
  eo.height_px = sp.scene.camera.height_px;
  eo.frame_rate_hz = fps;
  eo.codec_options = g_codec_options;
  av::MvEncoder encoder(eo);

  const CameraSetup& setup = sp.scene.camera;
  std::vector<VOdometry> uncal, live;
  if (methods.thesis) {
    for (const auto f : kFilters) uncal.emplace_back(setup, make_params(f, Biases{}));
    if (job.live_calibrated)
      for (const auto f : kFilters) live.emplace_back(setup, make_params(f, cal));
  }
  // The planar estimator drives the reference interval of the slow runs (both methods then
  // see those fields); elsewhere, with --planar-interval auto, it picks its own interval on a
  // second encoder while the thesis method gets every frame. Both adaptive encoders are
  // mvnav::av::IntervalEncoder, as in mvnav-odom --reference-interval auto: they re-measure a
  // long step without an estimate frame by frame.
  const bool adaptive = is_slow(job.kind) && !job.interval1;
  const bool own_planar = methods.planar && g_planar_adaptive && !is_slow(job.kind);
  std::optional<PlanarOdometry> planar;
  if (methods.planar || adaptive) planar.emplace(setup);
  av::IntervalEncoderOptions io;
  io.automatic = true;
  io.width_px = eo.width_px;
  io.height_px = eo.height_px;
  io.frame_rate_hz = fps;
  io.codec_options = g_codec_options;
  std::optional<av::IntervalEncoder> planar_encoder, adaptive_encoder;
  if (own_planar) planar_encoder.emplace(io);
  if (adaptive) adaptive_encoder.emplace(io);
  const bool arc = is_arc(job.kind);

  const std::int64_t n = simulator.frame_count();
  GrayImage image;
  const Pose2 start = simulator.truth(0).pose;
  Pose2 prev = start, prev_planar = start;
  std::int64_t last_encoded = 0, last_planar = 0;
  // One planar step (measured by planar->measure()): applied, arc poses, diagnostics.
  auto apply_planar = [&](const PlanarStep& measured, std::int64_t frame, const Pose2& now) {
    const PlanarStep& ps = planar->apply(measured);
    if (g_trace_planar)
      fmt::print(stderr, "planar f {} st {} used {} inl {} sig {:.3f} mm {:.2f} med {:.2f} yaw {:.3f} true {:.3f} fwd {:.2f}\n", frame,
                 to_string(ps.status), ps.used, ps.inliers, ps.sigma_px, ps.model_motion_px, ps.median_motion_px,
                 ps.yaw_rad * 57.29578, (now.yaw_rad - prev_planar.yaw_rad) * 57.29578, ps.forward_m * 1000);
    if (arc) {
      result.planar.poses.push_back(planar->pose());
      result.planar_ref.push_back(compose(start.inverse(), now));
    }
    const MotionClass truth_motion = frame == 0 ? MotionClass::kStop : true_motion(prev_planar, now);
    prev_planar = now;
    if (frame != 0 && ps.status != PlanarStatus::kOk) ++result.planar.not_ok_frames;
    if (truth_motion != MotionClass::kStop) {
      ++result.planar.moving_frames;
      if (ps.dominant == MotionClass::kStop)
        ++result.planar.stop_moving_frames;
      else if (ps.dominant != truth_motion)
        ++result.planar.wrong_class_frames;
    }
  };
  // One field of the main stream: the thesis method and (unless planar has its own encoder)
  // the planar step `measured` from it.
  auto main_step = [&](const MotionField& field, std::int64_t frame, const Pose2& now, const PlanarStep* measured) {
    if (frame != 0) result.max_interval = std::max(result.max_interval, static_cast<int>(frame - last_encoded));
    last_encoded = frame;
    if (!own_planar) ++result.encoded;
    const MotionClass truth_motion = frame == 0 ? MotionClass::kStop : true_motion(prev, now);
    prev = now;
    if (truth_motion != MotionClass::kStop) ++result.moving_frames;
    if (arc) result.ref.push_back(compose(start.inverse(), now));
    for (std::size_t i = 0; i < uncal.size(); ++i) {
      const OdometryStep& step = uncal[i].update(field);
      FilterResult& fr = result.filters[i];
      fr.steps.push_back(step);
      if (arc) fr.poses.push_back(uncal[i].pose());
      if (truth_motion != MotionClass::kStop) {
        if (step.motion == MotionClass::kStop)
          ++fr.stop_moving_frames;
        else if (step.motion != truth_motion)
          ++fr.wrong_class_frames;
      }
      if (!live.empty()) (void)live[i].update(field);
    }
    if (measured) apply_planar(*measured, frame, now);
  };
  // A step of an adaptive encoder: measured, re-measured frame by frame when it failed (no
  // estimate or a poor fit), then used (`use(field, frame, now, measured step)`) and fed back.
  auto adaptive_step = [&](av::IntervalEncoder& enc, const MotionField& field, std::int64_t frame, const Pose2& now,
                           auto&& use) {
    PlanarStep ps = planar->measure(field);
    if (enc.should_remeasure(ps, field)) {
      if (g_trace_planar)
        fmt::print(stderr, "planar f {} re-measured: st {} used {} sig {:.3f} mm {:.2f} med {:.2f} yaw {:.3f} fwd {:.2f}\n",
                   frame, to_string(ps.status), ps.used, ps.sigma_px, ps.model_motion_px, ps.median_motion_px,
                   ps.yaw_rad * 57.29578, ps.forward_m * 1000);
      const auto& steps = enc.remeasure();
      for (const auto& st : steps) {
        ps = planar->measure(st.field);
        const std::int64_t f = st.field.frame_index();
        use(st.field, f, simulator.truth(f).pose, ps);
      }
      if (!steps.empty()) enc.feedback(ps, steps.back().field);
      ++result.remeasured;
      return;
    }
    use(field, frame, now, ps);
    enc.feedback(ps, field);
  };
  MotionField planar_field, adaptive_field;
  for (std::int64_t frame = 0; frame < n; ++frame) {
    const double time_s = static_cast<double>(frame) / fps;
    const bool planar_due = own_planar && planar_encoder->due(frame, frame == n - 1);
    const bool main_due = adaptive ? adaptive_encoder->due(frame, frame == n - 1) : !own_planar || methods.thesis;
    // An adaptive encoder keeps its skipped pictures (for a re-measurement), so every frame is
    // rendered when one runs.
    if (!main_due && !planar_due && !own_planar && !adaptive) continue;
    simulator.render(frame, image);
    const Pose2 now = simulator.truth(frame).pose;
    // This frame on an adaptive encoder: held when not due, else encoded and its step(s) used.
    auto drive = [&](av::IntervalEncoder& enc, bool due, MotionField& f, auto&& use) {
      if (!due) {
        enc.hold(frame, time_s, image);
        return;
      }
      enc.encode(frame, time_s, image, f);
      adaptive_step(enc, f, frame, now, use);
    };
    if (own_planar)
      drive(*planar_encoder, planar_due, planar_field,
            [&](const MotionField&, std::int64_t f, const Pose2& pose, const PlanarStep& ps) {
              if (f != 0) result.max_interval = std::max(result.max_interval, static_cast<int>(f - last_planar));
              last_planar = f;
              ++result.encoded;
              apply_planar(ps, f, pose);
            });
    if (adaptive) {
      drive(*adaptive_encoder, main_due, adaptive_field,
            [&](const MotionField& f, std::int64_t i, const Pose2& pose, const PlanarStep& ps) {
              main_step(f, i, pose, &ps);
            });
      continue;
    }
    if (!main_due) continue;
    const MotionField& field = encoder.encode(image.view());
    if (planar && !own_planar) {
      const PlanarStep ps = planar->measure(field);
      main_step(field, frame, now, &ps);
    } else {
      main_step(field, frame, now, nullptr);
    }
  }
  encoder.finish();
  const Pose2 end = simulator.truth(n - 1).pose;
  result.truth = arc ? path_length_m(result.ref.empty() ? result.planar_ref : result.ref)
                     : is_translation(job.kind) ? end.x_m : end.yaw_rad;
  result.frames = n;
  for (std::size_t i = 0; i < uncal.size(); ++i) {
    result.filters[i].measured_uncal = measured_of(job.kind, uncal[i]);
    if (!live.empty()) result.filters[i].measured_cal_live = measured_of(job.kind, live[i]);
  }
  if (planar) result.planar.measured = is_translation(job.kind) ? planar->distance_m() : planar->turn_rad();
  result.done = true;
  return result;
}

/// A VOdometry's result replayed from recorded steps.
struct Replayed {
  double measured = 0.0;
  std::vector<mvnav::Pose2> poses;  ///< arcs only: the pose after every step
};

/// Calibrated result from the uncalibrated steps: the biases only scale the filtered
/// per-frame value (vodometry.hpp), so this equals a calibrated VOdometry on the same fields.
Replayed replay(Kind kind, const std::vector<mvnav::OdometryStep>& steps, mvnav::RobustFilter filter,
                const Biases& b) {
  using mvnav::MotionClass;
  mvnav::VOdometry odo(mvnav::CameraSetup{}, make_params(filter, b));
  Replayed out;
  for (mvnav::OdometryStep s : steps) {
    if (s.motion == MotionClass::kForward) s.forward_m *= b.fw;
    if (s.motion == MotionClass::kBackward) s.forward_m *= b.bw;
    if (s.motion == MotionClass::kLeft || s.motion == MotionClass::kRight) s.yaw_rad *= b.turn;
    (void)odo.apply(s);
    if (is_arc(kind)) out.poses.push_back(odo.pose());
  }
  out.measured = measured_of(kind, odo);
  return out;
}

// ---------------------------------------------------------------------------------------
struct Options {
  int runs = 10;
  std::vector<std::string> surfaces = {"brick", "carpet", "tile", "corridor"};
  bool quick = false;
  int threads = 2;
  Methods methods;
  std::vector<int> speeds;  ///< --speeds (empty: the default list)
  /// --kinds: which groups of cells run (translation = forward/backward, rotation = left/right).
  bool translation = true, rotation = true, arcs = true, slow = true;
  std::string calibrate_on = "brick";
  std::string out_csv;
  std::string svg_dir;  ///< --svg-dir: SVG figures of the tables (bench_charts.hpp)
  std::uint64_t seed = 1;
  std::string layout = "both";
  LookOptions look;
};

std::vector<std::string> split_commas(std::string_view s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= s.size()) {
    const std::size_t comma = s.find(',', start);
    const std::size_t end = comma == std::string_view::npos ? s.size() : comma;
    if (end > start) out.emplace_back(s.substr(start, end - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

void print_usage(const char* argv0) {
  fmt::print(
      "usage: {} [--runs N] [--surfaces brick,carpet,tile,corridor] [--quick] [--threads T]\n"
      "          [--methods thesis,planar] [--speeds LIST] [--kinds LIST] [--calibrate-on SURFACE] [--seed S]\n"
      "          [--out-csv FILE] [--svg-dir DIR] [--layout surface|thesis|both]\n"
      "          [--brick-texel-mm X] [--noise X] [--glare X] [--row-weighting equal|displacement]\n"
      "          [--leaving-tolerance-px X] [--accel-mm-s2 A] [--planar-interval auto|1] [--trace-planar]\n"
      "          [--codec-options K=V:K=V]\n"
      "The thesis' odometry experiment (Tables 7.1-7.4) in simulation, the planar method side by side,\n"
      "plus arcs and slow (1 cm/s at 30 fps) runs; see the source header.\n"
      "  --runs N          runs per cell (speed/angle and direction; default 10; --quick: 2)\n"
      "  --surfaces LIST   comma-separated: brick (lab), carpet, tile, corridor (= glossy)\n"
      "  --quick           smoke test: speeds 10,25,50 cm/s, angles 90,180 deg, 2 runs\n"
      "  --threads T       worker threads (default 2)\n"
      "  --methods LIST    thesis, planar or both (default thesis,planar); planar is uncalibrated\n"
      "  --speeds LIST     translation and arc speeds, cm/s (default 5,10,...,50)\n"
      "  --accel-mm-s2 A   translations and arcs ramp up from rest and down to rest at A mm/s^2\n"
      "                    (default 300, a Pioneer 2AT's TransAccel; 0 = start and stop at once)\n"
      "  --planar-interval auto|1  planar picks its reference interval (default auto, on its own\n"
      "                    encoder; the thesis method gets every frame) or uses every frame\n"
      "  --codec-options O extra options of every mpeg4 encoder, key=value:key=value (FFmpeg AVOptions,\n"
      "                    e.g. cmp=satd:subcmp=satd); default none: the library's encoder settings\n"
      "  --trace-planar    print every planar step to stderr (frame, status, vectors used, inliers,\n"
      "                    robust sigma px, model motion px, median px, yaw and true yaw deg, forward mm)\n"
      "  --kinds LIST      cells to run: translation, rotation, arcs, slow (default all four; the\n"
      "                    thesis biases come from the calibration surface's translation and rotation runs)\n"
      "  --calibrate-on S  surface the thesis biases are calibrated on (default brick)\n"
      "  --seed S          base seed (default 1)\n"
      "  --out-csv FILE    every run: surface,filter,calibrated,kind,level,run,measured,true,error_pct,unit,\n"
      "                    seed,frames,...,method,mean_interval,remeasured (planar rows: filter none, calibrated 0;\n"
      "                    arcs: measured = end-point error cm, true = path length cm, unit cm-end-point)\n"
      "  --svg-dir DIR     also write SVG figures (thesis Figs 7.2-7.13: error per run, std and MAE per\n"
      "                    speed/angle; thesis method, mean filter, calibrated; planar as odometry_planar_*)\n"
      "  --layout L        thesis method: per-surface tables, thesis-layout tables, or both (default)\n"
      "  --brick-texel-mm X  brick.png texel size (default 2 mm: bricks 6.4 x 20 cm, period 1.02 m)\n"
      "  --noise X         sensor noise, grey levels (default 1.5)\n"
      "  --glare X         peak of the tile floor's glare spot, grey levels (default 40; 0 = none)\n"
      "  --row-weighting W mean filter over MB rows: equal (thesis) or displacement (default: the\n"
      "                    library's VOdometryParams default)\n"
      "  --leaving-tolerance-px X  overhang of a reference block past the frame still used, px\n"
      "                    (default: the library's VOdometryParams default)\n",
      argv0);
}

std::optional<Options> parse_args(int argc, char** argv) {
  Options o;
  bool runs_given = false;
  auto value = [&](int& i, std::string_view flag) -> std::string {
    if (i + 1 >= argc) throw std::invalid_argument(fmt::format("{} needs a value", flag));
    return argv[++i];
  };
  auto to_int = [](const std::string& s, std::string_view flag, int lo, int hi) {
    std::size_t pos = 0;
    int v = 0;
    try {
      v = std::stoi(s, &pos);
    } catch (const std::exception&) {
      pos = 0;
    }
    if (pos != s.size() || pos == 0 || v < lo || v > hi)
      throw std::invalid_argument(fmt::format("{}: expected an integer in {}..{}, got '{}'", flag, lo, hi, s));
    return v;
  };
  auto to_double = [](const std::string& s, std::string_view flag, double lo, double hi) {
    std::size_t pos = 0;
    double v = 0.0;
    try {
      v = std::stod(s, &pos);
    } catch (const std::exception&) {
      pos = 0;
    }
    if (pos != s.size() || pos == 0 || !(v >= lo && v <= hi))
      throw std::invalid_argument(fmt::format("{}: expected a number in {}..{}, got '{}'", flag, lo, hi, s));
    return v;
  };
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "-h" || a == "--help") {
      print_usage(argv[0]);
      return std::nullopt;
    } else if (a == "--runs") {
      o.runs = to_int(value(i, a), a, 1, 1000);
      runs_given = true;
    } else if (a == "--surfaces") {
      o.surfaces = split_commas(value(i, a));
      if (o.surfaces.empty()) throw std::invalid_argument("--surfaces: empty list");
    } else if (a == "--quick") {
      o.quick = true;
    } else if (a == "--threads") {
      o.threads = to_int(value(i, a), a, 1, 256);
    } else if (a == "--methods") {
      const auto list = split_commas(value(i, a));
      o.methods = Methods{false, false};
      for (const auto& m : list) {
        if (m == "thesis") o.methods.thesis = true;
        else if (m == "planar") o.methods.planar = true;
        else throw std::invalid_argument(fmt::format("--methods: expected thesis and/or planar, got '{}'", m));
      }
      if (list.empty()) throw std::invalid_argument("--methods: empty list (expected thesis and/or planar)");
    } else if (a == "--speeds") {
      o.speeds.clear();
      for (const auto& s : split_commas(value(i, a))) {
        const int v = to_int(s, a, 1, 200);
        if (std::find(o.speeds.begin(), o.speeds.end(), v) == o.speeds.end()) o.speeds.push_back(v);
      }
      if (o.speeds.empty()) throw std::invalid_argument("--speeds: empty list (expected cm/s values, e.g. 5,10,50)");
      std::sort(o.speeds.begin(), o.speeds.end());
    } else if (a == "--accel-mm-s2") {
      g_accel_m_s2 = to_double(value(i, a), a, 0.0, 100000.0) / 1000.0;
    } else if (a == "--planar-interval") {
      const std::string v = value(i, a);
      if (v == "auto") g_planar_adaptive = true;
      else if (v == "1") g_planar_adaptive = false;
      else throw std::invalid_argument("--planar-interval: expected auto or 1");
    } else if (a == "--codec-options") {
      g_codec_options = value(i, a);
    } else if (a == "--trace-planar") {
      g_trace_planar = true;
    } else if (a == "--kinds") {
      const auto list = split_commas(value(i, a));
      if (list.empty()) throw std::invalid_argument("--kinds: empty list (expected translation, rotation, arcs, slow)");
      o.translation = o.rotation = o.arcs = o.slow = false;
      for (const auto& k : list) {
        if (k == "translation") o.translation = true;
        else if (k == "rotation") o.rotation = true;
        else if (k == "arcs") o.arcs = true;
        else if (k == "slow") o.slow = true;
        else throw std::invalid_argument(
            fmt::format("--kinds: expected translation, rotation, arcs and/or slow, got '{}'", k));
      }
    } else if (a == "--calibrate-on") {
      o.calibrate_on = value(i, a);
    } else if (a == "--seed") {
      o.seed = static_cast<std::uint64_t>(to_int(value(i, a), a, 0, 1 << 30));
    } else if (a == "--out-csv") {
      o.out_csv = value(i, a);
    } else if (a == "--svg-dir") {
      o.svg_dir = value(i, a);
    } else if (a == "--brick-texel-mm") {
      o.look.brick_texel_m = to_double(value(i, a), a, 0.01, 100.0) / 1000.0;
    } else if (a == "--noise") {
      o.look.noise_levels = to_double(value(i, a), a, 0.0, 64.0);
    } else if (a == "--glare") {
      o.look.glare_levels = to_double(value(i, a), a, 0.0, 255.0);
    } else if (a == "--row-weighting") {
      const std::string w = value(i, a);
      if (w == "equal") g_row_weighting = mvnav::RowWeighting::kEqual;
      else if (w == "displacement") g_row_weighting = mvnav::RowWeighting::kDisplacement;
      else throw std::invalid_argument("--row-weighting: expected equal or displacement");
    } else if (a == "--leaving-tolerance-px") {
      g_leaving_tolerance_px = to_double(value(i, a), a, 0.0, 64.0);
    } else if (a == "--layout") {
      o.layout = value(i, a);
      if (o.layout != "surface" && o.layout != "thesis" && o.layout != "both")
        throw std::invalid_argument("--layout: expected surface, thesis or both");
    } else {
      throw std::invalid_argument(fmt::format("unknown argument '{}' (see --help)", a));
    }
  }
  if (o.quick && !runs_given) o.runs = 2;
  return o;
}

// ---------------------------------------------------------------------------------------
struct Stats {
  int n = 0;
  double mean = 0.0, sd = std::nan(""), mae = 0.0;
};

Stats stats_of(const std::vector<double>& e) {
  Stats s;
  s.n = static_cast<int>(e.size());
  if (e.empty()) return Stats{0, std::nan(""), std::nan(""), std::nan("")};
  for (const double x : e) {
    s.mean += x;
    s.mae += std::abs(x);
  }
  s.mean /= static_cast<double>(e.size());
  s.mae /= static_cast<double>(e.size());
  if (e.size() > 1) {
    double ss = 0.0;
    for (const double x : e) ss += (x - s.mean) * (x - s.mean);
    s.sd = std::sqrt(ss / static_cast<double>(e.size() - 1));  // sample standard deviation
  }
  return s;
}

std::string cell(double v, int width = 7) {
  if (!std::isfinite(v)) return fmt::format("{:>{}}", "-", width);
  return fmt::format("{:>{}.2f}", v, width);
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  try {
    auto parsed = parse_args(argc, argv);
    if (!parsed) return 0;
    opt = *parsed;
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  }
  mvnav::av::set_ffmpeg_log_quiet(true);
  const auto t_start = Clock::now();
  const Methods methods = opt.methods;

  const std::vector<int> speeds = !opt.speeds.empty() ? opt.speeds
                                  : opt.quick         ? std::vector<int>{10, 25, 50}
                                                      : std::vector<int>{5, 10, 15, 20, 25, 30, 35, 40, 45, 50};
  const std::vector<int> angles = opt.quick ? std::vector<int>{90, 180} : std::vector<int>{90, 180, 270, 360};
  const std::vector<int> slow_levels = {kSlowLevel};
  auto kind_selected = [&](Kind k) {
    if (is_slow(k)) return opt.slow;
    if (is_arc(k)) return opt.arcs;
    return is_translation(k) ? opt.translation : opt.rotation;
  };
  auto levels_of = [&](Kind k) -> const std::vector<int>& {
    if (is_slow(k)) return slow_levels;
    return is_translation(k) || is_arc(k) ? speeds : angles;
  };

  // Surfaces, calibration surface first.
  std::vector<SurfaceSpec> surfaces;
  try {
    const SurfaceSpec cal_spec = make_surface(opt.calibrate_on, opt.look);
    surfaces.push_back(cal_spec);
    for (const auto& name : opt.surfaces) {
      const bool dup = std::any_of(surfaces.begin(), surfaces.end(),
                                   [&](const SurfaceSpec& s) { return s.name == canonical_surface(name); });
      if (!dup) surfaces.push_back(make_surface(name, opt.look));
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  }
  // Report order: as on the command line (the calibration surface where listed, else first).
  std::vector<std::size_t> order;
  for (const auto& name : opt.surfaces)
    for (std::size_t i = 0; i < surfaces.size(); ++i)
      if (canonical_surface(name) == surfaces[i].name &&
          std::find(order.begin(), order.end(), i) == order.end())
        order.push_back(i);
  if (std::find(order.begin(), order.end(), std::size_t{0}) == order.end()) order.insert(order.begin(), 0);
  fmt::print(stderr, "surfaces built in {:.1f} s\n", seconds_since(t_start));

  // Jobs.
  std::vector<Job> jobs;
  for (std::size_t si = 0; si < surfaces.size(); ++si)
    for (const Kind kind : kKinds) {
      if (!kind_selected(kind)) continue;
      for (const int level : levels_of(kind))
        for (const bool interval1 : is_slow(kind) ? std::vector<bool>{false, true} : std::vector<bool>{false})
          for (int run = 0; run < opt.runs; ++run) {
            Job j;
            j.surface = si;
            j.kind = kind;
            j.level = level;
            j.run = run;
            // Depends on the surface's name, not its position in the list: reproducible. The
            // interval-1 twin of a slow run has the same seed (same start and noise: paired).
            std::uint64_t h = splitmix64(opt.seed);
            for (const char ch : surfaces[si].name) h = splitmix64(h ^ static_cast<unsigned char>(ch));
            for (const std::uint64_t part : {static_cast<std::uint64_t>(kind), static_cast<std::uint64_t>(level),
                                             static_cast<std::uint64_t>(run)})
              h = splitmix64(h ^ part);
            j.seed = h;
            j.live_calibrated = si != 0 && methods.thesis;
            j.interval1 = interval1;
            jobs.push_back(j);
          }
    }
  std::vector<RunResult> results(jobs.size());

  // Camera frames of a job, and the frames it renders (its cost; slow adaptive runs render
  // about one frame in ten: an estimate, for progress and balancing only).
  auto job_frames = [&](const Job& j) {
    const double move_s = segment_of(j).duration_s;
    return std::floor((move_s + 2 * kStillS) * frame_rate_of(j.kind)) + 1.0;
  };
  auto job_cost = [&](const Job& j) {
    return is_slow(j.kind) && !j.interval1 ? std::ceil(job_frames(j) / 10.0) : job_frames(j);
  };
  double total_cost = 0.0;
  for (const auto& j : jobs) total_cost += job_cost(j);
  fmt::print(stderr, "{} runs, ~{:.0f} frames to render, {} threads\n", jobs.size(), total_cost, opt.threads);

  Biases cal;
  std::mutex progress_mutex;
  double cost_done = 0.0;
  std::size_t runs_done = 0;
  double next_report = 0.0;
  // Runs the given job indices on the worker pool, longest first for balance.
  auto run_phase = [&](std::vector<std::size_t> idx) {
    std::sort(idx.begin(), idx.end(),
              [&](std::size_t a, std::size_t b) { return job_cost(jobs[a]) > job_cost(jobs[b]); });
    std::atomic<std::size_t> next{0};
    auto worker = [&]() {
      for (;;) {
        const std::size_t k = next.fetch_add(1);
        if (k >= idx.size()) return;
        const Job& job = jobs[idx[k]];
        RunResult r;
        try {
          r = run_one(job, surfaces[job.surface], cal, methods);
        } catch (const std::exception& e) {
          r.error = e.what();
        }
        results[idx[k]] = std::move(r);
        const std::lock_guard lock(progress_mutex);
        cost_done += job_cost(job);
        ++runs_done;
        if (!results[idx[k]].error.empty())
          fmt::print(stderr, "run failed ({} {} {} #{}): {}\n", surfaces[job.surface].name, job_kind_name(job),
                     job.level, job.run, results[idx[k]].error);
        if (cost_done >= next_report || runs_done == jobs.size()) {
          const double el = seconds_since(t_start);
          const double frac = cost_done / total_cost;
          fmt::print(stderr, "[{:4}/{}] {:5.1f}% of frames, {:6.0f} s elapsed, ~{:.0f} s left\n", runs_done,
                     jobs.size(), 100.0 * frac, el, frac > 0 ? el * (1.0 - frac) / frac : 0.0);
          next_report = cost_done + total_cost / 40.0;
        }
      }
    };
    std::vector<std::thread> pool;
    for (int t = 0; t < opt.threads; ++t) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
  };

  // Phase 1: the calibration surface, uncalibrated.
  std::vector<std::size_t> phase1, phase2;
  for (std::size_t i = 0; i < jobs.size(); ++i) (jobs[i].surface == 0 ? phase1 : phase2).push_back(i);
  fmt::print(stderr, "phase 1: calibration surface '{}', biases 1.0\n", surfaces[0].name);
  run_phase(phase1);

  // Biases: mean of true/measured (mean filter), as the thesis calibrated on the mean filter.
  auto bias_from = [&](std::size_t filter, auto pred) {
    double sum = 0.0;
    int n = 0;
    for (std::size_t i : phase1) {
      const RunResult& r = results[i];
      if (!r.done || !pred(jobs[i].kind)) continue;
      const double m = r.filters[filter].measured_uncal;
      if (!(std::abs(m) > 1e-9) || !std::isfinite(m) || (m > 0) != (r.truth > 0)) continue;
      sum += mvnav::calibrate_bias(m, r.truth);
      ++n;
    }
    return n > 0 ? sum / n : 1.0;
  };
  auto is_fw = [](Kind k) { return k == Kind::kForward; };
  auto is_bw = [](Kind k) { return k == Kind::kBackward; };
  auto is_rot = [](Kind k) { return k == Kind::kLeft || k == Kind::kRight; };
  cal = Biases{bias_from(0, is_fw), bias_from(0, is_bw), bias_from(0, is_rot)};
  const Biases cal_median{bias_from(1, is_fw), bias_from(1, is_bw), bias_from(1, is_rot)};
  if (methods.thesis)
    fmt::print(stderr, "biases (mean filter, applied): fw {:.4f} bw {:.4f} turn {:.4f}\n", cal.fw, cal.bw, cal.turn);

  // Phase 2: all other surfaces, uncalibrated and calibrated live.
  if (!phase2.empty()) {
    fmt::print(stderr, "phase 2: other surfaces\n");
    run_phase(phase2);
  }
  const double wall_s = seconds_since(t_start);

  // Columns: thesis mean uncal./cal., thesis median uncal./cal., planar (uncalibrated).
  // measured: m or rad (arcs: end-point error, m); error: % (arcs: end-point error % of path).
  constexpr std::size_t kCols = 5;
  constexpr std::size_t kPlanarCol = 4;
  auto col_of = [](std::size_t filter, std::size_t calibrated) { return filter * 2 + calibrated; };
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::array<double, kCols>> measured(jobs.size()), error(jobs.size());
  double max_replay_diff = 0.0;
  int failed = 0;
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    measured[i].fill(nan);
    error[i].fill(nan);
    const RunResult& r = results[i];
    if (!r.done) {
      ++failed;
      continue;
    }
    const Kind kind = jobs[i].kind;
    auto set = [&](std::size_t col, double value, const std::vector<mvnav::Pose2>& poses,
                   const std::vector<mvnav::Pose2>& ref) {
      if (is_arc(kind)) {
        const auto e = mvnav::end_point_error(poses, ref);
        measured[i][col] = e.translation_m;
        error[i][col] = e.translation_pct;
      } else {
        measured[i][col] = value;
        error[i][col] = (value - r.truth) / r.truth * 100.0;
      }
    };
    if (methods.thesis) {
      for (std::size_t f = 0; f < 2; ++f) {
        const FilterResult& fr = r.filters[f];
        set(col_of(f, 0), fr.measured_uncal, fr.poses, r.ref);
        const Replayed rep = replay(kind, fr.steps, kFilters[f], cal);
        double cal_value = rep.measured;
        if (std::isfinite(fr.measured_cal_live)) {
          max_replay_diff = std::max(max_replay_diff, std::abs(rep.measured - fr.measured_cal_live));
          cal_value = fr.measured_cal_live;
        }
        set(col_of(f, 1), cal_value, rep.poses, r.ref);
      }
    }
    if (methods.planar) set(kPlanarCol, r.planar.measured, r.planar.poses, r.planar_ref);
  }

  // CSV.
  if (!opt.out_csv.empty()) {
    std::FILE* csv = std::fopen(opt.out_csv.c_str(), "w");
    if (csv == nullptr) {
      fmt::print(stderr, "error: cannot write {}\n", opt.out_csv);
      return 1;
    }
    fmt::print(csv,
               "surface,filter,calibrated,kind,level,run,measured,true,error_pct,unit,seed,frames,"
               "stop_moving_frames,wrong_class_frames,start_x_cm,start_y_cm,start_yaw_deg,method,mean_interval,remeasured\n");
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      const Job& j = jobs[i];
      const RunResult& r = results[i];
      if (!r.done) continue;
      const bool deg = !is_translation(j.kind) && !is_arc(j.kind);
      const double scale = deg ? 180.0 / std::numbers::pi : 100.0;
      const char* unit = is_arc(j.kind) ? "cm-end-point" : deg ? "deg" : "cm";
      auto row = [&](const char* method, const char* filter, std::size_t c, std::size_t col, int stop, int wrong) {
        fmt::print(csv, "{},{},{},{},{},{},{:.6f},{:.6f},{:.6f},{},{},{},{},{},{:.3f},{:.3f},{:.3f},{},{:.3f},{}\n",
                   surfaces[j.surface].name, filter, c, job_kind_name(j), j.level, j.run, measured[i][col] * scale,
                   r.truth * scale, error[i][col], unit, j.seed, r.frames, stop, wrong, r.start.x_m * 100.0,
                   r.start.y_m * 100.0, r.start.yaw_rad * 180.0 / std::numbers::pi, method, r.mean_interval(),
                   r.remeasured);
      };
      if (methods.thesis)
        for (std::size_t f = 0; f < 2; ++f)
          for (std::size_t c = 0; c < 2; ++c)
            row("thesis", kFilterNames[f], c, col_of(f, c), r.filters[f].stop_moving_frames,
                r.filters[f].wrong_class_frames);
      if (methods.planar)
        row("planar", "none", 0, kPlanarCol, r.planar.stop_moving_frames, r.planar.wrong_class_frames);
    }
    std::fclose(csv);
  }

  // Errors grouped: (surface, kind, level, interval 1, column) -> error % list.
  using CellKey = std::tuple<std::size_t, Kind, int, bool>;
  std::map<std::tuple<std::size_t, Kind, int, bool, std::size_t>, std::vector<double>> groups;
  std::map<CellKey, std::vector<double>> intervals;  // mean interval per run
  std::map<CellKey, int> max_intervals;
  std::map<std::tuple<std::size_t, std::size_t>, std::array<long long, 3>> frame_diag;  // moving, stop, wrong
  std::map<std::size_t, std::array<long long, 5>> planar_diag;  // steps, not ok, moving, stop while moving, re-measured
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    const RunResult& r = results[i];
    if (!r.done) continue;
    const Job& j = jobs[i];
    for (std::size_t col = 0; col < kCols; ++col)
      if (col == kPlanarCol ? methods.planar : methods.thesis)
        groups[{j.surface, j.kind, j.level, j.interval1, col}].push_back(error[i][col]);
    const CellKey key{j.surface, j.kind, j.level, j.interval1};
    intervals[key].push_back(r.mean_interval());
    max_intervals[key] = std::max(max_intervals[key], r.max_interval);
    if (methods.planar && !j.interval1) {
      auto& p = planar_diag[j.surface];
      p[0] += r.encoded - 1;
      p[1] += r.planar.not_ok_frames;
      p[2] += r.planar.moving_frames;
      p[3] += r.planar.stop_moving_frames;
      p[4] += r.remeasured;
    }
    if (!is_thesis_kind(j.kind) || !methods.thesis) continue;
    for (std::size_t f = 0; f < 2; ++f) {
      auto& d = frame_diag[{j.surface, f}];
      d[0] += r.moving_frames;
      d[1] += r.filters[f].stop_moving_frames;
      d[2] += r.filters[f].wrong_class_frames;
    }
  }
  const std::vector<double> no_errors;
  auto errors_of = [&](std::size_t s, Kind k, int level, bool interval1, std::size_t col) -> const std::vector<double>& {
    const auto it = groups.find({s, k, level, interval1, col});
    return it == groups.end() ? no_errors : it->second;
  };
  auto st = [&](std::size_t s, Kind k, int level, std::size_t f, std::size_t c) {
    return stats_of(errors_of(s, k, level, false, col_of(f, c)));
  };

  fmt::print("mvnav_bench_odometry: thesis Tables 7.1-7.4 in simulation, planar side by side\n");
  fmt::print("  camera: thesis rig (h 31 cm, d 100 cm, 35.5 x 27 deg, z_c 34 cm), 320x240, 10 fps, mpeg4 qpel\n");
  fmt::print("  methods: {}{}{}\n", methods.thesis ? "thesis (VOdometry, mean and median filter)" : "",
             methods.thesis && methods.planar ? "; " : "",
             methods.planar ? "planar (PlanarOdometry, library defaults, uncalibrated: it takes no biases)" : "");
  fmt::print("  runs: {} per cell; translation 100 cm at {} cm/s; rotation {} deg at 7 deg/s; still 0.5 s\n",
             opt.runs, fmt::format("{}", fmt::join(speeds, "/")), fmt::format("{}", fmt::join(angles, "/")));
  fmt::print("  arcs: 100 cm of path at {} cm/s, radius {:.0f} m (w = v / r); error = end-point error % of the path\n",
             fmt::format("{}", fmt::join(speeds, "/")), kArcRadiusM);
  fmt::print("  slow: 1 cm/s over 30 cm at 30 fps, reference interval by ReferenceIntervalController (defaults)"
             " and fixed at 1\n");
  fmt::print("  surfaces: brick = brick.png at {:.1f} mm/texel; carpet; tile (glare peak {} levels); "
             "corridor = glossy; noise {} grey levels\n",
             opt.look.brick_texel_m * 1000.0, opt.look.glare_levels, opt.look.noise_levels);
  fmt::print("  error % = (measured - true)/true*100; std = sample standard deviation; MAE = mean |error %|\n");
  if (methods.thesis) {
    fmt::print("  calibrated on '{}' (mean filter): fw_bias {:.4f}  bw_bias {:.4f}  turn_bias {:.4f}\n",
               surfaces[0].name, cal.fw, cal.bw, cal.turn);
    fmt::print("  (median filter on '{}' would give: fw_bias {:.4f}  bw_bias {:.4f}  turn_bias {:.4f})\n",
               surfaces[0].name, cal_median.fw, cal_median.bw, cal_median.turn);
  }
  fmt::print("  wall time {:.0f} s with {} threads; {} runs failed; replay vs live calibrated max diff {:.2e}\n\n",
             wall_s, opt.threads, failed, max_replay_diff);

  const std::array<const char*, 2> cal_names = {"uncalibrated (biases 1.0)", "calibrated"};
  if (methods.thesis && (opt.layout == "surface" || opt.layout == "both")) {
    for (std::size_t c = 0; c < 2; ++c)
      for (const std::size_t s : order)
        for (std::size_t f = 0; f < 2; ++f) {
          fmt::print("== {} | {} filter | {} ==\n", surfaces[s].label, kFilterNames[f], cal_names[c]);
          fmt::print("  speed cm/s | FW std % | FW MAE % | FW mean % | BW std % | BW MAE % | BW mean %\n");
          for (const int v : speeds) {
            const Stats a = st(s, Kind::kForward, v, f, c), b = st(s, Kind::kBackward, v, f, c);
            fmt::print("  {:>10} | {}  | {}  | {}   | {}  | {}  | {}\n", v, cell(a.sd), cell(a.mae), cell(a.mean),
                       cell(b.sd), cell(b.mae), cell(b.mean));
          }
          fmt::print("  angle deg  | L std %  | L MAE %  | L mean %  | R std %  | R MAE %  | R mean %\n");
          for (const int d : angles) {
            const Stats a = st(s, Kind::kLeft, d, f, c), b = st(s, Kind::kRight, d, f, c);
            fmt::print("  {:>10} | {}  | {}  | {}   | {}  | {}  | {}\n", d, cell(a.sd), cell(a.mae), cell(a.mean),
                       cell(b.sd), cell(b.mae), cell(b.mean));
          }
          fmt::print("\n");
        }
  }
  if (methods.thesis && (opt.layout == "thesis" || opt.layout == "both")) {
    struct TableDef {
      const char* title;
      const char* head;
      Kind kind;
      const std::vector<int>* levels;
    };
    const std::array<TableDef, 4> tables = {{
        {"Table 7.1: Standard deviation (mean absolute) of error percentage (forward)", "Speed (FW)", Kind::kForward,
         &speeds},
        {"Table 7.2: Standard deviation (mean absolute) of error percentage (backward)", "Speed (BW)",
         Kind::kBackward, &speeds},
        {"Table 7.3: Standard deviation (mean absolute) of error percentage (left rotation)", "Degree L",
         Kind::kLeft, &angles},
        {"Table 7.4: Standard deviation (mean absolute) of error percentage (right rotation)", "Degree R",
         Kind::kRight, &angles},
    }};
    auto pair = [](const Stats& x) {
      if (x.n == 0) return fmt::format("{:>13}", "-");
      return fmt::format("{:>5} ({:>5})", std::isfinite(x.sd) ? fmt::format("{:.2f}", x.sd) : "-",
                         fmt::format("{:.2f}", x.mae));
    };
    for (const auto& t : tables) {
      fmt::print("{} [simulation]\n", t.title);
      fmt::print("{:<10}  {:<18}  {:>13}  {:>13}  |  {:>13}  {:>13}\n", t.head, "Surface", "Mean Filter",
                 "Median Filter", "Mean uncal.", "Median uncal.");
      for (const int level : *t.levels) {
        bool first = true;
        for (const std::size_t s : order) {
          fmt::print("{:<10}  {:<18}  {}  {}  |  {}  {}\n", first ? std::to_string(level) : "", surfaces[s].label,
                     pair(st(s, t.kind, level, 0, 1)), pair(st(s, t.kind, level, 1, 1)),
                     pair(st(s, t.kind, level, 0, 0)), pair(st(s, t.kind, level, 1, 0)));
          first = false;
        }
      }
      fmt::print("\n");
    }
  }
  if (methods.thesis) {
    fmt::print("Frame classification while moving (all runs): STOP % | wrong motion %\n");
    for (const std::size_t s : order)
      for (std::size_t f = 0; f < 2; ++f) {
        const auto& d = frame_diag[{s, f}];
        const double moving = static_cast<double>(std::max(1LL, d[0]));
        fmt::print("  {:<18} {:<6}  {:6.2f} | {:6.2f}\n", surfaces[s].label, kFilterNames[f],
                   100.0 * static_cast<double>(d[1]) / moving, 100.0 * static_cast<double>(d[2]) / moving);
      }
    fmt::print("\n");
  }

  // Summary (issue 6 "done when"): one row per cell, the planar method and the thesis mean filter.
  struct SummaryRow {
    std::string name;
    Kind kind;
    int level;
    bool interval1;
    bool counted;  ///< in "worst cell" and "mean of cells" (the interval-1 rows are not)
  };
  std::vector<SummaryRow> rows;
  for (const Kind k : {Kind::kForward, Kind::kBackward})
    for (const int v : speeds) rows.push_back({fmt::format("{} {} cm/s", k == Kind::kForward ? "FW" : "BW", v), k, v,
                                               false, true});
  for (const Kind k : {Kind::kLeft, Kind::kRight})
    for (const int a : angles) rows.push_back({fmt::format("{} {} deg", k == Kind::kLeft ? "L" : "R", a), k, a,
                                               false, true});
  for (const Kind k : {Kind::kArcLeft, Kind::kArcRight})
    for (const int v : speeds)
      rows.push_back({fmt::format("{} {} cm/s", k == Kind::kArcLeft ? "arc-L" : "arc-R", v), k, v, false, true});
  for (const bool i1 : {false, true})
    for (const Kind k : {Kind::kSlowForward, Kind::kSlowBackward})
      rows.push_back({fmt::format("slow {} 1 cm/s 30fps{}", k == Kind::kSlowForward ? "FW" : "BW",
                                  i1 ? " i=1" : ""),
                      k, kSlowLevel, i1, !i1});
  std::erase_if(rows, [&](const SummaryRow& row) { return !kind_selected(row.kind); });
  struct MethodCol {
    const char* label;
    std::size_t col;
  };
  std::vector<MethodCol> mcols;
  if (methods.planar) mcols.push_back({"planar (uncal.)", kPlanarCol});
  if (methods.thesis) {
    mcols.push_back({"thesis mean uncal.", col_of(0, 0)});
    mcols.push_back({"thesis mean cal.", col_of(0, 1)});
  }
  auto max_abs = [](const std::vector<double>& e) {
    double m = e.empty() ? nan : 0.0;
    for (const double x : e) m = std::isfinite(x) && std::isfinite(m) ? std::max(m, std::abs(x)) : nan;
    return m;
  };
  // Pooled |error| of the given cells over the given surfaces.
  auto pooled = [&](const std::vector<std::size_t>& ss, std::size_t col, auto pred) {
    std::vector<double> all;
    for (const std::size_t s : ss)
      for (const SummaryRow& row : rows)
        if (row.counted && pred(row.kind)) {
          const auto& e = errors_of(s, row.kind, row.level, row.interval1, col);
          all.insert(all.end(), e.begin(), e.end());
        }
    return std::pair{stats_of(all).mae, max_abs(all)};
  };
  // Worst cell and mean of the cells' MAE, then the done-when figures, per method.
  auto method_lines = [&](const std::vector<std::size_t>& ss) {
    for (const MethodCol& m : mcols) {
      double worst = -1.0, sum = 0.0;
      int n = 0;
      std::string worst_name = "-";
      for (const std::size_t s : ss)
        for (const SummaryRow& row : rows) {
          if (!row.counted) continue;
          const double mae = stats_of(errors_of(s, row.kind, row.level, row.interval1, m.col)).mae;
          if (!std::isfinite(mae)) continue;
          sum += mae;
          ++n;
          if (mae > worst) {
            worst = mae;
            worst_name = ss.size() > 1 ? fmt::format("{} {}", surfaces[s].name, row.name) : row.name;
          }
        }
      fmt::print("  {:<19} worst cell {} ({} MAE %), mean of {} cells {}\n", m.label, worst_name,
                 cell(n > 0 ? worst : nan, 1), n, cell(n > 0 ? sum / n : nan, 1));
      const auto tr = pooled(ss, m.col, [](Kind k) { return k == Kind::kForward || k == Kind::kBackward; });
      const auto rot = pooled(ss, m.col, [](Kind k) { return k == Kind::kLeft || k == Kind::kRight; });
      const auto arcs = pooled(ss, m.col, is_arc);
      const auto slow = pooled(ss, m.col, is_slow);
      fmt::print("  {:<19}   translation MAE {} % | rotation MAE {} % | arc end points MAE {} %, max {} % | "
                 "slow MAE {} %, max {} %\n",
                 "", cell(tr.first, 1), cell(rot.first, 1), cell(arcs.first, 1), cell(arcs.second, 1),
                 cell(slow.first, 1), cell(slow.second, 1));
    }
  };
  std::string head = fmt::format("  {:<24}", "cell");
  for (const MethodCol& m : mcols)
    head += m.col == kPlanarCol ? fmt::format(" | {:<15} MAE %   max %  mean %", m.label)
                                : fmt::format(" | {:<18} MAE %   max %", m.label);
  head += " | interval (mean, max)";
  for (const std::size_t s : order) {
    fmt::print("== Summary | {} | per cell; planar: uncalibrated only (takes no biases), library defaults; "
               "thesis: mean filter ==\n",
               surfaces[s].label);
    fmt::print("{}\n", head);
    for (const SummaryRow& row : rows) {
      std::string line = fmt::format("  {:<24}", row.name);
      for (const MethodCol& m : mcols) {
        const auto& e = errors_of(s, row.kind, row.level, row.interval1, m.col);
        const Stats x = stats_of(e);
        line += m.col == kPlanarCol ? fmt::format(" | {:<15} {} {} {}", "", cell(x.mae), cell(max_abs(e)),
                                                  cell(is_arc(row.kind) ? nan : x.mean))
                                    : fmt::format(" | {:<18} {} {}", "", cell(x.mae), cell(max_abs(e)));
      }
      if (is_slow(row.kind)) {
        const CellKey key{s, row.kind, row.level, row.interval1};
        const auto it = intervals.find(key);
        if (it != intervals.end() && !it->second.empty()) {
          double sum = 0.0;
          for (const double x : it->second) sum += x;
          line += fmt::format(" | {:5.1f}, {}", sum / static_cast<double>(it->second.size()), max_intervals[key]);
        }
      }
      fmt::print("{}\n", line);
    }
    method_lines({s});
    if (methods.planar) {
      const auto& p = planar_diag[s];
      fmt::print("  planar steps with status other than ok: {:.2f} %; dominant STOP while moving: {:.2f} %; "
                 "long steps re-measured frame by frame: {} (all runs but i=1)\n",
                 100.0 * static_cast<double>(p[1]) / static_cast<double>(std::max(1LL, p[0])),
                 100.0 * static_cast<double>(p[3]) / static_cast<double>(std::max(1LL, p[2])), p[4]);
    }
    fmt::print("  (arcs: end-point error % of the 100 cm path, always >= 0, so no signed mean; slow i=1: the\n"
               "   same runs with the reference interval fixed at 1, not counted in worst/mean of cells)\n\n");
  }
  if (order.size() > 1) {
    fmt::print("== Summary | all surfaces ==\n");
    method_lines(order);
    fmt::print("\n");
  }

  if (!opt.svg_dir.empty()) {
    std::vector<mvnav::bench::ErrorRecord> records;
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      if (!results[i].done || !is_thesis_kind(jobs[i].kind)) continue;
      const std::string& label = surfaces[jobs[i].surface].label;
      if (methods.thesis)
        for (std::size_t f = 0; f < 2; ++f)
          for (std::size_t c = 0; c < 2; ++c)
            records.push_back({label, kind_name(jobs[i].kind), jobs[i].level, kFilterNames[f], c == 1, jobs[i].run,
                               error[i][col_of(f, c)]});
      if (methods.planar)
        records.push_back({label, kind_name(jobs[i].kind), jobs[i].level, "planar", false, jobs[i].run,
                           error[i][kPlanarCol]});
    }
    try {
      std::vector<std::string> files;
      if (methods.thesis) files = mvnav::bench::write_odometry_charts(opt.svg_dir, records);
      if (methods.planar) {
        const auto more = mvnav::bench::write_odometry_charts(opt.svg_dir, records, "planar", false, "odometry_planar_");
        files.insert(files.end(), more.begin(), more.end());
      }
      fmt::print(stderr, "wrote {} SVG figures to {}\n", files.size(), opt.svg_dir);
    } catch (const std::exception& e) {
      fmt::print(stderr, "error: {}\n", e.what());
      return 1;
    }
  }
  fmt::print(stderr, "done in {:.0f} s\n", wall_s);
  return failed == 0 ? 0 : 1;
}
