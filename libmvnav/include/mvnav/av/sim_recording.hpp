#pragma once
/// @file sim_recording.hpp  A simulated run (mvnav/sim/run.hpp) recorded: each frame encoded
/// (its video and the decoded vectors), its truth row, its vectors and a PNG, in frame order.
/// And the floor photograph a simulated floor is tiled from. What mvnav-sim writes; the caller
/// opens and completes the files. Not thread-safe.
#include "mvnav/av/mv_encoder.hpp"
#include "mvnav/export.hpp"
#include "mvnav/image.hpp"
#include "mvnav/sim/run.hpp"

#include <cstdint>
#include <functional>
#include <ostream>
#include <string>
#include <string_view>

namespace mvnav::av {

/// Where a run's frames go; each part may be absent.
struct SimRecording {
  MvEncoder* encoder = nullptr;    ///< encodes every frame (video file and vectors)
  std::ostream* truth = nullptr;   ///< truth CSV (sim::truth_csv_header, one row per frame)
  std::ostream* mv_log = nullptr;  ///< the decoded vectors of every frame (mv_log.hpp; empty without encoder)
  std::string frames_dir;          ///< every rendered frame as DIR/frame_NNNNN.png ("" = none)
  std::function<void(std::int64_t done, std::int64_t total)> progress;
};

/// Renders every frame of `run` in order into `out` (the encoder finished after the last).
/// Throws what the encoder and the PNG writer throw.
MVNAV_API void record_simulation(sim::SimRun& run, const SimRecording& out);

/// A floor photograph (PNG, or any image libavcodec reads) as grey. Errors start with
/// `label` and the quoted path: IoError "no such file" or "is a directory" (each "(expected
/// a PNG image)") or "cannot read it: ...", FormatError "not a readable image (expected a
/// PNG): ...".
[[nodiscard]] MVNAV_API GrayImage read_floor_texture(const std::string& path, std::string_view label);

}  // namespace mvnav::av
