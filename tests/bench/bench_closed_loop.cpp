// bench_closed_loop: Table 7.5 (precipice detection by speed) re-run CLOSED LOOP in
// simulation: the simulated Pioneer 2AT obeys the stop the detector sends over the serial
// protocol, and every frame is rendered from the robot's true pose (tests/support/
// closed_loop.hpp has the whole model: controller, latency, braking).
//
//   build/tests/bench/mvnav_bench_closed_loop [--runs N] [--speeds 5,10,...] [--edges LIST]
//       [--threads T] [--latency-ms L] [--stop stop|estop|auto] [--start-cm D] [--seed S]
//       [--out FILE|-] [--trace FILE] [--method planar|thesis] [--radius-m R] [--observe-stop-s S]
//
// --method: the odometry and detector (planar = the planar estimate with
// PrecipiceParams::planar(), mvnav-cliff's default; thesis = the thesis classifier with the
// held-reference detector, this bench's results before 2026-12-18). --radius-m R (signed, CCW
// positive; 0 = straight): the Pioneer is driven with v and w = v / R, and the edge is placed
// perpendicular to the heading where the rotation centre has driven start_cm (+ run cm) along
// that arc from rest (the same 300 mm/s^2 and 100 deg/s^2 ramps as the robot), so it is met
// head on at the end of a curved approach. --observe-stop-s S: edge-free runs keep processing
// frames through the normal stop until the robot has rested S s (every PANIC then is false).
//
// Per edge kind (default stairwell, paper, step18) and speed (default 5, 10, ..., 50 cm/s),
// N runs (default 10): run r has its own seed (floor patch, sensor noise) and starts
// start_cm + r cm from the edge (default 150 cm; the offsets spread the frame phase).
// The robot stands still 0.5 s, then ramps to the speed at 300 mm/s^2.
// Reported: camera-foot-point-to-edge distance at the PANIC frame's capture and at
// standstill (the thesis measured from the robot's front: "Stop at"), the body's front at
// standstill, runs that crossed the edge, the fail-safe reasons, processing time per frame.
// The thesis' Table 7.5 column is printed alongside. Results go to
// tests/bench/results/closed_loop_<date>.txt by default (--out - prints only).
#include "closed_loop.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/error.hpp"
#include "mvnav/io/output_target.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#ifndef MVNAV_SOURCE_DIR
#define MVNAV_SOURCE_DIR "."
#endif

