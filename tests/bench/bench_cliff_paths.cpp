// bench_cliff_paths: precipice detection on any path, without commanded motion (issue 18).
//
//   build/tests/bench/mvnav_bench_cliff_paths [--method planar|thesis] [--runs N] [--threads T]
//       [--quick] [--only edges|free] [--one KIND,V_CM_S,RADIUS_M,INCIDENCE_DEG,SEED]
//
// Edge runs (tests/support/cliff_scenario.hpp): the robot drives one constant (v, w) arc from
// rest; the edge line is met by the camera's foot point after 1.5 m of arc, its normal
// `incidence` off the heading there. Kinds: stairwell (1.5 m down), paper, 18 cm and 10 cm
// steps. Paths: straight (radius 0) head on and at 40 deg from either side; arcs of radius
// 1, 2, 3, 5 m turning left and right (head on at the crossing); speeds 5, 15, 25, 50 cm/s.
// Reported: PANIC or not, and the camera-foot-to-edge distance at the first PANIC (>= 15 cm
// wanted, >= 30 cm the goal).
// Edge-free runs on brick, carpet, tile (glare) and corridor: arcs (radius 1, 2, 5 m, both
// ways, 15 and 35 cm/s, 3 s), S-curves (radius 1.5 m, left then right, 25 cm/s), turns in
// place (+-30 deg/s), reversing (15 cm/s) and normal stops (15, 30, 50 cm/s to rest at 200,
// 300, 500 mm/s^2, straight and on a 2 m arc). Every PANIC there is false;
// WATCHING/WARNING raised there are reported as the margin (WARNING is one band from PANIC).
// Pipeline per frame: mvnav::sim (thesis camera, 320x240, 10 fps) -> MvEncoder (mpeg4) ->
// PlanarEstimator -> precipice_step(PrecipiceParams::planar()) (--method thesis:
// VOdometryEstimator -> the held-reference detector, mvnav-cliff --method thesis).
#include "cliff_scenario.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <numbers>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

