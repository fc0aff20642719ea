// Slow steps of a stream with intra frames are measured against the last I picture when it
// lies far enough back (OdometryPipeline::measure_long): a P picture's detail is copied from
// the one before it, so a low-rate encoder's errors add up along P-frames until the next I.
#include "catch.hpp"

#include "mvnav/pipeline.hpp"
#include "mvnav/sim/procedural.hpp"
#include "mvnav/sim/simulator.hpp"

#include <cmath>
#include <numbers>

using namespace mvnav;

TEST_CASE("pipeline: slow steps are measured against the last I picture when it is far enough back", "[sim][pipeline]") {
  sim::SimParams sp;
  sp.frame_rate_hz = 10.0;
  sp.sensor.noise_sigma_levels = 1.0;
  const double v = 0.05, w = 4.0 * std::numbers::pi / 180.0, seconds = 6.0;
  sim::Simulator simulator(sp, sim::Trajectory({{v, w, seconds}}, 0.5, 0.5),
                           sim::make_procedural_surface(sim::SurfaceKind::kCarpet, 11, 1024));
  OdometryPipeline odo(CameraSetup{});
  GrayImage luma;
  MotionField raw;
  constexpr int kGop = 12;  // an I-frame every 12, as ffmpeg's MPEG-4 encoder by default
  int long_steps = 0, from_intra = 0, intra_reachable = 0;
  for (std::int64_t i = 0; i < simulator.frame_count(); ++i) {
    simulator.render(i, luma);
    raw.reset(i, static_cast<double>(i) / sp.frame_rate_hz, i % kGop == 0 ? PictureType::kI : PictureType::kP,
              luma.width_px, luma.height_px);
    const PipelineFrame& f = odo.push(raw, &luma);
    if (f.path != StepPath::kLongBaseline) continue;
    ++long_steps;
    const int intra_back = static_cast<int>(i % kGop == 0 ? kGop : i % kGop);
    INFO("frame " << i << ": key " << f.key_frames_back << " back, the last I " << intra_back << " back");
    CHECK(f.key_frames_back >= 2);
    // An I picture at least as far back as the baseline needs, and kept: it is the key.
    if (intra_back >= f.key_frames_back && intra_back <= LongBaselineParams{}.max_frames) {
      ++intra_reachable;
      CHECK(f.key_frames_back == intra_back);
    }
    from_intra += f.key_frames_back == intra_back ? 1 : 0;
  }
  INFO(long_steps << " long steps, " << from_intra << " against an I picture");
  CHECK(long_steps >= 40);
  CHECK(from_intra >= long_steps / 2);
  // And the poses stay right: within 0.5 % of the path.
  const Pose2 truth = simulator.truth(simulator.frame_count() - 1).pose;
  const Pose2 p = odo.last().pose;
  CHECK(std::hypot(p.x_m - truth.x_m, p.y_m - truth.y_m) <= 0.005 * v * seconds);
  CHECK(std::abs(p.yaw_rad - truth.yaw_rad) <= 0.005 * w * seconds);
}
