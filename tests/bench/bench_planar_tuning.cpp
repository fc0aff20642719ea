// bench_planar_tuning: the numbers behind the planar estimator's choices (planar.hpp).
//
//   build/tests/bench/mvnav_bench_planar_tuning record DIR [RUNS]   (render + encode, ~2-3 min)
//   build/tests/bench/mvnav_bench_planar_tuning eval DIR [VARIANT ...]
//
// `record` renders the odometry bench's four floors (bench_odometry.cpp: brick, carpet, tile
// with glare, corridor; noise 1.5 grey levels; 320x240, 10 fps, mpeg4 quarter-pel) for a set
// of short runs (forward/backward 100 cm at 5, 15, 50 cm/s; left/right 90 deg at 7 deg/s; an
// arc of 100 cm at 20 cm/s on a 1 m radius) and stores each run's motion fields as an mv log
// plus its true end pose. `eval` replays every stored run through PlanarOdometry once per
// variant (a named PlanarParams change, see variants()) and prints the mean absolute error
// per case: % of the distance, % of the angle, or end-point error in % of the path (arcs).
// Replaying logs takes seconds, so estimator choices can be compared on identical fields.
//
//   build/tests/bench/mvnav_bench_planar_tuning bm SURFACE SPEED_CMS K sad|satd [fw|bw [refl]]
//
// `bm` checks the vectors themselves: steps of K frames of a straight run (4 runs, 3 steps
// each; env BM_RUNS=N more runs, BM_JITTER=1 spreads their speeds over 0.7-1.3x) are encoded
// (env BM_OPTS codec options, BM_Q qscale) and every vector of the evaluated area is compared
// with the exact motion of its block centre, per block row and over all (% of the motion),
// next to an exhaustive bicubic SSD match of the same block ("prec", env BM_HALF for a smaller
// block; `refl` matches the noise-free pictures), by the fraction of the true motion, and at
// the block's texture centroid (texture_centroid.hpp; env BM_ABS=1 weighs |gradient|), and
// against the first-order (Lucas-Kanade) prediction of an ideal translation match from the
// exact motion of every pixel of the block, G^-1 sum g g^T m(x) (what a block-texture model
// richer than the centroid could at best explain). Env BM_OMEGA_DEG=W adds a turn of W deg/s
// (an arc).
#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/image_io.hpp"
#include "mvnav/av/mv_encoder.hpp"
#include "mvnav/av/mv_source.hpp"
#include "mvnav/camera.hpp"
#include "mvnav/geometry.hpp"
#include "mvnav/mv_log.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/pose2.hpp"
#include "mvnav/sim/procedural.hpp"
#include "mvnav/sim/simulator.hpp"
#include "mvnav/sim/surface.hpp"
#include "mvnav/sim/trajectory.hpp"
#include "mvnav/texture_centroid.hpp"
#include "mvnav/vodometry.hpp"

#include <Eigen/LU>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <numbers>
#include <random>
#include <string>
#include <thread>
#include <vector>

#ifndef MVNAV_SOURCE_DIR
#define MVNAV_SOURCE_DIR "."
#endif

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct Case {
  std::string surface;
  std::string kind;  // fw, bw, left, right, arc
  int level = 0;     // cm/s or deg
  int run = 0;
  [[nodiscard]] std::string name() const { return fmt::format("{}_{}_{}_{}", surface, kind, level, run); }
  [[nodiscard]] std::string group() const { return fmt::format("{:<8} {:<5} {:>3}", surface, kind, level); }
};

std::vector<Case> all_cases(int runs) {
  std::vector<Case> out;
  for (const char* s : {"brick", "carpet", "tile", "corridor"}) {
    for (int r = 0; r < runs; ++r) {
      for (int v : {5, 15, 50}) {
        out.push_back({s, "fw", v, r});
        out.push_back({s, "bw", v, r});
      }
      out.push_back({s, "left", 90, r});
      out.push_back({s, "right", 90, r});
      out.push_back({s, "arc", 20, r});
    }
  }
  return out;
}

std::shared_ptr<const mvnav::sim::Surface> surface_of(const std::string& name, mvnav::sim::SensorParams& sensor) {
  using namespace mvnav::sim;
  sensor.noise_sigma_levels = 1.5;
  if (name == "brick")
    return make_image_surface(mvnav::av::read_image_gray(std::string(MVNAV_SOURCE_DIR) + "/examples/data/brick.png"),
                              0.002);
  if (name == "carpet") return make_procedural_surface(SurfaceKind::kCarpet, 101);
  if (name == "tile") {
    GlareSpot g;
    g.u_px = 230.0;
    g.v_px = 140.0;
    g.radius_px = 22.0;
    g.strength_levels = 40.0;
    sensor.glare = g;
    return make_procedural_surface(SurfaceKind::kTiles, 102);
  }
  return make_procedural_surface(SurfaceKind::kGlossy, 103);
}

