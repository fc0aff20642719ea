// A simulated run put together (sim/run.hpp): every frame rendered in order and handed on
// with its truth, the parts timed.
#include "catch.hpp"

#include "mvnav/sim/procedural.hpp"
#include "mvnav/sim/run.hpp"

#include <vector>

TEST_CASE("sim run: every frame in order with its truth, encoding timed apart", "[sim][run]") {
  mvnav::sim::SimParams params;
  params.scene.camera.width_px = 160;
  params.scene.camera.height_px = 120;
  const mvnav::sim::Trajectory trajectory({{0.1, 0.0, 0.5}}, 0.0, 0.0);
  int surfaces = 0;
  mvnav::sim::SimRun run(params, trajectory, [&] {
    ++surfaces;
    return mvnav::sim::make_procedural_surface(mvnav::sim::SurfaceKind::kCarpet, 1, 256);
  });
  CHECK(surfaces == 1);
  REQUIRE(run.frames() == trajectory.frame_count(params.frame_rate_hz));
  std::vector<std::int64_t> encoded, written, progress;
  bool finished = false;
  mvnav::sim::FrameSink sink;
  sink.encode = [&](const mvnav::GrayImage& frame) {
    CHECK(frame.width_px == 160);
    encoded.push_back(static_cast<std::int64_t>(encoded.size()));
  };
  sink.finish_encoding = [&] { finished = true; };
  sink.write = [&](std::int64_t i, const mvnav::GrayImage&, const mvnav::sim::FrameTruth& truth) {
    CHECK(truth.frame == i);
    CHECK(truth.pose.x_m == Approx(run.simulator().truth(i).pose.x_m));
    written.push_back(i);
  };
  sink.progress = [&](std::int64_t done, std::int64_t total) {
    CHECK(total == run.frames());
    progress.push_back(done);
  };
  run.run(sink);
  CHECK(static_cast<std::int64_t>(written.size()) == run.frames());
  CHECK(encoded.size() == written.size());
  CHECK(finished);
  for (std::size_t i = 0; i < written.size(); ++i) {
    CHECK(written[i] == static_cast<std::int64_t>(i));
    CHECK(progress[i] == static_cast<std::int64_t>(i) + 1);
  }
  CHECK(run.timings().render_ms > 0.0);
  CHECK(run.timings().total_ms >= run.timings().render_ms);
}
