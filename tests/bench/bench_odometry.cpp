// bench_odometry: the thesis' odometry experiment (Chapter VII, Tables 7.1-7.4), re-run in
// simulation.
//
//   build/tests/bench/mvnav_bench_odometry [--runs N] [--surfaces brick,carpet,tile,corridor]
//       [--quick] [--threads T] [--calibrate-on SURFACE] [--seed S] [--out-csv FILE]
//       [--layout surface|thesis|both] [--brick-texel-mm X] [--noise X] [--glare X]
//
// Experiment (as in the thesis):
//  - translations forward and backward of 100 cm at 5, 10, 15, 20, 25 cm/s;
//  - rotations left and right of 90, 180, 270, 360 deg at 7 deg/s;
//  - N runs of each (default 10), every run with its own seed (sensor noise) and a random
//    start position and heading on the floor; standing still 0.5 s before and after;
//  - the thesis camera (camera.hpp defaults), 320x240 at 10 fps, mpeg4 (quarter-pel),
//    every frame encoded and its motion field fed to two VOdometry instances, mean filter
//    and median filter;
//  - error % = (measured - true) / true * 100 of the end result (true = the simulator's
//    exact distance or turn of the rotation centre; left turns positive, right negative,
//    so a positive error always means "too long / too much").
// Surfaces (mirroring Fig 7.1), each with mild sensor noise (1.5 grey levels):
//  - brick    ("lab"):      examples/data/brick.png tiled at 2 mm per texel (1.02 m period);
//  - carpet:                procedural carpet (well textured);
//  - tile:                  procedural 30 cm tiles, little texture, plus a camera-fixed glare
//                           spot (centre u 230, v 140 px, sigma 22 px, peak 40 grey levels)
//                           reaching into the evaluated (lower) half of the image;
//  - corridor (or glossy):  procedural glossy, low-contrast floor.
// Calibration (as the thesis did): the calibration surface (default brick) is run with
// biases 1.0; fw_bias = mean(true/measured) over its forward runs, bw_bias over its
// backward runs, turn_bias over all its rotations, all with the mean filter (the thesis
// calibrated on the mean filter); those biases are then applied to every surface and both
// filters. Both the uncalibrated and the calibrated numbers are printed.
//
// Every surface's runs reuse one floor (one seed per surface), like the thesis' four real
// floors; runs differ in start offset and sensor noise. Calibrated results of the
// calibration surface come from replaying its recorded per-frame steps with the biases
// (exact: the biases only scale the filtered step, see vodometry.hpp); for the other
// surfaces a calibrated VOdometry runs live on the same fields and the replay is checked
// against it.
//
// Output: per surface, filter and calibration a table in the layout of Tables 7.1/7.2
// (speed rows; FW/BW std %, MAE % and the signed mean %) and of Tables 7.3/7.4 (angle rows;
// LEFT/RIGHT likewise), then Tables 7.1-7.4 in the thesis' own layout ("std (MAE)" per
// speed/angle and surface, mean and median filter, calibrated and uncalibrated), then how
// often a moving frame was classified STOP or as the wrong motion.
//
// Cost: ~8-11 ms of CPU per frame (rendering ~6 ms, mpeg4 encode + decode, 4 estimators);
// the full run (4 surfaces x 180 runs, 147k frames) is ~1600 CPU-seconds: about 13-14
// minutes on two idle cores (23.6 minutes measured on a 2-core machine shared with builds).
#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/image_io.hpp"
#include "mvnav/av/mv_encoder.hpp"
#include "mvnav/camera.hpp"
#include "mvnav/sim/procedural.hpp"
#include "mvnav/sim/simulator.hpp"
#include "mvnav/sim/surface.hpp"
#include "mvnav/sim/trajectory.hpp"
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
enum class Kind : std::uint8_t { kForward, kBackward, kLeft, kRight };
constexpr std::array<Kind, 4> kKinds = {Kind::kForward, Kind::kBackward, Kind::kLeft, Kind::kRight};
const char* kind_name(Kind k) {
  switch (k) {
    case Kind::kForward: return "forward";
    case Kind::kBackward: return "backward";
    case Kind::kLeft: return "left";
    case Kind::kRight: return "right";
  }
  return "?";
}
bool is_translation(Kind k) { return k == Kind::kForward || k == Kind::kBackward; }

constexpr std::array<const char*, 2> kFilterNames = {"mean", "median"};

