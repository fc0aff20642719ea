// bench_precipice: the thesis' precipice experiments (Chapter VII, Tables 7.5-7.7), re-run in
// simulation, plus a single stair step and edge-free runs (false alarms).
//
//   build/tests/bench/mvnav_bench_precipice [--runs N] [--quick] [--threads T] [--seed S]
//       [--out-csv FILE] [--latency-ms L] [--decel-mm-s2 A] [--start-cm D]
//       [--edge-surface brick] [--surfaces brick,carpet,tile,corridor] [--svg-dir DIR]
//
// Experiments (the robot is commanded forward at constant speed from the first frame; the
// detectors get PrecipiceContext::commanded_forward = true, like a live robot):
//  - head on: a straight floor edge at right angles to the heading, start_cm (150 cm) ahead
//    of the camera's foot point, at 5, 10, ..., 50 cm/s (Table 7.5);
//  - side: the edge turned 40 deg so that the robot meets it first on its left (edge normal
//    +40 deg) or right (-40 deg), at 15 cm/s (Tables 7.6/7.7; "Front" is the head-on run at
//    15 cm/s);
//  - each with three things beyond the edge: white paper at floor level (the thesis'
//    simulated precipice, Table 7.6), a stairwell (a lower floor 1.5 m down, same surface at
//    60 % brightness, Table 7.7) and a single stair step (18 cm down, 90 % brightness);
//  - N runs each (default 10), every run with its own seed (sensor noise 1.5 grey levels)
//    and a random position and heading on the floor surface (--edge-surface, default the
//    brick "lab" floor of bench_odometry);
//  - edge-free runs: 150 cm straight at every speed on every surface of the odometry bench
//    (brick, carpet, tile with glare, corridor), N runs each: every PANIC there is false.
// Pipeline per frame: mvnav::sim::Simulator (the thesis camera, 320x240 at 10 fps) ->
// mvnav::av::MvEncoder (mpeg4, quarter-pel) -> VOdometryEstimator (default parameters) ->
// three precipice detectors on the same field and step: the default (held reference,
// patch ratio 0.85, median), the thesis (PrecipiceParams::thesis()) and the slope trigger
// (PrecipiceParams::slope()).
// Distances: the perpendicular distance from the camera's foot point to the edge line
// (FrameTruth::edge_distance_m) of the frame on which PANIC was raised ("at PANIC"), and
// where the robot would come to rest ("standstill") under a stated stop model: the PANIC
// frame reaches the motors latency_ms later (default 150 ms: one frame period of capture
// and transfer at 10 fps plus 50 ms encode, decode, detect and command), then the robot
// brakes at decel_mm_s2 (default 300 mm/s^2, assumed Pioneer 2/3-DX firmware default
// TransDecel; an E_STOP ignores the limit and stops harder). Along the heading it travels
// v L + v^2 / (2 a); the perpendicular distance shrinks by that times cos(edge angle).
// Negative standstill = the camera's foot point would pass the edge (the camera is 34 cm
// ahead of the wheel axis, so the wheels are still 34 cm behind that point head on).
//
// Output: Table 7.5 layout (speed rows) per edge kind and method; Tables 7.6/7.7 layout
// (trial rows, Left/Front/Right, Avg, StdDev) per edge kind and method, at PANIC and at
// standstill; the edge-free table (false PANIC runs and frames per surface and speed, with
// the fail-safe reasons); the wall time.
#include "bench_charts.hpp"
#include "cliff_scenario.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/error.hpp"
#include "mvnav/io/output_target.hpp"
#include "mvnav/av/image_io.hpp"
#include "mvnav/av/mv_encoder.hpp"
#include "mvnav/camera.hpp"
#include "mvnav/precipice.hpp"
#include "mvnav/sim/procedural.hpp"
#include "mvnav/sim/simulator.hpp"
#include "mvnav/sim/surface.hpp"
#include "mvnav/sim/trajectory.hpp"
#include "mvnav/vodometry.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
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
#include <vector>

#ifndef MVNAV_SOURCE_DIR
#define MVNAV_SOURCE_DIR "."
#endif

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kFps = 10.0;
constexpr double kSideAngleRad = 40.0 * std::numbers::pi / 180.0;
constexpr double kSideSpeedMS = 0.15;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