struct RecordOptions {
  std::string surfaces = "brick,carpet,tile,corridor";
  int quality = 0;
  std::string codec_options;
  int interval = 1;  ///< encode every k-th camera frame
  std::string only;  ///< only cases whose kind_level is listed ("fw_5,bw_5"), empty = all
};

void record_one(const Case& c, const std::string& dir, const RecordOptions& ro) {
  using namespace mvnav;
  sim::SimParams sp;
  auto base = surface_of(c.surface, sp.sensor);
  std::mt19937_64 rng(std::hash<std::string>{}(c.name()));
  std::uniform_real_distribution<double> pos(0.0, 4.0), ang(-std::numbers::pi, std::numbers::pi);
  auto surface = sim::make_moved_surface(base, pos(rng), pos(rng), ang(rng));
  sim::Segment seg;
  const double v = c.level / 100.0;
  if (c.kind == "fw") seg = {v, 0.0, 1.0 / v};
  if (c.kind == "bw") seg = {-v, 0.0, 1.0 / v};
  if (c.kind == "left") seg = {0.0, 7.0 * kDeg, c.level / 7.0};
  if (c.kind == "right") seg = {0.0, -7.0 * kDeg, c.level / 7.0};
  if (c.kind == "arc") seg = {v, v / 1.0, 1.0 / v};
  sp.frame_rate_hz = 10.0;
  sp.seed = std::hash<std::string>{}(c.name()) & 0xffffff;
  sim::Simulator simulator(sp, sim::Trajectory({seg}, 0.5, 0.5), surface);
  av::EncoderOptions eo;
  eo.width_px = sp.scene.camera.width_px;
  eo.height_px = sp.scene.camera.height_px;
  eo.frame_rate_hz = sp.frame_rate_hz;
  eo.quality = ro.quality;
  eo.codec_options = ro.codec_options;
  av::MvEncoder enc(eo);
  std::ofstream log(dir + "/" + c.name() + ".mvlog");
  MvLogWriter writer(log);
  GrayImage img;
  for (std::int64_t f = 0; f < simulator.frame_count(); f += ro.interval) {
    simulator.render(f, img);
    writer.write(enc.encode(img.view()));
  }
  enc.finish();
  const Pose2 start = simulator.truth(0).pose;
  const std::int64_t last = (simulator.frame_count() - 1) / ro.interval * ro.interval;
  const Pose2 end = compose(start.inverse(), simulator.truth(last).pose);
  std::ofstream truth(dir + "/" + c.name() + ".truth");
  truth << fmt::format("{:.9f} {:.9f} {:.9f}\n", end.x_m, end.y_m, end.yaw_rad);
}

struct Variant {
  std::string name;
  std::function<void(mvnav::PlanarParams&)> apply;
};

std::vector<Variant> variants() {
  using P = mvnav::PlanarParams;
  return {
      {"default", [](P&) {}},
      {"free3dof", [](P& p) { p.nonholonomic_sigma_m = 0.0; }},
      {"nomsac", [](P& p) { p.ransac_iterations = 0; }},
      {"setuponly", [](P& p) { p.min_vectors = 100000; }},
      {"irls1nomsac", [](P& p) { p.irls_iterations = 1; p.ransac_iterations = 0; }},
      {"irls1", [](P& p) { p.irls_iterations = 1; }},
      {"irls8", [](P& p) { p.irls_iterations = 8; }},
      {"irls6", [](P& p) { p.irls_iterations = 6; }},
      {"msac16", [](P& p) { p.ransac_iterations = 16; }},
      {"tol0", [](P& p) { p.leaving_tolerance_px = 0.0; }},
      {"tol0nh.1c1.5", [](P& p) { p.leaving_tolerance_px = 0.0; p.cauchy_c = 1.5; p.nonholonomic_sigma_m = 0.0001; }},
      {"nh0.1mm", [](P& p) { p.nonholonomic_sigma_m = 0.0001; }},
      {"nh2mm", [](P& p) { p.nonholonomic_sigma_m = 0.002; }},
      {"noscalew", [](P& p) { p.scale_weighting = false; }},
      {"cauchy1", [](P& p) { p.cauchy_c = 1.0; }},
      {"c1.5", [](P& p) { p.cauchy_c = 1.5; }},
      {"c0.7", [](P& p) { p.cauchy_c = 0.7; }},
      {"nh.1c1", [](P& p) { p.cauchy_c = 1.0; p.nonholonomic_sigma_m = 0.0001; }},
      {"nh.1c1.5", [](P& p) { p.cauchy_c = 1.5; p.nonholonomic_sigma_m = 0.0001; }},
      {"nh.2c1", [](P& p) { p.cauchy_c = 1.0; p.nonholonomic_sigma_m = 0.0002; }},
      {"c1top.3", [](P& p) { p.cauchy_c = 1.0; p.eval_top_fraction = 0.3; }},
      {"c1top.5", [](P& p) { p.cauchy_c = 1.0; p.eval_top_fraction = 0.5; }},
      {"c1noscw", [](P& p) { p.cauchy_c = 1.0; p.scale_weighting = false; }},
      {"top0.5", [](P& p) { p.eval_top_fraction = 0.5; }},
      {"top0.3", [](P& p) { p.eval_top_fraction = 0.3; }},
      {"top0.6", [](P& p) { p.eval_top_fraction = 0.6; }},
      {"top0.7", [](P& p) { p.eval_top_fraction = 0.7; }},
      {"keepleave", [](P& p) { p.drop_leaving_blocks = false; }},
      {"nomodeledge", [](P& p) { p.drop_leaving_by_model = false; }},
      {"tol1", [](P& p) { p.leaving_tolerance_px = 1.0; }},
      {"tol4", [](P& p) { p.leaving_tolerance_px = 4.0; }},
  };
}