struct Job {
  std::size_t surface = 0;  ///< index into the surface list
  Kind kind = Kind::kForward;
  int level = 0;            ///< speed cm/s or angle deg
  int run = 0;
  std::uint64_t seed = 0;
  bool live_calibrated = false;  ///< also run calibrated VOdometry instances (phase 2)
};

/// Per filter result of one run.
struct FilterResult {
  double measured_uncal = 0.0;
  double measured_cal_live = std::nan("");  ///< NaN unless live_calibrated
  std::vector<mvnav::OdometryStep> steps;   ///< uncalibrated steps as applied (for the replay)
  int stop_moving_frames = 0;               ///< STOP while the robot moved
  int wrong_class_frames = 0;               ///< classified as another motion
};

struct RunResult {
  bool done = false;
  std::string error;
  double truth = 0.0;  ///< m (translation, signed) or rad (rotation, signed)
  mvnav::Pose2 start{};  ///< where on the floor the run started (floor frame)
  std::int64_t frames = 0;
  std::array<FilterResult, 2> filters;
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

RunResult run_one(const Job& job, const SurfaceSpec& surf, const Biases& cal) {
  using namespace mvnav;
  RunResult result;
  std::mt19937_64 rng(job.seed);
  std::uniform_real_distribution<double> pos(0.0, 4.0), ang(-std::numbers::pi, std::numbers::pi);
  const double x0 = pos(rng), y0 = pos(rng), yaw0 = ang(rng);
  auto surface = mvnav::sim::make_moved_surface(surf.surface, x0, y0, yaw0);
  result.start = mvnav::Pose2{x0, y0, yaw0};

  sim::Segment seg;
  if (is_translation(job.kind)) {
    const double v = job.level / 100.0;
    seg = {job.kind == Kind::kForward ? v : -v, 0.0, kDistanceM / v};
  } else {
    const double angle = job.level * std::numbers::pi / 180.0;
    seg = {0.0, job.kind == Kind::kLeft ? kTurnRateRadS : -kTurnRateRadS, angle / kTurnRateRadS};
  }
  sim::SimParams sp;
  sp.sensor = surf.sensor;
  sp.frame_rate_hz = kFrameRateHz;
  sp.seed = job.seed;
  sim::Simulator simulator(sp, sim::Trajectory({seg}, kStillS, kStillS), surface);

  av::EncoderOptions eo;
  eo.codec = "mpeg4";
  eo.width_px = sp.scene.camera.width_px;
  eo.height_px = sp.scene.camera.height_px;
  eo.frame_rate_hz = kFrameRateHz;
  av::MvEncoder encoder(eo);

  const CameraSetup& setup = sp.scene.camera;
  std::vector<VOdometry> uncal, live;
  for (const auto f : kFilters) uncal.emplace_back(setup, make_params(f, Biases{}));
  if (job.live_calibrated)
    for (const auto f : kFilters) live.emplace_back(setup, make_params(f, cal));

  const std::int64_t n = simulator.frame_count();
  GrayImage image;
  Pose2 prev = simulator.truth(0).pose;
  for (std::int64_t frame = 0; frame < n; ++frame) {
    simulator.render(frame, image);
    const MotionField& field = encoder.encode(image.view());
    const Pose2 now = simulator.truth(frame).pose;
    const MotionClass truth_motion = frame == 0 ? MotionClass::kStop : true_motion(prev, now);
    prev = now;
    for (std::size_t i = 0; i < kFilters.size(); ++i) {
      const OdometryStep& step = uncal[i].update(field);
      FilterResult& fr = result.filters[i];
      fr.steps.push_back(step);
      if (truth_motion != MotionClass::kStop) {
        if (step.motion == MotionClass::kStop)
          ++fr.stop_moving_frames;
        else if (step.motion != truth_motion)
          ++fr.wrong_class_frames;
      }
      if (!live.empty()) (void)live[i].update(field);
    }
  }
  encoder.finish();
  const Pose2 end = simulator.truth(n - 1).pose;
  result.truth = is_translation(job.kind) ? end.x_m : end.yaw_rad;
  result.frames = n;
  for (std::size_t i = 0; i < kFilters.size(); ++i) {
    result.filters[i].measured_uncal = measured_of(job.kind, uncal[i]);
    if (!live.empty()) result.filters[i].measured_cal_live = measured_of(job.kind, live[i]);
  }
  result.done = true;
  return result;
}

/// Calibrated result from the uncalibrated steps: the biases only scale the filtered
/// per-frame value (vodometry.hpp), so this equals a calibrated VOdometry on the same fields.
double replay(Kind kind, const std::vector<mvnav::OdometryStep>& steps, mvnav::RobustFilter filter,
              const Biases& b) {
  using mvnav::MotionClass;
  mvnav::VOdometry odo(mvnav::CameraSetup{}, make_params(filter, b));
  for (mvnav::OdometryStep s : steps) {
    if (s.motion == MotionClass::kForward) s.forward_m *= b.fw;
    if (s.motion == MotionClass::kBackward) s.forward_m *= b.bw;
    if (s.motion == MotionClass::kLeft || s.motion == MotionClass::kRight) s.yaw_rad *= b.turn;
    (void)odo.apply(s);
  }
  return measured_of(kind, odo);
}

// ---------------------------------------------------------------------------------------
struct Options {
  int runs = 10;
  std::vector<std::string> surfaces = {"brick", "carpet", "tile", "corridor"};
  bool quick = false;
  int threads = 2;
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
      "          [--calibrate-on SURFACE] [--seed S] [--out-csv FILE] [--layout surface|thesis|both]\n"
      "          [--brick-texel-mm X] [--noise X] [--glare X] [--row-weighting equal|displacement]\n"
      "          [--leaving-tolerance-px X]\n"
      "The thesis' odometry experiment (Tables 7.1-7.4) in simulation; see the source header.\n"
      "  --runs N          runs per speed/angle and direction (default 10; --quick: 2)\n"
      "  --surfaces LIST   comma-separated: brick (lab), carpet, tile, corridor (= glossy)\n"
      "  --quick           smoke test: speeds 10,25 cm/s, angles 90,180 deg, 2 runs\n"
      "  --threads T       worker threads (default 2)\n"
      "  --calibrate-on S  surface the biases are calibrated on (default brick)\n"
      "  --seed S          base seed (default 1)\n"
      "  --out-csv FILE    every run: surface,filter,calibrated,kind,level,run,measured,true,error_pct,...\n"
      "  --svg-dir DIR     also write SVG figures (thesis Figs 7.2-7.13: error per run, std and MAE per speed/angle)\n"
      "  --layout L        per-surface tables, thesis-layout tables, or both (default)\n"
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