struct SurfaceSpec {
  std::string name;
  std::shared_ptr<const mvnav::sim::Surface> surface;
  mvnav::sim::SensorParams sensor;
};

/// The odometry bench's surfaces (bench_odometry.cpp), same seeds and looks.
SurfaceSpec make_surface(const std::string& name) {
  const mvnav::testing::BenchFloor f = mvnav::testing::make_bench_floor(name);
  return {name, f.surface, f.sensor};
}

enum class Beyond : std::uint8_t { kNone, kPaper, kStairwell, kStep };
constexpr std::array<Beyond, 3> kEdgeKinds = {Beyond::kPaper, Beyond::kStairwell, Beyond::kStep};
const char* beyond_name(Beyond b) {
  switch (b) {
    case Beyond::kNone: return "none";
    case Beyond::kPaper: return "paper";
    case Beyond::kStairwell: return "stairwell";
    case Beyond::kStep: return "step18";
  }
  return "?";
}
const char* beyond_label(Beyond b) {
  switch (b) {
    case Beyond::kNone: return "no edge";
    case Beyond::kPaper: return "white paper beyond the edge (simulated precipice)";
    case Beyond::kStairwell: return "stairwell (lower floor 150 cm down)";
    case Beyond::kStep: return "single stair step (18 cm down)";
  }
  return "?";
}

enum class Approach : std::uint8_t { kFront, kLeft, kRight };
const char* approach_name(Approach a) {
  return a == Approach::kFront ? "front" : a == Approach::kLeft ? "left" : "right";
}

constexpr std::size_t kMethods = 3;
const std::array<const char*, kMethods> kMethodNames = {"default", "thesis", "slope"};
std::array<mvnav::PrecipiceParams, kMethods> method_params() {
  return {mvnav::PrecipiceParams{}, mvnav::PrecipiceParams::thesis(), mvnav::PrecipiceParams::slope()};
}

struct Job {
  Beyond beyond = Beyond::kNone;
  Approach approach = Approach::kFront;
  std::size_t surface = 0;
  int speed_cm_s = 0;
  int run = 0;
  std::uint64_t seed = 0;
};

struct MethodResult {
  bool panicked = false;
  double panic_edge_m = std::nan("");  ///< edge distance at the first PANIC
  double panic_time_s = std::nan("");
  mvnav::DangerReason reason = mvnav::DangerReason::kNone;  ///< of the first PANIC
  int panic_frames = 0;                                     ///< frames with PANIC
  std::map<mvnav::DangerReason, int> reasons;               ///< PANIC frames by reason
};

struct RunResult {
  bool done = false;
  std::string error;
  std::int64_t frames = 0;
  std::array<MethodResult, kMethods> methods{};
};

struct Options {
  int runs = 10;
  bool quick = false;
  int threads = 2;
  std::uint64_t seed = 1;
  std::string out_csv;
  double latency_s = 0.150;
  double decel_m_s2 = 0.300;
  double start_m = 1.50;
  std::string edge_surface = "brick";
  std::vector<std::string> surfaces = {"brick", "carpet", "tile", "corridor"};
  std::string trace;         ///< per-frame rows of every run and method (debugging)
  std::string only_beyond;   ///< run only this edge kind (none, paper, stairwell, step18)
  int only_speed = 0;        ///< run only this speed (0 = all)
  std::string svg_dir;       ///< write the figures (bench_charts.hpp) here
};

std::mutex g_trace_mutex;
std::FILE* g_trace = nullptr;

double edge_angle(Approach a) {
  return a == Approach::kFront ? 0.0 : a == Approach::kLeft ? kSideAngleRad : -kSideAngleRad;
}