namespace {

using mvnav::testing::Beyond;
using mvnav::testing::CliffMethod;
using mvnav::testing::CliffResult;
using mvnav::testing::CliffScenario;
constexpr double kDeg = std::numbers::pi / 180.0;

struct Job {
  std::string group;  ///< table row label
  std::string label;  ///< the run
  CliffScenario scenario;
  CliffResult result;
  std::string error;
};

std::uint64_t fnv1a(std::string_view s) {
  std::uint64_t h = 14695981039346656037ull;
  for (const char c : s) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  return h;
}

std::vector<double> split_numbers(std::string_view s) {
  std::vector<double> out;
  std::size_t start = 0;
  while (start <= s.size()) {
    const std::size_t comma = s.find(',', start);
    const std::size_t end = comma == std::string_view::npos ? s.size() : comma;
    out.push_back(std::stod(std::string(s.substr(start, end - start))));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

Beyond beyond_of(std::string_view s) {
  for (const Beyond b : {Beyond::kPaper, Beyond::kStairwell, Beyond::kStep18, Beyond::kStep10, Beyond::kVoid})
    if (s == mvnav::testing::to_string(b)) return b;
  throw std::invalid_argument(fmt::format("unknown edge kind '{}'", s));
}

CliffScenario edge_run(Beyond b, double v_cm_s, double radius_m, double incidence_deg, std::uint64_t seed,
                       CliffMethod m) {
  CliffScenario sc;
  sc.beyond = b;
  sc.v_m_s = v_cm_s / 100.0;
  sc.w_rad_s = radius_m == 0.0 ? 0.0 : sc.v_m_s / radius_m;  // negative radius: right turn
  sc.incidence_rad = incidence_deg * kDeg;
  sc.seed = seed;
  sc.method = m;
  return sc;
}

}  // namespace

int main(int argc, char** argv) {
  CliffMethod method = CliffMethod::kPlanar;
  int runs = 2, threads = 2;
  bool quick = false;
  std::string only, one;
  bool trace = false;
  std::string filter;
  mvnav::PrecipiceParams tuned = mvnav::PrecipiceParams::planar();
  bool tuned_given = false;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(fmt::format("{} needs a value", a));
      return argv[++i];
    };
    if (a == "--method") {
      const std::string v = value();
      method = v == "thesis" ? CliffMethod::kThesis : CliffMethod::kPlanar;
    } else if (a == "--runs") {
      runs = std::stoi(value());
    } else if (a == "--threads") {
      threads = std::max(1, std::stoi(value()));
    } else if (a == "--quick") {
      quick = true;
    } else if (a == "--only") {
      only = value();
    } else if (a == "--one") {
      one = value();
    } else if (a == "--trace") {
      trace = true;
    } else if (a == "--filter") {  // only the runs whose "group label" contains this
      filter = value();
    } else if (a == "--set") {  // NAME=VALUE of a PrecipiceParams field (tuning experiments)
      const std::string kv = value();
      const auto eq = kv.find('=');
      const std::string k = kv.substr(0, eq);
      const double x = std::stod(kv.substr(eq + 1));
      if (k == "smooth_floor_m") tuned.smooth_floor_m = x;
      else if (k == "recovery_floor_m") tuned.recovery_floor_m = x;
      else if (k == "patch_ratio") tuned.patch_ratio = x;
      else if (k == "max_decel_m_s2") tuned.max_decel_m_s2 = x;
      else if (k == "path_change_speed_ratio") tuned.path_change_speed_ratio = x;
      else if (k == "min_baseline_ratio") tuned.min_baseline_ratio = x;
      else throw std::invalid_argument(fmt::format("--set: unknown '{}'", k));
      tuned_given = true;
    } else {
      fmt::print(stderr, "usage: {} [--method planar|thesis] [--runs N] [--threads T] [--quick] [--only edges|free] "
                         "[--one KIND,V_CM_S,RADIUS_M,INCIDENCE_DEG,SEED]\n", argv[0]);
      return a == "--help" || a == "-h" ? 0 : 2;
    }
  }
  std::vector<Job> jobs;
  if (!one.empty()) {
    const auto comma = one.find(',');
    const auto nums = split_numbers(std::string_view(one).substr(comma + 1));
    if (nums.size() != 4) throw std::invalid_argument("--one KIND,V_CM_S,RADIUS_M,INCIDENCE_DEG,SEED");
    jobs.push_back({"one", one, edge_run(beyond_of(one.substr(0, comma)), nums[0], nums[1], nums[2],
                                         static_cast<std::uint64_t>(nums[3]), method), {}, {}});
    jobs.back().scenario.trace = trace;
  } else {
    const std::vector<double> speeds = quick ? std::vector<double>{5, 25, 50} : std::vector<double>{5, 15, 25, 50};
    const std::vector<std::pair<double, double>> paths = {{0, 0},  {0, 40},  {0, -40}, {1, 0},  {-1, 0},
                                                          {2, 0},  {-2, 0},  {3, 0},   {-3, 0}, {5, 0}, {-5, 0}};
    if (only.empty() || only == "edges")
      for (const Beyond b : {Beyond::kStairwell, Beyond::kPaper, Beyond::kStep18, Beyond::kStep10})
        for (const auto& [radius, inc] : paths)
          for (const double v : speeds)
            for (int r = 0; r < runs; ++r) {
              const std::string path = radius == 0.0 ? (inc == 0.0 ? "straight" : fmt::format("side {:+.0f}", inc))
                                                     : fmt::format("arc {:+.0f} m", radius);
              jobs.push_back({fmt::format("{} {}", mvnav::testing::to_string(b), path),
                              fmt::format("{} cm/s run {}", v, r),
                              edge_run(b, v, radius, inc, static_cast<std::uint64_t>(1000 + r * 31 + v), method), {}, {}});
            }
    if (only.empty() || only == "free") {
      const std::vector<std::string> floors = quick ? std::vector<std::string>{"brick", "tile"}
                                                    : std::vector<std::string>{"brick", "carpet", "tile", "corridor"};
      for (const auto& floor : floors)
        for (int r = 0; r < runs; ++r) {
          const auto seed = static_cast<std::uint64_t>(5000 + r * 101);
          auto add = [&](const std::string& group, const std::string& label, std::vector<mvnav::sim::Segment> segs) {
            CliffScenario sc;
            sc.surface = floor;
            sc.segments = std::move(segs);
            sc.seed = seed + fnv1a(floor + group + label) % 100000;  // independent of which runs are selected
            sc.method = method;
            jobs.push_back({fmt::format("{} {}", floor, group), label, sc, {}, {}});
          };
          for (const double radius : {1.0, -1.0, 2.0, -2.0, 5.0, -5.0})
            for (const double v : {0.15, 0.35}) add("arc", fmt::format("r {} v {}", radius, v), {{v, v / radius, 3.0}});
          add("s-curve", "r 1.5 v 0.25", {{0.25, 0.25 / 1.5, 2.0}, {0.25, -0.25 / 1.5, 2.0}, {0.25, 0.25 / 1.5, 1.0}});
          add("turn in place", "+30 deg/s", {{0.0, 30 * kDeg, 3.0}});
          add("turn in place", "-30 deg/s", {{0.0, -30 * kDeg, 3.0}});
          add("reverse", "15 cm/s", {{-0.15, 0.0, 2.0}});
          for (const double v : {0.15, 0.30, 0.50})
            for (const double a : {0.2, 0.3, 0.5}) {
              add("stop", fmt::format("{} m/s at {} m/s2", v, a), mvnav::testing::stop_segments(v, 0.0, 1.5, a));
              add("stop on arc", fmt::format("{} m/s at {} m/s2 r 2", v, a),
                  mvnav::testing::stop_segments(v, v / 2.0, 1.5, a));
            }
        }
    }
  }
  if (tuned_given)
    for (auto& j : jobs) j.scenario.precipice = tuned;
  if (!filter.empty()) {
    std::erase_if(jobs, [&](const Job& j) { return (j.group + " " + j.label).find(filter) == std::string::npos; });
    for (auto& j : jobs) j.scenario.trace = trace;
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::atomic<std::size_t> next{0};
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&] {
      for (std::size_t i = next++; i < jobs.size(); i = next++) {
        try {
          jobs[i].result = mvnav::testing::run_cliff_scenario(jobs[i].scenario);
        } catch (const std::exception& e) {
          jobs[i].error = e.what();
        }
      }
    });
  for (auto& th : pool) th.join();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  fmt::print("method: {}\n", method == CliffMethod::kPlanar ? "planar (PrecipiceParams::planar())" : "thesis (held-reference)");
  // Edge runs: per group, runs, PANICs, min/mean distance at PANIC, by speed.
  std::map<std::string, std::vector<const Job*>> groups;
  std::vector<std::string> order;
  for (const auto& j : jobs) {
    if (!groups.count(j.group)) order.push_back(j.group);
    groups[j.group].push_back(&j);
  }
  int edge_runs = 0, edge_missed = 0, edge_short = 0, free_runs = 0, free_false = 0, errors = 0;
  int free_warned = 0, free_warning_frames = 0, free_watched = 0;  // edge-free margin: how close to PANIC
  double edge_min = 1e9;
  fmt::print("{:<26} {:>5} {:>6} {:>9} {:>9}  {}\n", "group", "runs", "PANIC", "min cm", "mean cm",
             "per run (edge runs: cm at PANIC; edge-free: false PANIC frames and reasons)");
  for (const auto& g : order) {
    const auto& js = groups[g];
    int n = 0, p = 0;
    double mn = 1e9, sum = 0.0;
    std::string detail;
    for (const Job* j : js) {
      ++n;
      if (!j->error.empty()) {
        ++errors;
        detail += fmt::format(" [{}: error {}]", j->label, j->error);
        continue;
      }
      const bool edge = j->scenario.beyond != Beyond::kNone;
      if (j->result.panicked) ++p;
      if (edge) {
        ++edge_runs;
        if (!j->result.panicked) {
          ++edge_missed;
          detail += fmt::format(" [{}: MISSED]", j->label);
        } else {
          const double cm = j->result.panic_edge_m * 100.0;
          mn = std::min(mn, cm);
          sum += cm;
          edge_min = std::min(edge_min, cm);
          if (cm < 15.0) ++edge_short;
          detail += fmt::format(" {:.0f}({})", cm, j->scenario.v_m_s * 100);
          if (j->result.reason != mvnav::DangerReason::kEdge) detail += fmt::format("[{}]", mvnav::to_string(j->result.reason));
        }
      } else {
        ++free_runs;
        if (j->result.watching_frames > 0) ++free_watched;
        if (j->result.warning_frames > 0) {
          ++free_warned;
          free_warning_frames += j->result.warning_frames;
          detail += fmt::format(" <{}: WARNING {} frames>", j->label, j->result.warning_frames);
        }
        if (j->result.panicked) {
          ++free_false;
          std::string rs;
          for (const auto& [reason, count] : j->result.reasons) rs += fmt::format("{} {}x ", mvnav::to_string(reason), count);
          detail += fmt::format(" [{}: {} frames: {}at {:.1f} s]", j->label, j->result.panic_frames, rs,
                                j->result.panic_time_s);
        }
      }
    }
    const bool edge = js.front()->scenario.beyond != Beyond::kNone;
    fmt::print("{:<26} {:>5} {:>6} {:>9} {:>9} {}\n", g, n, p, edge && p > 0 ? fmt::format("{:.1f}", mn) : "-",
               edge && p > 0 ? fmt::format("{:.1f}", sum / p) : "-", detail);
  }
  fmt::print("edge runs: {} ({} missed, {} with PANIC < 15 cm from the edge, closest {:.1f} cm); edge-free runs: {} "
             "({} with a false PANIC); {} errors; wall {:.0f} s\n",
             edge_runs, edge_missed, edge_short, edge_runs > edge_missed ? edge_min : 0.0, free_runs, free_false, errors,
             wall);
  if (free_runs > 0)
    fmt::print("edge-free margin: {} runs raised WATCHING, {} raised WARNING ({} frames in all)\n", free_watched,
               free_warned, free_warning_frames);
  return 0;
}
