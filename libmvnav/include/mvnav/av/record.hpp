#pragma once
/// @file record.hpp  A live source recorded (the thesis' SAVE function): the source's own
/// encoder writes the video (LiveOptions::encoder.output_path, completed here), and each
/// delivered frame goes to the caller (a motion-vector log, a status line) until the input
/// ends, the wanted stream time has passed or the interrupt flag is raised. A stream lost
/// mid-run ends the recording with what came before kept and complete.
#include "mvnav/av/live_source.hpp"
#include "mvnav/export.hpp"

#include <atomic>
#include <functional>
#include <string>

namespace mvnav::av {

struct RecordOptions {
  double seconds = 0.0;  ///< stream time from the first frame, s (0 = until the end)
  /// Ends the recording once raised (nullptr = never). Must outlive record().
  const std::atomic<bool>* interrupt = nullptr;
};

struct RecordResult {
  /// The StreamLost message when the stream was lost mid-run ("" when it was not).
  std::string lost;
};

/// Reads `live` as described above, calling `on_frame` for every frame, then finishes the
/// source (encoder flushed, output renamed from ".part"). Throws what `on_frame` throws, and
/// what next() and finish() throw other than StreamLost.
MVNAV_API RecordResult record(LiveSource& live, const RecordOptions& options, const std::function<void(const LiveFrame&)>& on_frame);

}  // namespace mvnav::av