RunResult run_one(const Job& job, const SurfaceSpec& surf, const Options& opt) {
  using namespace mvnav;
  RunResult result;
  std::mt19937_64 rng(job.seed);
  std::uniform_real_distribution<double> pos(0.0, 4.0), ang(-std::numbers::pi, std::numbers::pi);
  const double x0 = pos(rng), y0 = pos(rng), yaw0 = ang(rng);
  auto surface = mvnav::sim::make_moved_surface(surf.surface, x0, y0, yaw0);

  sim::SimParams sp;
  sp.sensor = surf.sensor;
  sp.frame_rate_hz = kFps;
  sp.seed = job.seed;
  const double v = job.speed_cm_s / 100.0;
  const double a = edge_angle(job.approach);
  double path_m = opt.start_m;
  if (job.beyond != Beyond::kNone) {
    sim::FloorEdge edge;
    edge.distance_m = opt.start_m;
    edge.angle_rad = a;
    if (job.beyond == Beyond::kPaper) {
      edge.kind = sim::EdgeKind::kPaper;
    } else {
      edge.kind = sim::EdgeKind::kDrop;
      edge.drop_m = job.beyond == Beyond::kStairwell ? 1.5 : 0.18;
      edge.lower_gain = job.beyond == Beyond::kStairwell ? 0.6f : 0.9f;
    }
    sp.scene.edge = edge;
    path_m = opt.start_m / std::cos(a);  // until the camera's foot point reaches the edge line
  }
  sim::Simulator simulator(sp, sim::Trajectory({sim::Segment{v, 0.0, path_m / v}}, 0.0, 0.0), surface);

  av::EncoderOptions eo;
  eo.codec = "mpeg4";
  eo.width_px = sp.scene.camera.width_px;
  eo.height_px = sp.scene.camera.height_px;
  eo.frame_rate_hz = kFps;
  av::MvEncoder encoder(eo);
  VOdometryEstimator odometry(sp.scene.camera);
  const auto params = method_params();
  std::array<PrecipiceState, kMethods> states{};
  const PrecipiceContext ctx{.commanded_forward = true};

  const std::int64_t n = simulator.frame_count();
  GrayImage image;
  for (std::int64_t frame = 0; frame < n; ++frame) {
    simulator.render(frame, image);
    const MotionField& field = encoder.encode(image.view());
    const OdometryStep step = odometry.estimate(field);
    const sim::FrameTruth truth = simulator.truth(frame);
    bool all = true;
    for (std::size_t m = 0; m < kMethods; ++m) {
      const PrecipiceReport r = precipice_step(states[m], field, step, odometry.lut(), params[m], ctx);
      if (g_trace) {
        std::string row = fmt::format("{},{},{},{},{},{},{:.1f},{},{},{:.2f},{:.2f}", beyond_name(job.beyond),
                                      approach_name(job.approach), job.speed_cm_s, job.run, kMethodNames[m], frame,
                                      truth.edge_distance_m.value_or(std::nan("")) * 100, to_string(step.motion),
                                      field.size(), step.forward_m * 1000, r.reference_step_m * 1000);
        for (const auto& b : r.bands) row += fmt::format(",{:.2f},{},{}", b.mean_step_m * 1000, b.valid_patches, b.invalid_run);
        row += fmt::format(",{},{}\n", to_string(r.state), to_string(r.reason));
        const std::lock_guard lock(g_trace_mutex);
        std::fputs(row.c_str(), g_trace);
      }
      MethodResult& mr = result.methods[m];
      if (r.panic) {
        ++mr.panic_frames;
        ++mr.reasons[r.reason];
        if (!mr.panicked) {
          mr.panicked = true;
          mr.panic_edge_m = truth.edge_distance_m.value_or(std::nan(""));
          mr.panic_time_s = truth.time_s;
          mr.reason = r.reason;
        }
      }
      all = all && mr.panicked;
    }
    result.frames = frame + 1;
    if (job.beyond != Beyond::kNone && all) break;  // every method has stopped the robot
  }
  encoder.finish();
  result.done = true;
  return result;
}

/// Distance left at standstill for a PANIC at `panic_m` (edge distance), speed v, edge angle a.
double standstill_m(double panic_m, double v, double a, const Options& o) {
  return panic_m - std::cos(a) * (v * o.latency_s + v * v / (2.0 * o.decel_m_s2));
}

