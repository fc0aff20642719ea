#pragma once
/// @file run.hpp  A simulated run put together: the floor and the simulator built and timed,
/// then every frame rendered in order and handed to the caller, who encodes and writes it
/// (encoding is mvnav::av's; the simulator stays free of FFmpeg). Not thread-safe.
#include "mvnav/export.hpp"
#include "mvnav/image.hpp"
#include "mvnav/sim/simulator.hpp"
#include "mvnav/sim/surface.hpp"
#include "mvnav/sim/trajectory.hpp"

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>

namespace mvnav::sim {

/// Wall-clock milliseconds of a run's parts (and the render's CPU time, which a busy machine
/// does not inflate).
struct RunTimings {
  double surface_ms = 0.0;     ///< building the floor
  double tables_ms = 0.0;      ///< the simulator's sample tables
  double render_ms = 0.0;
  double render_cpu_ms = 0.0;
  double encode_ms = 0.0;      ///< FrameSink::encode and FrameSink::finish_encoding
  double total_ms = 0.0;       ///< the frame loop
};

/// What a run does with its frames; empty functions are skipped.
struct FrameSink {
  std::function<void(const GrayImage& frame)> encode;  ///< timed as encoding
  std::function<void()> finish_encoding;               ///< after the last frame, timed as encoding
  /// After encode(): the frame's other outputs (not timed).
  std::function<void(std::int64_t index, const GrayImage& frame, const FrameTruth& truth)> write;
  std::function<void(std::int64_t done, std::int64_t total)> progress;
};

class MVNAV_API SimRun {
 public:
  /// Builds the floor with `make_surface` and the simulator, timing both. Throws as
  /// Simulator (and whatever `make_surface` throws).
  SimRun(const SimParams& params, Trajectory trajectory,
         const std::function<std::shared_ptr<const Surface>()>& make_surface);

  /// Renders frames 0 .. frames() - 1 in order, handing each to `sink`.
  void run(const FrameSink& sink);

  [[nodiscard]] std::int64_t frames() const noexcept { return simulator_.frame_count(); }
  [[nodiscard]] Simulator& simulator() noexcept { return simulator_; }
  [[nodiscard]] const RunTimings& timings() const noexcept { return timings_; }

 private:
  RunTimings timings_;
  std::chrono::steady_clock::time_point tables_start_{};  ///< the floor built, the tables not yet
  Simulator simulator_;
};

}  // namespace mvnav::sim