  const std::vector<int> speeds = opt.quick ? std::vector<int>{10, 25} : std::vector<int>{5, 10, 15, 20, 25};
  const std::vector<int> angles = opt.quick ? std::vector<int>{90, 180} : std::vector<int>{90, 180, 270, 360};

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
    for (const Kind kind : kKinds)
      for (const int level : is_translation(kind) ? speeds : angles)
        for (int run = 0; run < opt.runs; ++run) {
          Job j;
          j.surface = si;
          j.kind = kind;
          j.level = level;
          j.run = run;
          // Depends on the surface's name, not its position in the list: reproducible.
          std::uint64_t h = splitmix64(opt.seed);
          for (const char ch : surfaces[si].name) h = splitmix64(h ^ static_cast<unsigned char>(ch));
          for (const std::uint64_t part : {static_cast<std::uint64_t>(kind), static_cast<std::uint64_t>(level),
                                           static_cast<std::uint64_t>(run)})
            h = splitmix64(h ^ part);
          j.seed = h;
          j.live_calibrated = si != 0;
          jobs.push_back(j);
        }
  std::vector<RunResult> results(jobs.size());

  auto job_frames = [&](const Job& j) {
    const double move_s = is_translation(j.kind) ? kDistanceM / (j.level / 100.0)
                                                 : j.level * std::numbers::pi / 180.0 / kTurnRateRadS;
    return std::floor((move_s + 2 * kStillS) * kFrameRateHz) + 1.0;
  };
  double total_frames = 0.0;
  for (const auto& j : jobs) total_frames += job_frames(j);
  fmt::print(stderr, "{} runs, {:.0f} frames, {} threads\n", jobs.size(), total_frames, opt.threads);