struct Stats {
  int n = 0;
  double mean = std::nan(""), sd = std::nan(""), min = std::nan("");
};
Stats stats_of(const std::vector<double>& xs) {
  Stats s;
  s.n = static_cast<int>(xs.size());
  if (xs.empty()) return s;
  s.mean = 0.0;
  for (const double x : xs) s.mean += x;
  s.mean /= static_cast<double>(xs.size());
  s.min = *std::min_element(xs.begin(), xs.end());
  if (xs.size() > 1) {
    double ss = 0.0;
    for (const double x : xs) ss += (x - s.mean) * (x - s.mean);
    s.sd = std::sqrt(ss / static_cast<double>(xs.size() - 1));
  }
  return s;
}
std::string cell(double v, int w = 7) {
  if (!std::isfinite(v)) return fmt::format("{:>{}}", "-", w);
  return fmt::format("{:>{}.1f}", v, w);
}

void usage(const char* argv0) {
  fmt::print(
      "usage: {} [--runs N] [--quick] [--threads T] [--seed S] [--out-csv FILE]\n"
      "          [--latency-ms L] [--decel-mm-s2 A] [--start-cm D] [--edge-surface S] [--surfaces LIST]\n"
      "The thesis' precipice experiments (Tables 7.5-7.7) in simulation; see the source header.\n"
      "  --runs N          runs per speed / approach / edge kind / surface (default 10; --quick: 2)\n"
      "  --quick           subset: speeds 5,25,50 cm/s, 2 runs, edge-free on brick and tile only\n"
      "  --threads T       worker threads (default 2)\n"
      "  --seed S          base seed (default 1)\n"
      "  --out-csv FILE    one row per run and method\n"
      "  --latency-ms L    PANIC frame to motors, ms (default 150)\n"
      "  --decel-mm-s2 A   braking deceleration, mm/s^2 (default 300)\n"
      "  --start-cm D      edge distance at the start, cm (default 150)\n"
      "  --edge-surface S  floor for the edge runs (default brick)\n"
      "  --surfaces LIST   floors for the edge-free runs (default brick,carpet,tile,corridor)\n"
      "  --trace FILE      per-frame CSV of every run and method (bands, flags, state)\n"
      "  --only-beyond K   only edge kind K (none, paper, stairwell, step18); --only-speed S: only S cm/s\n"
      "  --svg-dir DIR     also write SVG figures (distance at PANIC / standstill per speed and per approach,\n"
      "                    per edge kind and method; thesis Figs 7.15-7.19) into DIR (must exist)\n",
      argv0);
}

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

