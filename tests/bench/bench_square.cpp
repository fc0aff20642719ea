// The classic dead-reckoning test in simulation (issue 6, part 4): a 4 m square driven
// counter-clockwise (4 x 400 cm at 15 cm/s, each side followed by a 90 deg left turn at
// 15 deg/s) returning to its start, plus arcs (v and w together), on the carpet floor of
// the odometry bench, 320x240 at 10 fps, mpeg4 quarter-pel, sensor noise 1.5 grey levels.
// Both estimators, uncalibrated (biases 1.0), side by side on the same fields:
//   thesis  VOdometry (one motion per frame, mean filter, library defaults)
//   planar  PlanarOdometry (rigid floor motion per frame, library defaults)
// Reported per run and method: the return (end-point) error in cm and % of the path, the
// heading error, APE translation rmse (no alignment: both start at the origin) and RPE over
// 1 m of path (translation % and deg/m), with the definitions of trajectory_metrics.hpp.
// Run by hand:  build/tests/bench/mvnav_bench_square [RUNS]   (RUNS seeds, default 3)
#include "mvnav/av/mv_encoder.hpp"
#include "mvnav/camera.hpp"
#include "mvnav/image.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/pose2.hpp"
#include "mvnav/sim/procedural.hpp"
#include "mvnav/sim/simulator.hpp"
#include "mvnav/sim/trajectory.hpp"
#include "mvnav/trajectory_metrics.hpp"
#include "mvnav/vodometry.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cstdlib>
#include <exception>
#include <numbers>
#include <string>
#include <vector>

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct Scenario {
  std::string name;
  std::vector<mvnav::sim::Segment> segments;
};

std::vector<Scenario> scenarios() {
  std::vector<Scenario> out;
  Scenario square{"4 m square, 15 cm/s, 90 deg turns at 15 deg/s", {}};
  for (int side = 0; side < 4; ++side) {
    square.segments.push_back({0.15, 0.0, 4.0 / 0.15});
    square.segments.push_back({0.0, 15.0 * kDeg, 6.0});
  }
  out.push_back(square);
  out.push_back({"arc left, 15 cm/s at 5 deg/s for 36 s (180 deg, r 1.72 m)", {{0.15, 5.0 * kDeg, 36.0}}});
  out.push_back({"arc right, 20 cm/s at -8 deg/s for 22.5 s (180 deg, r 1.43 m)", {{0.20, -8.0 * kDeg, 22.5}}});
  out.push_back({"S-curve, 10 cm/s, +6 then -6 deg/s, 15 s each", {{0.10, 6.0 * kDeg, 15.0}, {0.10, -6.0 * kDeg, 15.0}}});
  return out;
}

struct MethodResult {
  std::vector<mvnav::Pose2> poses;
};

void report(const std::string& method, const std::vector<mvnav::Pose2>& est, const std::vector<mvnav::Pose2>& ref) {
  const auto end = mvnav::end_point_error(est, ref);
  const auto ape = mvnav::absolute_pose_error(est, ref, mvnav::TrajectoryAlignment::kNone);
  const auto rpe = mvnav::relative_pose_error(est, ref, 1.0);
  fmt::print("    {:<7} end {:6.2f} cm ({:5.2f} % of {:5.1f} m), heading {:5.2f} deg | APE rmse {:6.2f} cm, max {:6.2f} cm"
             " | RPE/1 m {:5.2f} % (rmse), {:5.2f} deg/m\n",
             method, end.translation_m * 100.0, end.translation_pct, end.path_length_m, end.rotation_deg,
             ape.translation_stats_m.rmse * 100.0, ape.translation_stats_m.max * 100.0, rpe.translation_stats_pct.rmse,
             rpe.rotation_stats_deg_per_m.rmse);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace mvnav;
  const int runs = argc > 1 ? std::atoi(argv[1]) : 3;
  if (runs < 1 || runs > 100) {
    fmt::print(stderr, "usage: {} [RUNS 1..100]\n", argv[0]);
    return 2;
  }
  try {
    const auto t0 = std::chrono::steady_clock::now();
    fmt::print("mvnav_bench_square: dead reckoning on carpet, 320x240 at 10 fps, mpeg4 qpel, noise 1.5, uncalibrated\n");
    const auto surface = sim::make_procedural_surface(sim::SurfaceKind::kCarpet, 101);
    for (const Scenario& sc : scenarios()) {
      fmt::print("{}\n", sc.name);
      for (int run = 0; run < runs; ++run) {
        sim::SimParams sp;
        sp.sensor.noise_sigma_levels = 1.5;
        sp.frame_rate_hz = 10.0;
        sp.seed = 1000 + static_cast<std::uint64_t>(run);
        sim::Simulator simulator(sp, sim::Trajectory(sc.segments, 0.5, 0.5), surface);
        av::EncoderOptions eo;
        eo.codec = "mpeg4";
        eo.width_px = sp.scene.camera.width_px;
        eo.height_px = sp.scene.camera.height_px;
        eo.frame_rate_hz = sp.frame_rate_hz;
        av::MvEncoder encoder(eo);
        VOdometry thesis(sp.scene.camera);
        PlanarOdometry planar(sp.scene.camera);
        std::vector<Pose2> ref, est_thesis, est_planar;
        GrayImage image;
        const Pose2 start = simulator.truth(0).pose;
        for (std::int64_t f = 0; f < simulator.frame_count(); ++f) {
          simulator.render(f, image);
          const MotionField& field = encoder.encode(image.view());
          (void)thesis.update(field);
          (void)planar.update(field);
          ref.push_back(compose(start.inverse(), simulator.truth(f).pose));
          est_thesis.push_back(thesis.pose());
          est_planar.push_back(planar.pose());
        }
        encoder.finish();
        fmt::print("  run {} ({} frames):\n", run, ref.size());
        report("thesis", est_thesis, ref);
        report("planar", est_planar, ref);
      }
    }
    fmt::print("wall time {:.0f} s\n",
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
  return 0;
}
