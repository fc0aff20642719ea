#include "mvnav/sim/run.hpp"

#include <chrono>
#include <ctime>
#include <utility>

namespace mvnav::sim {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

/// The floor, timed into `ms`; `done` is when it was built.
std::shared_ptr<const Surface> timed_surface(const std::function<std::shared_ptr<const Surface>()>& make, double& ms,
                                             Clock::time_point& done) {
  const auto t0 = Clock::now();
  auto surface = make();
  ms = ms_since(t0);
  done = Clock::now();
  return surface;
}

}  // namespace

SimRun::SimRun(const SimParams& params, Trajectory trajectory,
               const std::function<std::shared_ptr<const Surface>()>& make_surface)
    : simulator_(params, std::move(trajectory), timed_surface(make_surface, timings_.surface_ms, tables_start_)) {
  timings_.tables_ms = ms_since(tables_start_);  // the simulator's constructor builds the sample tables
}

void SimRun::run(const FrameSink& sink) {
  GrayImage frame;
  const std::int64_t frames = simulator_.frame_count();
  const auto t_run = Clock::now();
  for (std::int64_t i = 0; i < frames; ++i) {
    const auto t0 = Clock::now();
    const std::clock_t c0 = std::clock();
    simulator_.render(i, frame);
    timings_.render_cpu_ms += 1000.0 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    timings_.render_ms += ms_since(t0);
    if (sink.encode) {
      const auto t1 = Clock::now();
      sink.encode(frame);
      timings_.encode_ms += ms_since(t1);
    }
    if (sink.write) sink.write(i, frame, simulator_.truth(i));
    if (sink.progress) sink.progress(i + 1, frames);
  }
  if (sink.finish_encoding) {
    const auto t1 = Clock::now();
    sink.finish_encoding();
    timings_.encode_ms += ms_since(t1);
  }
  timings_.total_ms = ms_since(t_run);
}

}  // namespace mvnav::sim