std::optional<Options> parse(int argc, char** argv) {
  Options o;
  bool runs_given = false, surfaces_given = false;
  auto value = [&](int& i, std::string_view flag) -> std::string {
    if (i + 1 >= argc) throw std::invalid_argument(fmt::format("{} needs a value", flag));
    return argv[++i];
  };
  auto number = [](const std::string& s, std::string_view flag, double lo, double hi) {
    std::size_t pos = 0;
    double v = 0.0;
    try {
      v = std::stod(s, &pos);
    } catch (const std::exception&) {
      pos = 0;
    }
    if (pos == 0 || pos != s.size() || !(v >= lo && v <= hi))
      throw std::invalid_argument(fmt::format("{}: expected a number in {}..{}, got '{}'", flag, lo, hi, s));
    return v;
  };
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "-h" || a == "--help") {
      usage(argv[0]);
      return std::nullopt;
    } else if (a == "--runs") {
      o.runs = static_cast<int>(number(value(i, a), a, 1, 1000));
      runs_given = true;
    } else if (a == "--quick") {
      o.quick = true;
    } else if (a == "--threads") {
      o.threads = static_cast<int>(number(value(i, a), a, 1, 64));
    } else if (a == "--seed") {
      o.seed = static_cast<std::uint64_t>(number(value(i, a), a, 0, 1e9));
    } else if (a == "--out-csv") {
      o.out_csv = value(i, a);
    } else if (a == "--latency-ms") {
      o.latency_s = number(value(i, a), a, 0, 5000) / 1000.0;
    } else if (a == "--decel-mm-s2") {
      o.decel_m_s2 = number(value(i, a), a, 10, 10000) / 1000.0;
    } else if (a == "--start-cm") {
      o.start_m = number(value(i, a), a, 60, 1000) / 100.0;
    } else if (a == "--edge-surface") {
      o.edge_surface = value(i, a);
    } else if (a == "--trace") {
      o.trace = value(i, a);
    } else if (a == "--only-beyond") {
      o.only_beyond = value(i, a);
    } else if (a == "--only-speed") {
      o.only_speed = static_cast<int>(number(value(i, a), a, 1, 100));
    } else if (a == "--svg-dir") {
      o.svg_dir = value(i, a);
    } else if (a == "--surfaces") {
      o.surfaces = split_commas(value(i, a));
      surfaces_given = true;
      if (o.surfaces.empty()) throw std::invalid_argument("--surfaces: empty list");
    } else {
      throw std::invalid_argument(fmt::format("unknown argument '{}' (see --help)", a));
    }
  }
  if (o.quick && !runs_given) o.runs = 2;
  if (o.quick && !surfaces_given) o.surfaces = {"brick", "tile"};
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  try {
    auto p = parse(argc, argv);
    if (!p) return 0;
    opt = *p;
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  }
  if (!opt.svg_dir.empty() && !std::filesystem::is_directory(opt.svg_dir)) {
    fmt::print(stderr, "error: --svg-dir '{}' is not an existing directory\n", opt.svg_dir);
    return 2;
  }
  mvnav::av::set_ffmpeg_log_quiet(true);
  const auto t0 = Clock::now();

  std::vector<SurfaceSpec> surfaces;
  std::size_t edge_surface = 0;
  try {
    surfaces.push_back(make_surface(opt.edge_surface));
    for (const auto& s : opt.surfaces)
      if (s != opt.edge_surface) surfaces.push_back(make_surface(s));
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  }
  auto surface_index = [&](const std::string& name) {
    for (std::size_t i = 0; i < surfaces.size(); ++i)
      if (surfaces[i].name == name) return i;
    return std::size_t{0};
  };

  const std::vector<int> speeds =
      opt.quick ? std::vector<int>{5, 25, 50} : std::vector<int>{5, 10, 15, 20, 25, 30, 35, 40, 45, 50};
  std::vector<Job> jobs;
  auto add = [&](Beyond b, Approach a, std::size_t s, int speed) {
    if (!opt.only_beyond.empty() && opt.only_beyond != beyond_name(b)) return;
    if (opt.only_speed != 0 && opt.only_speed != speed) return;
    for (int r = 0; r < opt.runs; ++r) {
      Job j{b, a, s, speed, r, 0};
      std::uint64_t h = mix(opt.seed);
      for (const char c : surfaces[s].name) h = mix(h ^ static_cast<unsigned char>(c));
      for (const std::uint64_t part : {static_cast<std::uint64_t>(b), static_cast<std::uint64_t>(a),
                                       static_cast<std::uint64_t>(speed), static_cast<std::uint64_t>(r)})
        h = mix(h ^ part);
      j.seed = h;
      jobs.push_back(j);
    }
  };
  for (const Beyond b : kEdgeKinds) {
    for (const int s : speeds) add(b, Approach::kFront, edge_surface, s);
    if (std::find(speeds.begin(), speeds.end(), 15) == speeds.end()) add(b, Approach::kFront, edge_surface, 15);
    add(b, Approach::kLeft, edge_surface, 15);
    add(b, Approach::kRight, edge_surface, 15);
  }
  for (const auto& name : opt.surfaces)
    for (const int s : speeds) add(Beyond::kNone, Approach::kFront, surface_index(name), s);

  auto job_frames = [&](const Job& j) {
    const double path = j.beyond == Beyond::kNone ? opt.start_m : opt.start_m / std::cos(edge_angle(j.approach));
    return std::floor(path / (j.speed_cm_s / 100.0) * kFps) + 1.0;
  };
  double total = 0.0;
  for (const auto& j : jobs) total += job_frames(j);
  fmt::print(stderr, "{} runs, <= {:.0f} frames, {} threads\n", jobs.size(), total, opt.threads);

  if (!opt.trace.empty()) {
    g_trace = std::fopen(opt.trace.c_str(), "w");
    if (!g_trace) {
      fmt::print(stderr, "error: cannot write {}\n", opt.trace);
      return 4;
    }
    std::fputs("beyond,approach,speed,run,method,frame,edge_cm,motion,vectors,odo_step_mm,ref_mm,watch_mm,watch_valid,"
               "watch_run,warn_mm,warn_valid,warn_run,panic_mm,panic_valid,panic_run,state,reason\n",
               g_trace);
  }
  std::vector<RunResult> results(jobs.size());
  {
    std::vector<std::size_t> order(jobs.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(),
              [&](std::size_t x, std::size_t y) { return job_frames(jobs[x]) > job_frames(jobs[y]); });
    std::atomic<std::size_t> next{0};
    std::mutex mu;
    double done_frames = 0.0, next_report = 0.0;
    std::size_t done_runs = 0;
    auto worker = [&]() {
      for (;;) {
        const std::size_t k = next.fetch_add(1);
        if (k >= order.size()) return;
        const Job& job = jobs[order[k]];
        RunResult r;
        try {
          r = run_one(job, surfaces[job.surface], opt);
        } catch (const std::exception& e) {
          r.error = e.what();
        }
        const std::lock_guard lock(mu);
        if (!r.error.empty())
          fmt::print(stderr, "run failed ({} {} {} {} #{}): {}\n", beyond_name(job.beyond),
                     approach_name(job.approach), surfaces[job.surface].name, job.speed_cm_s, job.run, r.error);
        results[order[k]] = std::move(r);
        done_frames += job_frames(job);
        ++done_runs;
        if (done_frames >= next_report || done_runs == jobs.size()) {
          const double el = seconds_since(t0), f = done_frames / total;
          fmt::print(stderr, "[{:4}/{}] {:5.1f}% of frames, {:6.0f} s elapsed, ~{:.0f} s left\n", done_runs,
                     jobs.size(), 100.0 * f, el, f > 0 ? el * (1.0 - f) / f : 0.0);
          next_report = done_frames + total / 20.0;
        }
      }
    };
    std::vector<std::thread> pool;
    for (int t = 0; t < opt.threads; ++t) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
  }
  const double wall_s = seconds_since(t0);
  if (g_trace) std::fclose(g_trace);
  int failed = 0;
  for (const auto& r : results) failed += r.done ? 0 : 1;

  fmt::print("# bench_precipice: thesis Tables 7.5-7.7 in simulation (320x240, 10 fps, mpeg4, surface '{}')\n",
             opt.edge_surface);
  fmt::print("# runs {}, seed {}, start {:.0f} cm, stop model: latency {:.0f} ms, deceleration {:.0f} mm/s^2\n",
             opt.runs, opt.seed, opt.start_m * 100, opt.latency_s * 1000, opt.decel_m_s2 * 1000);
  fmt::print("# distances: camera foot point to the edge line, cm. 'at PANIC' = frame of the first PANIC;\n"
             "# 'standstill' = after latency and braking. n = runs with PANIC / runs. edge/fs = first PANIC\n"
             "# raised by the band state machine / by a fail-safe reason (too few vectors, ...).\n\n");

  auto select = [&](Beyond b, Approach a, int speed) {
    std::vector<std::size_t> idx;
    for (std::size_t i = 0; i < jobs.size(); ++i)
      if (jobs[i].beyond == b && jobs[i].approach == a && jobs[i].speed_cm_s == speed && results[i].done)
        idx.push_back(i);
    return idx;
  };
  bool target_met = true;
  // Table 7.5 layout.
  for (const Beyond b : kEdgeKinds) {
    for (std::size_t m = 0; m < kMethods; ++m) {
      fmt::print("Table 7.5 layout: precipice detection by speed, head on, {}; method {}\n", beyond_label(b),
                 kMethodNames[m]);
      fmt::print("{:>6} {:>6} {:>8} {:>8} {:>8} {:>8} {:>8} {:>7} {:>5}\n", "speed", "n", "PANICat", "min",
                 "stopAt", "min", "sd", "edge/fs", "fps");
      for (const int s : speeds) {
        std::vector<double> at, stop;
        int edge_first = 0, fs_first = 0;
        const auto idx = select(b, Approach::kFront, s);
        for (const auto i : idx) {
          const auto& mr = results[i].methods[m];
          if (!mr.panicked) continue;
          at.push_back(mr.panic_edge_m * 100);
          stop.push_back(standstill_m(mr.panic_edge_m, s / 100.0, 0.0, opt) * 100);
          (mr.reason == mvnav::DangerReason::kEdge ? edge_first : fs_first)++;
        }
        const auto sa = stats_of(at), ss = stats_of(stop);
        if (m == 0 && (sa.n < static_cast<int>(idx.size()) || !(sa.min >= 15.0))) target_met = false;
        fmt::print("{:>6} {:>3}/{:<2} {} {} {} {} {} {:>3}/{:<3} {:>5.1f}\n", s, sa.n, idx.size(), cell(sa.mean, 8),
                   cell(sa.min, 8), cell(ss.mean, 8), cell(ss.min, 8), cell(ss.sd, 8), edge_first, fs_first, kFps);
      }
      fmt::print("\n");
    }
  }
  // Tables 7.6 / 7.7 layout.
  for (const Beyond b : kEdgeKinds) {
    for (std::size_t m = 0; m < kMethods; ++m) {
      for (const bool standstill : {false, true}) {
        fmt::print("Table 7.6/7.7 layout: {} ({}), 15 cm/s, edge at 40 deg for Left/Right; method {}\n",
                   beyond_label(b), standstill ? "standstill" : "at PANIC", kMethodNames[m]);
        fmt::print("{:>7} {:>8} {:>8} {:>8}\n", "Trial #", "Left", "Front", "Right");
        std::array<std::vector<double>, 3> cols;
        std::array<std::vector<std::size_t>, 3> idx{select(b, Approach::kLeft, 15), select(b, Approach::kFront, 15),
                                                     select(b, Approach::kRight, 15)};
        for (int r = 0; r < opt.runs; ++r) {
          std::string line = fmt::format("{:>7}", r + 1);
          for (std::size_t c = 0; c < 3; ++c) {
            const Approach ap = c == 0 ? Approach::kLeft : c == 1 ? Approach::kFront : Approach::kRight;
            double v = std::nan("");
            for (const auto i : idx[c])
              if (jobs[i].run == r && results[i].methods[m].panicked) {
                const double at = results[i].methods[m].panic_edge_m;
                v = (standstill ? standstill_m(at, kSideSpeedMS, edge_angle(ap), opt) : at) * 100;
              }
            if (std::isfinite(v)) cols[c].push_back(v);
            else if (m == 0 && c != 1) target_met = false;
            line += ' ';  // (not " " + string: GCC 12 warns -Wrestrict on that at -O2)
            line += std::isfinite(v) ? cell(v, 8) : fmt::format("{:>8}", "miss");
          }
          fmt::print("{}\n", line);
        }
        std::string avg = fmt::format("{:>7}", "Avg"), sd = fmt::format("{:>7}", "StdDev"),
                    mn = fmt::format("{:>7}", "Min");
        for (std::size_t c = 0; c < 3; ++c) {
          const auto st = stats_of(cols[c]);
          (avg += ' ') += cell(st.mean, 8);
          (sd += ' ') += cell(st.sd, 8);
          (mn += ' ') += cell(st.min, 8);
          if (m == 0 && !standstill && !(st.min >= 15.0)) target_met = false;
        }
        fmt::print("{}\n{}\n{}\n\n", avg, sd, mn);
      }
    }
  }
  // Edge-free runs.
  int false_default = 0;
  for (std::size_t m = 0; m < kMethods; ++m) {
    fmt::print("Edge-free runs (150 cm straight): runs with a false PANIC / runs (false PANIC frames); method {}\n",
               kMethodNames[m]);
    std::string head = fmt::format("{:>10}", "surface");
    for (const int s : speeds) head += fmt::format(" {:>9}", fmt::format("{}cm/s", s));
    fmt::print("{}\n", head);
    std::map<mvnav::DangerReason, int> reasons;
    for (const auto& name : opt.surfaces) {
      std::string line = fmt::format("{:>10}", name);
      for (const int s : speeds) {
        int runs = 0, bad = 0, frames = 0;
        for (std::size_t i = 0; i < jobs.size(); ++i) {
          if (jobs[i].beyond != Beyond::kNone || surfaces[jobs[i].surface].name != name ||
              jobs[i].speed_cm_s != s || !results[i].done)
            continue;
          ++runs;
          const auto& mr = results[i].methods[m];
          if (mr.panicked) ++bad;
          frames += mr.panic_frames;
          for (const auto& [reason, count] : mr.reasons) reasons[reason] += count;
        }
        if (m == 0) false_default += bad;
        line += fmt::format(" {:>9}", fmt::format("{}/{}({})", bad, runs, frames));
      }
      fmt::print("{}\n", line);
    }
    std::string rs = "false PANIC frames by reason:";
    if (reasons.empty()) rs += " none";
    for (const auto& [reason, count] : reasons) rs += fmt::format(" {} {};", mvnav::to_string(reason), count);
    fmt::print("{}\n\n", rs);
  }
  if (false_default > 0) target_met = false;

  if (!opt.out_csv.empty()) {
    std::string csv;
    auto f = std::back_inserter(csv);
    fmt::format_to(f, "beyond,approach,surface,speed_cm_s,run,seed,method,frames,panic,panic_reason,panic_edge_cm,"
                  "standstill_cm,panic_time_s,panic_frames\n");
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      const Job& j = jobs[i];
      for (std::size_t m = 0; m < kMethods; ++m) {
        const auto& mr = results[i].methods[m];
        const double st = mr.panicked && std::isfinite(mr.panic_edge_m)
                              ? standstill_m(mr.panic_edge_m, j.speed_cm_s / 100.0, edge_angle(j.approach), opt) * 100
                              : std::nan("");
        fmt::format_to(f, "{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", beyond_name(j.beyond), approach_name(j.approach),
                   surfaces[j.surface].name, j.speed_cm_s, j.run, j.seed, kMethodNames[m], results[i].frames,
                   mr.panicked ? 1 : 0, mvnav::to_string(mr.reason),
                   std::isfinite(mr.panic_edge_m) ? fmt::format("{:.2f}", mr.panic_edge_m * 100) : "",
                   std::isfinite(st) ? fmt::format("{:.2f}", st) : "",
                   std::isfinite(mr.panic_time_s) ? fmt::format("{:.2f}", mr.panic_time_s) : "", mr.panic_frames);
      }
    }
    try {
      mvnav::io::write_whole_file(opt.out_csv, csv.data(), csv.size());
    } catch (const mvnav::Error& e) {
      fmt::print(stderr, "error: {}\n", e.what());
      return 4;
    }
  }
  if (!opt.svg_dir.empty()) {
    std::vector<mvnav::bench::StopRecord> recs;
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      const Job& j = jobs[i];
      if (j.beyond == Beyond::kNone || !results[i].done) continue;
      for (std::size_t m = 0; m < kMethods; ++m) {
        const auto& mr = results[i].methods[m];
        mvnav::bench::StopRecord r;
        r.edge = beyond_name(j.beyond);
        r.method = kMethodNames[m];
        r.approach = approach_name(j.approach);
        r.speed_cm_s = j.speed_cm_s;
        r.panicked = mr.panicked && std::isfinite(mr.panic_edge_m);
        r.panic_cm = mr.panic_edge_m * 100;
        r.standstill_cm = standstill_m(mr.panic_edge_m, j.speed_cm_s / 100.0, edge_angle(j.approach), opt) * 100;
        recs.push_back(r);
      }
    }
    try {
      for (const auto& path : mvnav::bench::write_precipice_charts(opt.svg_dir, recs))
        fmt::print(stderr, "wrote {}\n", path);
    } catch (const std::exception& e) {
      fmt::print(stderr, "error: {}\n", e.what());
      return 4;
    }
  }
  fmt::print("# target (default method: every approach PANICs with the camera >= 15 cm from the edge, no false\n"
             "# PANIC on edge-free runs): {}\n", target_met ? "MET" : "NOT MET");
  fmt::print("# {} runs ({} failed) in {:.0f} s wall\n", jobs.size(), failed, wall_s);
  return failed > 0 ? 1 : 0;
}