double error_pct(const Case& c, const mvnav::PlanarOdometry& po, const double truth[3]) {
  if (c.kind == "fw" || c.kind == "bw") return (po.distance_m() - truth[0]) / truth[0] * 100.0;
  if (c.kind == "left" || c.kind == "right") return (po.turn_rad() - truth[2]) / truth[2] * 100.0;
  return std::hypot(po.pose().x_m - truth[0], po.pose().y_m - truth[1]) / 1.0 * 100.0;  // path 1 m
}

}  // namespace

int main(int argc, char** argv) {
  using namespace mvnav;
  if (argc < 3) {
    fmt::print(stderr, "usage: {} record DIR [RUNS [SURFACES [QUALITY [CODEC_OPTIONS]]]] | eval DIR [VARIANT ...]\n", argv[0]);
    return 2;
  }
  const std::string mode = argv[1], dir = argv[2];
  av::set_ffmpeg_log_quiet(true);
  if (mode == "record") {
    const int runs = argc > 3 ? std::atoi(argv[3]) : 2;
    RecordOptions ro;
    if (argc > 4) ro.surfaces = argv[4];
    if (argc > 5) ro.quality = std::atoi(argv[5]);
    if (argc > 6) ro.codec_options = argv[6];
    if (argc > 7) ro.interval = std::atoi(argv[7]);
    if (argc > 8) ro.only = argv[8];
    std::filesystem::create_directories(dir);
    std::vector<Case> cases;
    for (const Case& c : all_cases(runs))
      if (("," + ro.surfaces + ",").find("," + c.surface + ",") != std::string::npos &&
          (ro.only.empty() || ("," + ro.only + ",").find(fmt::format(",{}_{},", c.kind, c.level)) != std::string::npos))
        cases.push_back(c);
    std::atomic<std::size_t> next{0};
    auto work = [&] {
      for (std::size_t k; (k = next++) < cases.size();) record_one(cases[k], dir, ro);
    };
    std::thread t1(work), t2(work);
    t1.join();
    t2.join();
    fmt::print("recorded {} runs in {}\n", cases.size(), dir);
    return 0;
  }
  std::vector<Variant> vs = variants();
  if (mode == "cost") {  // cost FILE [REPEATS]: decode vs estimator, us/frame, medians of REPEATS paired rounds
    const std::string file = dir;
    const int repeats = argc > 3 ? std::atoi(argv[3]) : 7;
    std::vector<double> dec_us, planar_us, thesis_us, luma_us, centroid_us;
    std::vector<MotionField> fields;
    std::size_t vectors = 0;
    for (int r = 0; r < repeats; ++r) {
      fields.clear();
      auto src = av::MvSource::open(file);
      MotionField f;
      const auto t0 = std::chrono::steady_clock::now();
      while (src.next(f)) fields.push_back(f);
      const auto t1 = std::chrono::steady_clock::now();
      const double n = static_cast<double>(fields.size());
      dec_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count() / n);
      {  // the same decode with each frame's luma, and the texture centroids of each field right
         // after its decode (the picture still in cache, as in the pipeline), timed alone
        auto src2 = av::MvSource::open(file);
        MotionField f2;
        GrayImage l2;
        std::size_t k = 0;
        double centroid_sum_us = 0.0;
        const auto t6 = std::chrono::steady_clock::now();
        while (src2.next(f2, &l2)) {
          const auto t8 = std::chrono::steady_clock::now();
          if (k < fields.size() && l2.width_px == fields[k].width_px()) {
            compute_texture_centroids(l2.view(), f2, static_cast<int>(PlanarParams{}.eval_top_fraction * f2.height_px()));
            fields[k].mutable_centroids() = f2.mutable_centroids();
          }
          const auto t9 = std::chrono::steady_clock::now();
          centroid_sum_us += std::chrono::duration<double, std::micro>(t9 - t8).count();
          ++k;
        }
        const auto t7 = std::chrono::steady_clock::now();
        luma_us.push_back((std::chrono::duration<double, std::micro>(t7 - t6).count() - centroid_sum_us) /
                          static_cast<double>(k));
        centroid_us.push_back(centroid_sum_us / n);
      }
      const LookupTable lut(CameraSetup{.width_px = src.width_px(), .height_px = src.height_px()});
      PlanarParams pp;
      for (const auto& v : variants())
        if (argc > 4 && v.name == argv[4]) v.apply(pp);
      PlanarEstimator est(pp);
      double sink = 0.0;
      const auto t2 = std::chrono::steady_clock::now();
      for (const auto& fl : fields) sink += est.estimate(fl, lut).forward_m;
      const auto t3 = std::chrono::steady_clock::now();
      planar_us.push_back(std::chrono::duration<double, std::micro>(t3 - t2).count() / n);
      VOdometryEstimator vo(lut.setup());
      const auto t4 = std::chrono::steady_clock::now();
      for (const auto& fl : fields) sink += vo.estimate(fl).forward_m;
      const auto t5 = std::chrono::steady_clock::now();
      thesis_us.push_back(std::chrono::duration<double, std::micro>(t5 - t4).count() / n);
      vectors = 0;
      for (const auto& fl : fields) vectors += fl.size();
      if (sink == 12345.678) fmt::print("-");
    }
    auto median = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return v[v.size() / 2];
    };
    const double d = median(dec_us), pl = median(planar_us), th = median(thesis_us), dl = median(luma_us),
                 ce = median(centroid_us);
    fmt::print("{}: {} frames, {:.0f} vectors/frame; medians of {} rounds, us/frame:\n", file, fields.size(),
               static_cast<double>(vectors) / static_cast<double>(fields.size()), repeats);
    fmt::print("  decode + export (MvSource, 1 thread) {:8.1f}\n  planar estimate                     {:8.1f}  ({:.1f} % of decode)\n"
               "  thesis estimate                     {:8.1f}  ({:.1f} % of decode)\n",
               d, pl, 100.0 * pl / d, th, 100.0 * th / d);
    fmt::print("  decode + export + luma copy          {:8.1f}  (+{:.1f} % of decode)\n"
               "  texture centroids                   {:8.1f}  ({:.1f} % of decode; the planar estimate above uses them)\n",
               dl, 100.0 * (dl - d) / d, ce, 100.0 * ce / d);
    return 0;
  }
  if (mode == "bm") {  // bm SURFACE SPEED_CMS INTERVAL SEARCH(sad|satd) [BW]: encoder vs precise block match vs truth
    const std::string surf = argv[2];
    const double v = std::atof(argv[3]) / 100.0;
    const int k = std::atoi(argv[4]);
    const bool satd = std::string(argv[5]) == "satd";
    const bool bw = argc > 6 && std::string(argv[6]) == "bw";
    const bool refl = argc > 7 && std::string(argv[7]) == "refl";
    sim::SimParams sp;
    auto base = surface_of(surf, sp.sensor);
    const CameraSetup setup{};
    const CameraModel cam(setup);
    std::map<int, std::array<double, 6>> rows;
    std::array<std::array<double, 3>, 8> frac_bins{};
    std::array<double, 8> eff_stats{};  // n, enc sum, precise sum, enc abs, prec abs
    std::array<double, 4> lk_stats{};   // n, signed along, |along|, 2-D |e| of the vectors against the LK prediction
    const int bm_half = std::getenv("BM_HALF") ? std::atoi(std::getenv("BM_HALF")) : 8;
    const int bm_runs = std::getenv("BM_RUNS") ? std::atoi(std::getenv("BM_RUNS")) : 4;
    for (int run = 0; run < bm_runs; ++run) {
      std::mt19937_64 rng(static_cast<std::uint64_t>(1000 + run));
      std::uniform_real_distribution<double> pos(0.0, 4.0), ang(-std::numbers::pi, std::numbers::pi);
      auto surface = sim::make_moved_surface(base, pos(rng), pos(rng), ang(rng));
      sp.seed = static_cast<std::uint64_t>(77 + run);
      const double vr = v * (std::getenv("BM_JITTER") ? 0.7 + 0.6 * (run + 0.5) / bm_runs : 1.0);
      const double wr = std::getenv("BM_OMEGA_DEG") ? std::atof(std::getenv("BM_OMEGA_DEG")) * std::numbers::pi / 180.0 : 0.0;
      sim::Simulator simulator(sp, sim::Trajectory({sim::Segment{bw ? -vr : vr, wr, 2.0}}, 0.0, 0.0), surface);
      av::EncoderOptions eo;
      eo.motion_search = satd ? av::MotionSearch::kSatd : av::MotionSearch::kSad;
      if (const char* q = std::getenv("BM_Q")) eo.quality = std::atoi(q);
      if (const char* o = std::getenv("BM_OPTS")) eo.codec_options = o;
      av::MvEncoder enc(eo);
      GrayImage a, b;
      std::vector<float> ra, rb;
      for (int pair = 0; pair < 3; ++pair) {
        const std::int64_t f0 = 6 + pair * k, f1 = f0 + k;
        simulator.render(f0, a);
        simulator.render(f1, b);
        if (refl) {
          simulator.render_reflectance(f0, ra);
          simulator.render_reflectance(f1, rb);
        }
        if (pair == 0) enc.encode(a.view());
        MotionField field = enc.encode(b.view());
        const Pose2 rel = compose(simulator.truth(f0).pose.inverse(), simulator.truth(f1).pose);
        const int W = a.width_px, H = a.height_px;
        auto refpx = [&](int x, int y) -> double {
          x = std::clamp(x, 0, W - 1);
          y = std::clamp(y, 0, H - 1);
          return refl ? 255.0 * ra[static_cast<std::size_t>(y * W + x)] : a.at(x, y);
        };
        auto curpx = [&](int x, int y) -> double {
          return refl ? 255.0 * rb[static_cast<std::size_t>(y * W + x)] : b.at(x, y);
        };
        auto cub = [](double t, double p0, double p1, double p2, double p3) {  // Keys a = -0.5
          return p1 + 0.5 * t * (p2 - p0 + t * (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3 + t * (3.0 * (p1 - p2) + p3 - p0)));
        };
        auto sample = [&](double x, double y) {  // x, y in pixel-index units (centre of pixel i at i)
          const int ix = static_cast<int>(std::floor(x)), iy = static_cast<int>(std::floor(y));
          const double tx = x - ix, ty = y - iy;
          double col[4];
          for (int j = 0; j < 4; ++j)
            col[j] = cub(tx, refpx(ix - 1, iy - 1 + j), refpx(ix, iy - 1 + j), refpx(ix + 1, iy - 1 + j), refpx(ix + 2, iy - 1 + j));
          return cub(ty, col[0], col[1], col[2], col[3]);
        };
        for (const BlockVector& bvv : field.vectors()) {
          if (bvv.direction() != RefDirection::kPast || bvv.dst_y < 96) continue;
          const int x0 = bvv.dst_x - 8, y0 = bvv.dst_y - 8;
          const auto qc = cam.floor_point_robot(bvv.center_px());
          if (!qc) continue;
          const double c = std::cos(rel.yaw_rad), sn = std::sin(rel.yaw_rad);
          const Eigen::Vector2d qp(c * qc->x() - sn * qc->y() + rel.x_m, sn * qc->x() + c * qc->y() + rel.y_m);
          const auto ref = cam.project_robot(Eigen::Vector3d(qp.x(), qp.y(), 0.0));
          if (!ref) continue;
          const Eigen::Vector2d pred = *ref - bvv.center_px();
          const Eigen::Vector2d m = bvv.motion_px();
          // reference block must be inside the frame with margin
          if (x0 + pred.x() < 3 || y0 + pred.y() < 3 || x0 + 16 + pred.x() > W - 3 || y0 + 16 + pred.y() > H - 3) continue;
          auto ssd = [&](double dx, double dy) {
            double s2 = 0.0;
            for (int y = 8 - bm_half; y < 8 + bm_half; ++y)
              for (int x = 8 - bm_half; x < 8 + bm_half; ++x) {
                const double e = curpx(x0 + x, y0 + y) - sample(x0 + x + dx, y0 + y + dy);
                s2 += e * e;
              }
            return s2;
          };
          Eigen::Vector2d best = pred;
          double bs = 1e300;
          for (double step : {0.25, 0.0625, 0.015625}) {
            const Eigen::Vector2d c0 = best;
            const int n = step == 0.25 ? 6 : 4;
            for (int iy = -n; iy <= n; ++iy)
              for (int ix = -n; ix <= n; ++ix) {
                const double s2 = ssd(c0.x() + ix * step, c0.y() + iy * step);
                if (s2 < bs) { bs = s2; best = {c0.x() + ix * step, c0.y() + iy * step}; }
              }
          }
          // gradient-energy centroid of the current block
          double sxx = 0, sx = 0, syy = 0, sy = 0, ax = 0, asx = 0, ay = 0, asy = 0;
          for (int y = 0; y < 16; ++y)
            for (int x = 0; x < 16; ++x) {
              const int X = x0 + x, Y = y0 + y;
              const double gx = 0.5 * (curpx(std::min(X + 1, W - 1), Y) - curpx(std::max(X - 1, 0), Y));
              const double gy = 0.5 * (curpx(X, std::min(Y + 1, H - 1)) - curpx(X, std::max(Y - 1, 0)));
              const double ox = x - 7.5, oy = y - 7.5;
              sxx += gx * gx; sx += gx * gx * ox; syy += gy * gy; sy += gy * gy * oy;
              ax += std::abs(gx); asx += std::abs(gx) * ox; ay += std::abs(gy); asy += std::abs(gy) * oy;
            }
          const bool absw = std::getenv("BM_ABS") != nullptr;
          const Eigen::Vector2d coff = absw ? Eigen::Vector2d(ax > 0 ? asx / ax : 0.0, ay > 0 ? asy / ay : 0.0)
                                            : Eigen::Vector2d(sxx > 0 ? sx / sxx : 0.0, syy > 0 ? sy / syy : 0.0);
          Eigen::Vector2d pe = pred;
          {
            const Eigen::Vector2d pc = bvv.center_px() + coff;
            const auto qe = cam.floor_point_robot(pc);
            if (qe) {
              const Eigen::Vector2d qq(c * qe->x() - sn * qe->y() + rel.x_m, sn * qe->x() + c * qe->y() + rel.y_m);
              if (const auto re = cam.project_robot(Eigen::Vector3d(qq.x(), qq.y(), 0.0))) pe = *re - pc;
            }
          }
          // First-order (Lucas-Kanade) prediction of an ideal translation match of the block:
          // d = G^-1 sum_x g g^T m(x), G = sum g g^T, with the exact motion m(x) of each pixel.
          Eigen::Vector2d plk = pred;
          {
            Eigen::Matrix2d G = Eigen::Matrix2d::Zero();
            Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
            for (int y = 0; y < 16; ++y)
              for (int x = 0; x < 16; ++x) {
                const int X = x0 + x, Y = y0 + y;
                const double gx = 0.5 * (curpx(std::min(X + 1, W - 1), Y) - curpx(std::max(X - 1, 0), Y));
                const double gy = 0.5 * (curpx(X, std::min(Y + 1, H - 1)) - curpx(X, std::max(Y - 1, 0)));
                const Eigen::Vector2d px(X + 0.5, Y + 0.5);
                const auto qx = cam.floor_point_robot(px);
                if (!qx) continue;
                const Eigen::Vector2d qq(c * qx->x() - sn * qx->y() + rel.x_m, sn * qx->x() + c * qx->y() + rel.y_m);
                const auto rx = cam.project_robot(Eigen::Vector3d(qq.x(), qq.y(), 0.0));
                if (!rx) continue;
                const Eigen::Vector2d g2(gx, gy);
                G += g2 * g2.transpose();
                rhs += g2 * g2.dot(*rx - px);
              }
            if (G.determinant() > 1e-6 * G.trace() * G.trace()) plk = G.inverse() * rhs;
          }
          {
            const Eigen::Vector2d al = pred.normalized();
            const double dl = (m - plk).dot(al);
            if (std::abs((m - pred).dot(al)) < 1.5) {
              lk_stats[0] += 1; lk_stats[1] += dl; lk_stats[2] += std::abs(dl); lk_stats[3] += (m - plk).norm();
            }
          }
          {
            auto& e = eff_stats;
            const double d0 = (m - pred).dot(pred.normalized()), d1 = (m - pe).dot(pred.normalized());
            if (std::abs(d0) < 1.5) {
              e[0] += 1; e[1] += d0; e[2] += d1; e[3] += std::abs(d0); e[4] += std::abs(d1); e[5] += pred.norm();
              e[6] += (m - pred).norm(); e[7] += (m - pe).norm();
            }
          }
          const Eigen::Vector2d along = pred.normalized();
          auto& r = rows[bvv.dst_y];
          const double ee = (m - pred).dot(along), ep = (best - pred).dot(along);
          if (std::abs(ee) > 1.5) continue;  // wrong matches
          {
            const double fy = pred.y() - std::floor(pred.y());
            auto& fb = frac_bins[static_cast<std::size_t>(std::min(7, static_cast<int>(fy * 8)))];
            fb[0] += 1; fb[1] += m.y() - pred.y(); fb[2] += best.y() - pred.y();
          }
          r[0] += 1; r[5] += pred.norm(); r[1] += ee; r[2] += ep; r[3] += std::abs(ee); r[4] += std::abs(ep);
        }
      }
    }
    fmt::print("{} {} cm/s k={} {} {}: mean signed error along the motion (px), encoder | precise; mean abs\n", surf,
               argv[3], k, satd ? "satd" : "sad", bw ? "bw" : "fw");
    for (const auto& [row, r] : rows)
      fmt::print("  v {:3} n {:3} flow {:5.2f} px  enc {:+.3f} ({:+.2f} %)  prec {:+.3f} ({:+.2f} %)   |enc| {:.3f} |prec| {:.3f}\n", row, static_cast<int>(r[0]),
                 r[5] / r[0], r[1] / r[0], 100 * r[1] / r[5], r[2] / r[0], 100 * r[2] / r[5], r[3] / r[0], r[4] / r[0]);
    {
      double n = 0, fl = 0, e = 0, p2 = 0;
      for (const auto& [row, r] : rows) { n += r[0]; fl += r[5]; e += r[1]; p2 += r[2]; }
      for (std::size_t b = 0; b < 8; ++b)
        fmt::print("  frac y {:.3f}-{:.3f} n {:5.0f} enc dy {:+.3f} prec dy {:+.3f}\n", static_cast<double>(b) / 8.0,
                   static_cast<double>(b + 1) / 8.0, frac_bins[b][0], frac_bins[b][1] / frac_bins[b][0],
                   frac_bins[b][2] / frac_bins[b][0]);
      fmt::print("  all n {:.0f} enc {:+.2f} %  prec {:+.2f} %\n", n, 100 * e / fl, 100 * p2 / fl);
      const auto& q = eff_stats;
      fmt::print("  centroid: n {:.0f} bias centre {:+.2f} % eff {:+.2f} % | along |e| centre {:.3f} eff {:.3f} | 2-D |e| centre {:.3f} eff {:.3f}\n",
                 q[0], 100 * q[1] / q[5], 100 * q[2] / q[5], q[3] / q[0], q[4] / q[0], q[6] / q[0], q[7] / q[0]);
      fmt::print("  first-order match (LK, exact per-pixel motion): n {:.0f} bias {:+.2f} % | along |e| {:.3f} | 2-D |e| {:.3f}\n",
                 lk_stats[0], 100 * lk_stats[1] / q[5], lk_stats[2] / lk_stats[0], lk_stats[3] / lk_stats[0]);
    }
    return 0;
  }
  if (mode == "diag") {  // diag DIR CASE FWD_MM YAW_DEG: vector errors against the true per-frame motion
    const std::string name = argv[3];
    const double fwd = std::atof(argv[4]) / 1000.0, yaw = std::atof(argv[5]) * kDeg;
    const CameraSetup setup{};
    const CameraModel cam(setup);
    // Constant arc over a frame: the chord at half the turn.
    const Eigen::Vector2d t(fwd * std::cos(yaw / 2), fwd * std::sin(yaw / 2));
    const double c = std::cos(yaw), sn = std::sin(yaw);
    std::ifstream in(dir + "/" + name + ".mvlog");
    MvLogReader reader(in, name);
    MotionField field;
    std::vector<double> errs;
    int zero = 0, total = 0, within = 0;
    std::map<int, std::pair<int, double>> by_row;  // row -> (count, sum signed error along truth)
    while (reader.next(field)) {
      if (field.frame_index() < 7 || field.frame_index() > 11) continue;
      for (const BlockVector& bv : field.vectors()) {
        if (bv.direction() != RefDirection::kPast || bv.dst_y < 96) continue;
        const auto qc = cam.floor_point_robot(bv.center_px());
        if (!qc) continue;
        const Eigen::Vector2d qp(c * qc->x() - sn * qc->y() + t.x(), sn * qc->x() + c * qc->y() + t.y());
        const auto ref = cam.project_robot(Eigen::Vector3d(qp.x(), qp.y(), 0.0));
        if (!ref) continue;
        const Eigen::Vector2d pred = *ref - bv.center_px();
        const Eigen::Vector2d m = bv.motion_px();
        const double e = (m - pred).norm();
        ++total;
        if (m.norm() == 0.0) ++zero;
        if (e < 0.3) ++within;
        errs.push_back(e);
        auto& r = by_row[bv.dst_y];
        r.first++;
        r.second += (m - pred).dot(pred.normalized());
        if (field.frame_index() == 8)
          fmt::print("  u {:3} v {:3} pred ({:6.2f},{:6.2f}) got ({:6.2f},{:6.2f}) err {:5.2f}\n", bv.dst_x, bv.dst_y,
                     pred.x(), pred.y(), m.x(), m.y(), e);
      }
    }
    std::sort(errs.begin(), errs.end());
    fmt::print("vectors {} zero {} within 0.3 px {} | err p25 {:.2f} p50 {:.2f} p75 {:.2f} p90 {:.2f}\n", total, zero,
               within, errs[errs.size() / 4], errs[errs.size() / 2], errs[errs.size() * 3 / 4],
               errs[errs.size() * 9 / 10]);
    for (const auto& [row, v] : by_row) fmt::print("  row v {:3}: n {:3} mean error along the motion {:+.3f} px\n", row, v.first, v.second / v.first);
    return 0;
  }
  if (mode == "trace") {  // trace DIR CASE [VARIANT]: per-frame steps of one run
    const std::string name = argc > 3 ? argv[3] : "";
    PlanarParams p;
    for (const auto& v : vs)
      if (argc > 4 && v.name == argv[4]) v.apply(p);
    PlanarOdometry po(CameraSetup{}, p);
    std::ifstream in(dir + "/" + name + ".mvlog");
    MvLogReader reader(in, name);
    MotionField field;
    fmt::print("frame status used inl sigma_px fwd_mm lat_mm yaw_deg med_px iter\n");
    while (reader.next(field)) {
      const PlanarStep& s = po.update(field);
      fmt::print("{:4} {:<14} {:4} {:4} {:6.3f} {:8.3f} {:8.3f} {:8.4f} {:6.2f} {:3}\n", field.frame_index(),
                 to_string(s.status), s.used, s.inliers, s.sigma_px, s.forward_m * 1000, s.lateral_m * 1000,
                 s.yaw_rad / kDeg, s.median_motion_px, s.iterations);
    }
    return 0;
  }
  if (argc > 3) {
    std::vector<Variant> pick;
    for (int i = 3; i < argc; ++i)
      for (const auto& v : vs)
        if (v.name == argv[i]) pick.push_back(v);
    vs = pick;
  }
  std::vector<Case> cases;
  for (int r = 0; r < 100; ++r) {
    bool any = false;
    for (const Case& c : all_cases(r + 1))
      if (c.run == r && std::filesystem::exists(dir + "/" + c.name() + ".mvlog")) {
        cases.push_back(c);
        any = true;
      }
    if (!any) break;
  }
  // group -> variant -> errors
  std::map<std::string, std::vector<std::vector<double>>> table;
  std::vector<std::string> order;
  for (const Case& c : cases) {
    double truth[3];
    std::ifstream tf(dir + "/" + c.name() + ".truth");
    tf >> truth[0] >> truth[1] >> truth[2];
    auto& row = table[c.group()];
    if (row.empty()) {
      row.resize(vs.size());
      order.push_back(c.group());
    }
    for (std::size_t vi = 0; vi < vs.size(); ++vi) {
      PlanarParams p;
      vs[vi].apply(p);
      PlanarOdometry po(CameraSetup{}, p);
      std::ifstream in(dir + "/" + c.name() + ".mvlog");
      MvLogReader reader(in, c.name());
      MotionField field;
      while (reader.next(field)) (void)po.update(field);
      row[vi].push_back(error_pct(c, po, truth));
    }
  }
  fmt::print("{:<18}", "case (MAE %)");
  for (const auto& v : vs) fmt::print(" {:>9}", v.name);
  fmt::print("\n");
  std::vector<double> worst(vs.size(), 0.0), sum(vs.size(), 0.0);
  for (const auto& g : order) {
    fmt::print("{:<18}", g);
    for (std::size_t vi = 0; vi < vs.size(); ++vi) {
      double mae = 0.0;
      for (double e : table[g][vi]) mae += std::abs(e);
      mae /= static_cast<double>(table[g][vi].size());
      worst[vi] = std::max(worst[vi], mae);
      sum[vi] += mae;
      fmt::print(" {:>9.3f}", mae);
    }
    fmt::print("\n");
  }
  fmt::print("{:<18}", "worst");
  for (double w : worst) fmt::print(" {:>9.3f}", w);
  fmt::print("\n{:<18}", "mean");
  for (double s : sum) fmt::print(" {:>9.3f}", s / static_cast<double>(order.size()));
  fmt::print("\n");
  return 0;
}