namespace {

using mvnav::loop::ClosedLoopConfig;
using mvnav::loop::ClosedLoopResult;
using mvnav::loop::EdgeScenario;

struct Options {
  int runs = 10;
  std::vector<int> speeds = {5, 10, 15, 20, 25, 30, 35, 40, 45, 50};
  std::vector<EdgeScenario> edges = {EdgeScenario::kStairwell, EdgeScenario::kPaper, EdgeScenario::kStep};
  int threads = 2;
  double latency_s = 0.150;
  mvnav::loop::StopCommand stop = mvnav::loop::StopCommand::kStop;
  double start_m = 1.50;
  std::uint64_t seed = 1;
  std::string out;  ///< empty = results/closed_loop_<date>.txt, "-" = stdout only
  std::string trace;
  bool planar = true;
  double radius_m = 0.0;
  double observe_stop_s = 0.0;
};


struct Job {
  EdgeScenario edge = EdgeScenario::kStairwell;
  int speed_cm_s = 0;
  int run = 0;
};

struct Outcome {
  bool done = false;
  std::string error;
  ClosedLoopResult r;
};

/// Thesis Table 7.5 "Stop at (cm)" (white paper, measured from the robot's front).
double thesis_stop_cm(int speed) {
  static const std::map<int, double> t = {{5, 56.0},  {10, 51.5}, {15, 48.7}, {20, 46.0}, {25, 43.0},
                                          {30, 41.0}, {35, 32.0}, {40, 35.0}, {45, 28.5}, {50, 19.3}};
  const auto it = t.find(speed);
  return it == t.end() ? std::nan("") : it->second;
}

std::vector<std::string> split(std::string_view s) {
  std::vector<std::string> out;
  std::size_t a = 0;
  while (a <= s.size()) {
    const std::size_t c = s.find(',', a);
    const std::size_t e = c == std::string_view::npos ? s.size() : c;
    if (e > a) out.emplace_back(s.substr(a, e - a));
    if (c == std::string_view::npos) break;
    a = c + 1;
  }
  return out;
}

void usage() {
  std::puts(
      "usage: mvnav_bench_closed_loop [--runs N] [--speeds LIST] [--edges LIST] [--threads T]\n"
      "           [--latency-ms L] [--stop stop|estop|auto] [--start-cm D] [--seed S] [--out FILE|-]\n"
      "           [--trace FILE]\n"
      "Table 7.5 re-run closed loop (simulated Pioneer 2AT, serial protocol, frames rendered from the\n"
      "robot's true pose). Defaults: 10 runs, speeds 5..50 cm/s step 5, edges stairwell,paper,step18,\n"
      "2 threads, 150 ms capture-to-stop latency, --stop stop (STOP, 300 mm/s^2; estop = E_STOP; auto =\n"
      "E_STOP only when STOP's braking distance exceeds the camera's nearest view less 10 cm), start\n"
      "150 cm (+ run cm) from the edge; results to tests/bench/results/closed_loop_<date>.txt\n"
      "(--out FILE elsewhere, --out - not at all).");
}

std::optional<Options> parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(fmt::format("{} needs a value", a));
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      usage();
      return std::nullopt;
    } else if (a == "--runs") {
      o.runs = std::stoi(value());
    } else if (a == "--speeds") {
      o.speeds.clear();
      for (const auto& s : split(value())) o.speeds.push_back(std::stoi(s));
    } else if (a == "--edges") {
      o.edges.clear();
      for (const auto& s : split(value())) {
        if (s == "stairwell") o.edges.push_back(EdgeScenario::kStairwell);
        else if (s == "paper") o.edges.push_back(EdgeScenario::kPaper);
        else if (s == "step18") o.edges.push_back(EdgeScenario::kStep);
        else if (s == "none") o.edges.push_back(EdgeScenario::kNone);
        else throw std::invalid_argument(fmt::format("--edges: unknown '{}' (stairwell, paper, step18, none)", s));
      }
    } else if (a == "--threads") {
      o.threads = std::stoi(value());
    } else if (a == "--latency-ms") {
      o.latency_s = std::stod(value()) / 1000.0;
    } else if (a == "--stop") {
      const std::string v = value();
      if (v == "stop") o.stop = mvnav::loop::StopCommand::kStop;
      else if (v == "estop") o.stop = mvnav::loop::StopCommand::kEStop;
      else if (v == "auto") o.stop = mvnav::loop::StopCommand::kAuto;
      else throw std::invalid_argument(fmt::format("--stop {}: expected stop, estop or auto", v));
    } else if (a == "--start-cm") {
      o.start_m = std::stod(value()) / 100.0;
    } else if (a == "--seed") {
      o.seed = std::stoull(value());
    } else if (a == "--out") {
      o.out = value();
    } else if (a == "--trace") {
      o.trace = value();
    } else if (a == "--method") {
      const std::string v = value();
      if (v != "planar" && v != "thesis") throw std::invalid_argument("--method: expected planar or thesis");
      o.planar = v == "planar";
    } else if (a == "--radius-m") {
      o.radius_m = std::stod(value());
    } else if (a == "--observe-stop-s") {
      o.observe_stop_s = std::stod(value());
    } else {
      throw std::invalid_argument(fmt::format("unknown argument '{}' (see --help)", a));
    }
  }
  if (o.runs < 1 || o.threads < 1 || o.speeds.empty() || o.edges.empty())
    throw std::invalid_argument("--runs, --threads must be >= 1; --speeds and --edges must not be empty");
  for (const int s : o.speeds)
    if (s <= 0 || s > 120) throw std::invalid_argument(fmt::format("--speeds: {} cm/s is out of (0, 120]", s));
  return o;
}