  Biases cal;
  std::mutex progress_mutex;
  double frames_done = 0.0;
  std::size_t runs_done = 0;
  double next_report = 0.0;
  // Runs the given job indices on the worker pool, longest first for balance.
  auto run_phase = [&](std::vector<std::size_t> idx) {
    std::sort(idx.begin(), idx.end(),
              [&](std::size_t a, std::size_t b) { return job_frames(jobs[a]) > job_frames(jobs[b]); });
    std::atomic<std::size_t> next{0};
    auto worker = [&]() {
      for (;;) {
        const std::size_t k = next.fetch_add(1);
        if (k >= idx.size()) return;
        const Job& job = jobs[idx[k]];
        RunResult r;
        try {
          r = run_one(job, surfaces[job.surface], cal);
        } catch (const std::exception& e) {
          r.error = e.what();
        }
        results[idx[k]] = std::move(r);
        const std::lock_guard lock(progress_mutex);
        frames_done += job_frames(job);
        ++runs_done;
        if (!results[idx[k]].error.empty())
          fmt::print(stderr, "run failed ({} {} {} #{}): {}\n", surfaces[job.surface].name, kind_name(job.kind),
                     job.level, job.run, results[idx[k]].error);
        if (frames_done >= next_report || runs_done == jobs.size()) {
          const double el = seconds_since(t_start);
          const double frac = frames_done / total_frames;
          fmt::print(stderr, "[{:4}/{}] {:5.1f}% of frames, {:6.0f} s elapsed, ~{:.0f} s left\n", runs_done,
                     jobs.size(), 100.0 * frac, el, frac > 0 ? el * (1.0 - frac) / frac : 0.0);
          next_report = frames_done + total_frames / 40.0;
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
  auto is_rot = [](Kind k) { return !is_translation(k); };
  cal = Biases{bias_from(0, is_fw), bias_from(0, is_bw), bias_from(0, is_rot)};
  const Biases cal_median{bias_from(1, is_fw), bias_from(1, is_bw), bias_from(1, is_rot)};
  fmt::print(stderr, "biases (mean filter, applied): fw {:.4f} bw {:.4f} turn {:.4f}\n", cal.fw, cal.bw, cal.turn);

  // Phase 2: all other surfaces, uncalibrated and calibrated live.
  if (!phase2.empty()) {
    fmt::print(stderr, "phase 2: other surfaces\n");
    run_phase(phase2);
  }
  const double wall_s = seconds_since(t_start);

  // Calibrated values: replay everywhere; the live value where there is one (checked).
  // measured[i][filter][calibrated]
  std::vector<std::array<std::array<double, 2>, 2>> measured(jobs.size());
  double max_replay_diff = 0.0;
  int failed = 0;
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    const RunResult& r = results[i];
    if (!r.done) {
      ++failed;
      for (auto& f : measured[i]) f = {std::nan(""), std::nan("")};
      continue;
    }
    for (std::size_t f = 0; f < 2; ++f) {
      measured[i][f][0] = r.filters[f].measured_uncal;
      const double rep = replay(jobs[i].kind, r.filters[f].steps, kFilters[f], cal);
      if (std::isfinite(r.filters[f].measured_cal_live)) {
        max_replay_diff = std::max(max_replay_diff, std::abs(rep - r.filters[f].measured_cal_live));
        measured[i][f][1] = r.filters[f].measured_cal_live;
      } else {
        measured[i][f][1] = rep;
      }
    }
  }
  auto err_pct = [&](std::size_t i, std::size_t f, std::size_t c) {
    return (measured[i][f][c] - results[i].truth) / results[i].truth * 100.0;
  };

  // CSV.
  if (!opt.out_csv.empty()) {
    std::FILE* csv = std::fopen(opt.out_csv.c_str(), "w");
    if (csv == nullptr) {
      fmt::print(stderr, "error: cannot write {}\n", opt.out_csv);
      return 1;
    }
    fmt::print(csv,
               "surface,filter,calibrated,kind,level,run,measured,true,error_pct,unit,seed,frames,"
               "stop_moving_frames,wrong_class_frames,start_x_cm,start_y_cm,start_yaw_deg\n");
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      const Job& j = jobs[i];
      const RunResult& r = results[i];
      if (!r.done) continue;
      const bool tr = is_translation(j.kind);
      const double scale = tr ? 100.0 : 180.0 / std::numbers::pi;
      for (std::size_t f = 0; f < 2; ++f)
        for (std::size_t c = 0; c < 2; ++c)
          fmt::print(csv, "{},{},{},{},{},{},{:.6f},{:.6f},{:.6f},{},{},{},{},{},{:.3f},{:.3f},{:.3f}\n",
                     surfaces[j.surface].name,
                     kFilterNames[f], c, kind_name(j.kind), j.level, j.run, measured[i][f][c] * scale,
                     r.truth * scale, err_pct(i, f, c), tr ? "cm" : "deg", j.seed, r.frames,
                     r.filters[f].stop_moving_frames, r.filters[f].wrong_class_frames, r.start.x_m * 100.0,
                     r.start.y_m * 100.0, r.start.yaw_rad * 180.0 / std::numbers::pi);
    }
    std::fclose(csv);
  }

  // Errors grouped: (surface, kind, level, filter, calibrated) -> error % list.
  std::map<std::tuple<std::size_t, Kind, int, std::size_t, std::size_t>, std::vector<double>> groups;
  std::map<std::tuple<std::size_t, std::size_t>, std::array<long long, 3>> frame_diag;  // moving, stop, wrong
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    if (!results[i].done) continue;
    const Job& j = jobs[i];
    for (std::size_t f = 0; f < 2; ++f) {
      for (std::size_t c = 0; c < 2; ++c) groups[{j.surface, j.kind, j.level, f, c}].push_back(err_pct(i, f, c));
      auto& d = frame_diag[{j.surface, f}];
      const double move_s = job_frames(j) - 2 * kStillS * kFrameRateHz - 1.0;
      d[0] += static_cast<long long>(move_s);
      d[1] += results[i].filters[f].stop_moving_frames;
      d[2] += results[i].filters[f].wrong_class_frames;
    }
  }
  auto st = [&](std::size_t s, Kind k, int level, std::size_t f, std::size_t c) {
    const auto it = groups.find({s, k, level, f, c});
    return it == groups.end() ? stats_of({}) : stats_of(it->second);
  };

  fmt::print("mvnav_bench_odometry: thesis Tables 7.1-7.4 in simulation\n");
  fmt::print("  camera: thesis rig (h 31 cm, d 100 cm, 35.5 x 27 deg, z_c 34 cm), 320x240, 10 fps, mpeg4 qpel\n");
  fmt::print("  runs: {} per cell; translation 100 cm at {} cm/s; rotation {} deg at 7 deg/s; still 0.5 s\n",
             opt.runs, fmt::format("{}", fmt::join(speeds, "/")), fmt::format("{}", fmt::join(angles, "/")));
  fmt::print("  surfaces: brick = brick.png at {:.1f} mm/texel; carpet; tile (glare peak {} levels); "
             "corridor = glossy; noise {} grey levels\n",
             opt.look.brick_texel_m * 1000.0, opt.look.glare_levels, opt.look.noise_levels);
  fmt::print("  error % = (measured - true)/true*100; std = sample standard deviation; MAE = mean |error %|\n");
  fmt::print("  calibrated on '{}' (mean filter): fw_bias {:.4f}  bw_bias {:.4f}  turn_bias {:.4f}\n",
             surfaces[0].name, cal.fw, cal.bw, cal.turn);
  fmt::print("  (median filter on '{}' would give: fw_bias {:.4f}  bw_bias {:.4f}  turn_bias {:.4f})\n",
             surfaces[0].name, cal_median.fw, cal_median.bw, cal_median.turn);
  fmt::print("  wall time {:.0f} s with {} threads; {} runs failed; replay vs live calibrated max diff {:.2e}\n\n",
             wall_s, opt.threads, failed, max_replay_diff);

  const std::array<const char*, 2> cal_names = {"uncalibrated (biases 1.0)", "calibrated"};
  if (opt.layout == "surface" || opt.layout == "both") {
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
  if (opt.layout == "thesis" || opt.layout == "both") {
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
  fmt::print("Frame classification while moving (all runs): STOP % | wrong motion %\n");
  for (const std::size_t s : order)
    for (std::size_t f = 0; f < 2; ++f) {
      const auto& d = frame_diag[{s, f}];
      const double moving = static_cast<double>(std::max(1LL, d[0]));
      fmt::print("  {:<18} {:<6}  {:6.2f} | {:6.2f}\n", surfaces[s].label, kFilterNames[f],
                 100.0 * static_cast<double>(d[1]) / moving, 100.0 * static_cast<double>(d[2]) / moving);
    }
  if (!opt.svg_dir.empty()) {
    std::vector<mvnav::bench::ErrorRecord> records;
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      if (!results[i].done) continue;
      for (std::size_t f = 0; f < 2; ++f)
        for (std::size_t c = 0; c < 2; ++c)
          records.push_back({surfaces[jobs[i].surface].label, kind_name(jobs[i].kind), jobs[i].level, kFilterNames[f],
                             c == 1, jobs[i].run, err_pct(i, f, c)});
    }
    try {
      const auto files = mvnav::bench::write_odometry_charts(opt.svg_dir, records);
      fmt::print(stderr, "wrote {} SVG figures to {}\n", files.size(), opt.svg_dir);
    } catch (const std::exception& e) {
      fmt::print(stderr, "error: {}\n", e.what());
      return 1;
    }
  }
  fmt::print(stderr, "done in {:.0f} s\n", wall_s);
  return failed == 0 ? 0 : 1;
}
