#include "cliff_scenario.hpp"

#include "mvnav/av/image_io.hpp"
#include "mvnav/av/mv_encoder.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/sim/procedural.hpp"
#include "mvnav/sim/simulator.hpp"
#include "mvnav/sim/surface.hpp"
#include "mvnav/vodometry.hpp"

#include <fmt/format.h>

#include <cmath>
#include <memory>
#include <mutex>
#include <numbers>
#include <random>
#include <stdexcept>

#ifndef MVNAV_SOURCE_DIR
#define MVNAV_SOURCE_DIR "."
#endif

namespace mvnav::testing {

BenchFloor make_bench_floor(const std::string& name) {
  using namespace mvnav::sim;
  static std::mutex mutex;
  static std::shared_ptr<const Surface> brick;  // decoded once: runs share it read-only
  BenchFloor f;
  f.sensor.noise_sigma_levels = 1.5;
  if (name == "brick") {
    const std::lock_guard lock(mutex);
    if (!brick)
      brick = make_image_surface(av::read_image_gray(std::string(MVNAV_SOURCE_DIR) + "/examples/data/brick.png"), 0.002);
    f.surface = brick;
  } else if (name == "carpet") {
    f.surface = make_procedural_surface(SurfaceKind::kCarpet, 101);
  } else if (name == "tile") {
    f.surface = make_procedural_surface(SurfaceKind::kTiles, 102);
    GlareSpot g;
    g.u_px = 230.0;
    g.v_px = 140.0;
    g.radius_px = 22.0;
    g.strength_levels = 40.0;
    f.sensor.glare = g;
  } else if (name == "corridor") {
    f.surface = make_procedural_surface(SurfaceKind::kGlossy, 103);
  } else {
    throw std::invalid_argument(fmt::format("unknown surface '{}' (brick, carpet, tile, corridor)", name));
  }
  return f;
}

const char* to_string(Beyond b) noexcept {
  switch (b) {
    case Beyond::kNone: return "none";
    case Beyond::kPaper: return "paper";
    case Beyond::kStairwell: return "stairwell";
    case Beyond::kStep18: return "step18";
    case Beyond::kStep10: return "step10";
    case Beyond::kVoid: return "void";
  }
  return "?";
}

std::vector<sim::Segment> stop_segments(double v_m_s, double w_rad_s, double cruise_s, double decel_m_s2,
                                        double rest_s) {
  std::vector<sim::Segment> out;
  if (cruise_s > 0.0) out.push_back({v_m_s, w_rad_s, cruise_s});
  const double ramp_s = std::abs(v_m_s) / decel_m_s2;
  const int n = std::max(1, static_cast<int>(std::ceil(ramp_s / 0.01)));
  const double dt = ramp_s / n;
  for (int i = 0; i < n; ++i) {
    const double k = 1.0 - (i + 0.5) / n;  // the mean speed over the slice
    out.push_back({v_m_s * k, w_rad_s * k, dt});
  }
  if (rest_s > 0.0) out.push_back({0.0, 0.0, rest_s});
  return out;
}

std::vector<sim::Segment> ramp_segments(double v_m_s, double w_rad_s, double accel_m_s2) {
  std::vector<sim::Segment> out;
  const double ramp_s = std::max(std::abs(v_m_s), 0.5 * std::abs(w_rad_s)) / accel_m_s2;
  if (!(ramp_s > 0.0)) return out;
  const int n = std::max(1, static_cast<int>(std::ceil(ramp_s / 0.01)));
  const double dt = ramp_s / n;
  for (int i = 0; i < n; ++i) {
    const double k = (i + 0.5) / n;
    out.push_back({v_m_s * k, w_rad_s * k, dt});
  }
  return out;
}

CliffResult run_cliff_scenario(const CliffScenario& sc) {
  CliffResult result;
  const BenchFloor floor = make_bench_floor(sc.surface);
  std::mt19937_64 rng(sc.seed * 7919 + 17);
  std::uniform_real_distribution<double> pos(0.0, 4.0), ang(-std::numbers::pi, std::numbers::pi);
  const double x0 = pos(rng), y0 = pos(rng), yaw0 = ang(rng);
  auto surface = sim::make_moved_surface(floor.surface, x0, y0, yaw0);

  sim::SimParams sp;
  sp.sensor = floor.sensor;
  sp.frame_rate_hz = sc.fps;
  sp.seed = sc.seed;
  constexpr double kStillS = 0.3;  // at rest first: the detector sees the robot start
  sim::Trajectory trajectory;
  if (sc.beyond != Beyond::kNone) {
    if (!(sc.v_m_s > 0.0)) throw std::invalid_argument("edge runs need v > 0");
    std::vector<sim::Segment> segs;
    double ramp_m = 0.0;
    if (sc.accel_m_s2 > 0.0) {
      segs = ramp_segments(sc.v_m_s, sc.w_rad_s, sc.accel_m_s2);
      for (const auto& g : segs) ramp_m += g.v_m_s * g.duration_s;
    }
    if (ramp_m >= sc.cross_m) throw std::invalid_argument("the edge comes before the robot reaches its speed");
    segs.push_back({sc.v_m_s, sc.w_rad_s, (sc.cross_m - ramp_m) / sc.v_m_s});
    const sim::Trajectory path(segs, 0.0, 0.0);
    const Pose2 at = path.pose_at(path.duration_s());
    const double offset = sp.scene.camera.offset_m;
    const Eigen::Vector2d foot = at.transform({offset, 0.0});
    const double a = at.yaw_rad + sc.incidence_rad;
    sim::FloorEdge edge;
    edge.angle_rad = a;
    edge.distance_m = std::cos(a) * (foot.x() - offset) + std::sin(a) * foot.y();
    if (sc.beyond == Beyond::kPaper) {
      edge.kind = sim::EdgeKind::kPaper;
    } else if (sc.beyond == Beyond::kVoid) {
      edge.kind = sim::EdgeKind::kVoid;
    } else {
      edge.kind = sim::EdgeKind::kDrop;
      edge.drop_m = sc.beyond == Beyond::kStairwell ? 1.5 : sc.beyond == Beyond::kStep18 ? 0.18 : 0.10;
      edge.lower_gain = sc.beyond == Beyond::kStairwell ? 0.6f : 0.9f;
    }
    sp.scene.edge = edge;
    trajectory = sim::Trajectory(segs, kStillS, 0.0);
  } else {
    std::vector<sim::Segment> segs;
    if (sc.accel_m_s2 > 0.0 && !sc.segments.empty())
      segs = ramp_segments(sc.segments.front().v_m_s, sc.segments.front().w_rad_s, sc.accel_m_s2);
    segs.insert(segs.end(), sc.segments.begin(), sc.segments.end());
    trajectory = sim::Trajectory(segs, kStillS, 0.0);
  }
  sim::Simulator simulator(sp, trajectory, surface);

  av::EncoderOptions eo;
  eo.codec = "mpeg4";
  eo.width_px = sp.scene.camera.width_px;
  eo.height_px = sp.scene.camera.height_px;
  eo.frame_rate_hz = sc.fps;
  av::MvEncoder encoder(eo);
  const LookupTable lut(sp.scene.camera);
  PlanarEstimator planar;
  VOdometryEstimator thesis(sp.scene.camera);
  const PrecipiceParams params = sc.precipice ? *sc.precipice
                                 : sc.method == CliffMethod::kPlanar ? PrecipiceParams::planar()
                                                                     : PrecipiceParams{};
  params.validate();
  PrecipiceState state{};
  PrecipiceContext ctx;
  ctx.frame_period_s = 1.0 / sc.fps;

  GrayImage image;
  const std::int64_t n = simulator.frame_count();
  for (std::int64_t frame = 0; frame < n; ++frame) {
    simulator.render(frame, image);
    const MotionField& field = encoder.encode(image.view());
    const OdometryStep step =
        sc.method == CliffMethod::kPlanar ? to_odometry_step(planar.estimate(field, lut)) : thesis.estimate(field);
    const PrecipiceReport r = precipice_step(state, field, step, lut, params, ctx);
    const sim::FrameTruth truth = simulator.truth(frame);
    result.frames = frame + 1;
    if (sc.trace) {
      std::string row = fmt::format("{:3d} edge {:6.1f} step {:>6} fwd {:5.1f} lat {:5.2f} yaw {:6.3f} | ref {:5.1f}{} pred {:5.1f} |",
                                    frame, truth.edge_distance_m.value_or(std::nan("")) * 100, to_string(step.status),
                                    step.forward_m * 1000, step.lateral_m * 1000, step.yaw_rad * 180 / std::numbers::pi,
                                    r.reference_step_m * 1000, r.reference_held ? "H" : " ", r.predicted_step.x_m * 1000);
      for (const auto& b : r.bands) {
        row += " ";
        for (std::size_t p = 0; p < b.patch_step_m.size(); ++p)
          row += fmt::format("{:5.1f}{}", b.patch_step_m[p] * 1000, b.patch_valid[p] ? ' ' : '*');
        row += fmt::format("{}b{:.2f}|", b.flagged ? "F" : " ", b.baseline_ratio);
      }
      fmt::print(stderr, "{} {} {}\n", row, to_string(r.state), to_string(r.reason));
    }
    if (r.judged) ++result.judged_frames;
    if (r.watching) ++result.watching_frames;
    if (r.warning) ++result.warning_frames;
    if (r.panic) {
      ++result.panic_frames;
      ++result.reasons[r.reason];
      if (!result.panicked) {
        result.panicked = true;
        result.panic_edge_m = truth.edge_distance_m.value_or(std::nan(""));
        result.panic_time_s = truth.time_s;
        result.reason = r.reason;
      }
      if (sc.beyond != Beyond::kNone) break;  // the robot would stop here
    }
  }
  encoder.finish();
  return result;
}

}  // namespace mvnav::testing