struct Stats {
  int n = 0;
  double mean = std::nan(""), sd = std::nan(""), min = std::nan(""), max = std::nan("");
};
Stats stats_of(const std::vector<double>& xs) {
  Stats s;
  s.n = static_cast<int>(xs.size());
  if (xs.empty()) return s;
  s.mean = 0.0;
  for (const double x : xs) s.mean += x;
  s.mean /= static_cast<double>(xs.size());
  s.min = *std::min_element(xs.begin(), xs.end());
  s.max = *std::max_element(xs.begin(), xs.end());
  if (xs.size() > 1) {
    double ss = 0.0;
    for (const double x : xs) ss += (x - s.mean) * (x - s.mean);
    s.sd = std::sqrt(ss / static_cast<double>(xs.size() - 1));
  }
  return s;
}
std::string cell(double v, int w = 7) {
  return std::isfinite(v) ? fmt::format("{:>{}.1f}", v, w) : fmt::format("{:>{}}", "-", w);
}

std::string today() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d", std::localtime(&t));
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  mvnav::av::set_ffmpeg_log_quiet(true);
  Options opt;
  try {
    auto o = parse(argc, argv);
    if (!o) return 0;
    opt = *o;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mvnav_bench_closed_loop: %s\n", e.what());
    return 2;
  }

  std::vector<Job> jobs;
  for (const EdgeScenario e : opt.edges)
    for (const int s : opt.speeds)
      for (int r = 0; r < opt.runs; ++r) jobs.push_back({e, s, r});
  // Slow runs (many frames) first, so the threads finish together.
  std::vector<std::size_t> order(jobs.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return jobs[a].speed_cm_s < jobs[b].speed_cm_s; });

  std::FILE* trace = nullptr;
  if (!opt.trace.empty()) {
    trace = std::fopen(opt.trace.c_str(), "w");
    if (!trace) {
      std::fprintf(stderr, "mvnav_bench_closed_loop: --trace '%s': cannot write\n", opt.trace.c_str());
      return 4;
    }
    std::fputs("edge,speed_cm_s,run,frame,time_s,x_cm,true_vel_cm_s,sip_vel_cm_s,cmd_vel_cm_s,camera_edge_cm,state,"
               "panic,reason,processing_ms\n",
               trace);
  }
  std::mutex trace_mutex, print_mutex;
  std::vector<Outcome> outcomes(jobs.size());
  std::atomic<std::size_t> next{0}, finished{0};
  const auto t_start = std::chrono::steady_clock::now();
  const auto worker = [&] {
    while (true) {
      const std::size_t k = next.fetch_add(1);
      if (k >= order.size()) return;
      const std::size_t i = order[k];
      const Job& job = jobs[i];
      ClosedLoopConfig c;
      c.speed_m_s = job.speed_cm_s / 100.0;
      c.edge = job.edge;
      c.edge_distance_m = opt.start_m + 0.01 * job.run;
      c.edge_free_distance_m = opt.start_m;
      c.latency_s = opt.latency_s;
      c.stop_command = opt.stop;
      c.planar = opt.planar;
      c.precipice = opt.planar ? mvnav::PrecipiceParams::planar() : mvnav::PrecipiceParams{};
      c.observe_stop_s = opt.observe_stop_s;
      if (opt.radius_m != 0.0) {
        c.turn_rad_s = c.speed_m_s / opt.radius_m;
        if (job.edge != EdgeScenario::kNone) mvnav::loop::place_arc_edge(c, opt.start_m + 0.01 * job.run);
      }
      const std::uint64_t speed_key = static_cast<std::uint64_t>(job.speed_cm_s);
      const std::uint64_t run_key = static_cast<std::uint64_t>(job.run);
      const std::uint64_t edge_key = static_cast<std::uint64_t>(job.edge);
      c.seed = opt.seed * std::uint64_t{1000003} + speed_key * std::uint64_t{101} + run_key * std::uint64_t{7919} +
               edge_key;
      c.record_frames = trace != nullptr;
      Outcome& out = outcomes[i];
      try {
        out.r = mvnav::loop::run_closed_loop(c);
        out.done = true;
      } catch (const std::exception& e) {
        out.error = e.what();
      }
      if (trace && out.done) {
        std::string rows;
        for (const auto& f : out.r.frames_log)
          rows += fmt::format("{},{},{},{},{:.3f},{:.2f},{:.2f},{:.2f},{:.2f},{:.2f},{},{},{},{:.2f}\n",
                              mvnav::loop::to_string(job.edge), job.speed_cm_s, job.run, f.frame, f.time_s,
                              f.true_pose.x_m * 100, f.true_vel_m_s * 100, f.sip_vel_m_s * 100,
                              f.commanded_vel_m_s * 100, f.camera_edge_m * 100, mvnav::to_string(f.state),
                              f.panic ? 1 : 0, mvnav::to_string(f.reason), f.processing_ms);
        const std::lock_guard lock(trace_mutex);
        std::fputs(rows.c_str(), trace);
      }
      const std::size_t done = finished.fetch_add(1) + 1;
      const std::lock_guard lock(print_mutex);
      std::fprintf(stderr, "\r%zu/%zu runs", done, jobs.size());
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < opt.threads; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  std::fprintf(stderr, "\n");
  if (trace) std::fclose(trace);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();

  std::string text;
  const auto out = [&](const std::string& s) { text += s; };
  out(fmt::format(
      "Closed-loop precipice detection by speed (Table 7.5 layout), simulated Pioneer 2AT\n"
      "Model: thesis camera 320x240 at 10 fps (h 31 cm, axis 100 cm, 35.5x27 deg, 34 cm ahead of the rotation\n"
      "centre), brick floor (a different patch per run), sensor noise 1.5 grey levels, mpeg4 quarter-pel,\n"
      "{}. The robot (SimRobot, driven through\n"
      "PioneerDriver over SimRobotPort: the full serial protocol) stands still 0.5 s, then ramps to the speed at\n"
      "300 mm/s^2{}; each frame is rendered from its true pose. {} = the stop ({}) goes out {:.0f} ms after the\n"
      "PANIC frame's capture (one 100 ms frame period + 50 ms processing budget); braking at TransDecel\n"
      "300 mm/s^2 (SimRobotOptions default, P2OS firmware default; ARIA p2at.p leaves TransDecel 0 = use the\n"
      "robot's flash value){}. Start {:.0f} cm (+ run cm) from the edge; {} runs per cell.\n"
      "Distances: camera foot point to the edge line, cm (the thesis measured 'Stop at' from the robot's front).\n"
      "Front = nearer front corner of the body (p2at.p RobotLengthFront 313 mm), 2.7 cm behind the camera's foot\n"
      "point. 'crossed' = runs in which the camera's foot point passed the edge.{}{}\n",
      opt.planar ? "PlanarEstimator + PrecipiceParams::planar() (mvnav-cliff's default)"
                 : "VOdometryEstimator + PrecipiceDetector defaults (held reference)",
      opt.radius_m == 0.0 ? std::string()
                          : fmt::format(" on an arc of radius {:.1f} m (w = v / R, {}; 100 deg/s^2)", opt.radius_m,
                                        opt.radius_m > 0 ? "left" : "right"),
      "Latency",
      opt.stop == mvnav::loop::StopCommand::kStop    ? "STOP"
      : opt.stop == mvnav::loop::StopCommand::kEStop ? "E_STOP"
                                                     : "auto: STOP, or E_STOP when STOP cannot stop within 42 cm",
      opt.latency_s * 1000.0,
      opt.stop == mvnav::loop::StopCommand::kStop ? "" : "; E_STOP stops at once in the simulated robot (optimistic)", opt.start_m * 100.0, opt.runs,
      opt.radius_m == 0.0 ? "" : "\nArc runs: the edge is perpendicular to the heading at the end of the arc path.",
      opt.observe_stop_s > 0.0 ? fmt::format("\nEdge-free runs: frames are processed through the normal stop until the robot "
                                             "has rested {:.1f} s.", opt.observe_stop_s)
                               : std::string()));
  double proc_sum = 0.0, proc_max = 0.0;
  int proc_n = 0, failures = 0;
  for (const EdgeScenario e : opt.edges) {
    out(fmt::format("\n== {} ==\n", e == EdgeScenario::kStairwell ? "stairwell (lower floor 150 cm down, 60 % brightness)"
                                    : e == EdgeScenario::kPaper   ? "white paper beyond the edge (the thesis' simulated precipice)"
                                    : e == EdgeScenario::kStep    ? "single stair step (18 cm down, 90 % brightness)"
                                                                  : "no edge (every PANIC is false)"));
    if (e == EdgeScenario::kNone) {
      out("Speed (cm/sec)  runs  false-PANIC runs  reasons\n");
    } else {
      out("Speed (cm/sec)  PANIC  PANIC at (cm)         Standstill camera (cm)        Front (cm)  crossed  "
          "Frame/Sec  Thesis stop at (cm)\n");
      out("                       mean    sd   min       mean    sd   min   max        min\n");
    }
    for (const int s : opt.speeds) {
      std::vector<double> at, still, front;
      int panics = 0, crossed = 0, n = 0, estops = 0, early = 0;
      std::map<std::string, int> reasons;
      for (std::size_t i = 0; i < jobs.size(); ++i) {
        if (jobs[i].edge != e || jobs[i].speed_cm_s != s) continue;
        if (!outcomes[i].done) {
          ++failures;
          out(fmt::format("  run {} failed: {}\n", jobs[i].run, outcomes[i].error));
          continue;
        }
        const ClosedLoopResult& r = outcomes[i].r;
        ++n;
        proc_sum += r.processing_ms_mean * static_cast<double>(r.frames);
        proc_n += static_cast<int>(r.frames);
        proc_max = std::max(proc_max, r.processing_ms_max);
        if (r.panicked) {
          ++panics;
          if (r.estop_sent) ++estops;
          // The WATCHING band's far end sees ~100 cm: a PANIC before that is a false alarm.
          if (e != EdgeScenario::kNone && r.camera_edge_at_panic_m > 1.0) ++early;
          ++reasons[std::string(mvnav::to_string(r.panic_reason))];
          at.push_back(r.camera_edge_at_panic_m * 100.0);
        }
        if (e != EdgeScenario::kNone) {
          still.push_back(r.camera_edge_at_standstill_m * 100.0);
          front.push_back(r.front_edge_at_standstill_m * 100.0);
          if (r.camera_crossed) ++crossed;
        }
      }
      if (e == EdgeScenario::kNone) {
        std::string rs;
        for (const auto& [k, v] : reasons) rs += fmt::format("{}{}x {}", rs.empty() ? "" : ", ", v, k);
        out(fmt::format("{:>14}  {:>4}  {:>16}  {}\n", s, n, panics, rs.empty() ? "-" : rs));
        continue;
      }
      const Stats a = stats_of(at), b = stats_of(still), f = stats_of(front);
      std::string rs;
      for (const auto& [k, v] : reasons)
        if (k != "edge") rs += fmt::format(" ({}x {})", v, k);
      if (estops) rs += fmt::format(" [{}x E_STOP]", estops);
      if (early) rs += fmt::format(" <{}x false PANIC > 100 cm from the edge>", early);
      out(fmt::format("{:>14}  {:>2}/{:<2} {} {} {}   {} {} {} {}    {}  {:>7}  {:>9.1f}  {:>19}{}\n", s, panics, n,
                      cell(a.mean), cell(a.sd, 5), cell(a.min, 5), cell(b.mean), cell(b.sd, 5), cell(b.min, 5),
                      cell(b.max, 5), cell(f.min), crossed, 10.0, cell(thesis_stop_cm(s), 1), rs));
    }
  }
  out(fmt::format("\nProcessing (encode + decode + odometry + detection, wall clock, {} threads on a shared machine): "
                  "mean {:.2f} ms/frame, max {:.2f} ms (budget in the latency model: 50 ms)\n",
                  opt.threads, proc_n ? proc_sum / proc_n : 0.0, proc_max));
  out(fmt::format("{} runs, {} failed; wall time {:.0f} s\n", jobs.size(), failures, wall_s));
  std::fputs(text.c_str(), stdout);

  if (opt.out != "-") {
    const std::string path =
        opt.out.empty() ? std::string(MVNAV_SOURCE_DIR) + "/tests/bench/results/closed_loop_" + today() + ".txt" : opt.out;
    try {
      mvnav::io::write_whole_file(path, text.data(), text.size());
    } catch (const mvnav::Error& e) {
      std::fprintf(stderr, "mvnav_bench_closed_loop: %s\n", e.what());
      return 4;
    }
    std::fprintf(stderr, "results written to %s\n", path.c_str());
  }
  return failures ? 1 : 0;
}
