#pragma once
/// @file field_input.hpp  Motion fields from a recording: a video (through MvSource) or a
/// motion-vector log (mv_log.hpp), told apart by the log's header line. What mvnav-odom, the
/// calibration tool and the Python module read files with.
#include "mvnav/av/mv_source.hpp"
#include "mvnav/export.hpp"
#include "mvnav/image.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/mv_log.hpp"

#include <cstdint>
#include <fstream>
#include <memory>
#include <optional>
#include <string>

namespace mvnav::av {

class MVNAV_API FieldInput {
 public:
  /// Throws mvnav::Error kinds naming `path` when it cannot be read (an empty file is a
  /// FormatError). `threads`: the video decoder's slice threads.
  FieldInput(const std::string& path, int threads);
  bool next(MotionField& out);
  /// Same; for a video, `luma` (when given) also receives the frame's luma plane. A log
  /// has no pictures: `luma` is left untouched.
  bool next(MotionField& out, GrayImage* luma);
  /// True when the input is a video (it has pictures), false for a motion-vector log.
  [[nodiscard]] bool is_video() const noexcept { return video_.has_value(); }
  [[nodiscard]] Progress progress() const;
  /// FFmpeg's codec name of a video ("mpeg4", "h264", ...); empty for a motion-vector log.
  [[nodiscard]] std::string codec_name() const;
  /// "mpeg4 video" or "motion-vector log".
  [[nodiscard]] std::string description() const;
  /// A video's frame size; a log's last frame's (0 before the first).
  [[nodiscard]] int width_px() const noexcept { return width_px_; }
  [[nodiscard]] int height_px() const noexcept { return height_px_; }
  /// A video's frame rate; a log's from its frames' times so far (0 before two frames).
  [[nodiscard]] double frame_rate_hz() const noexcept;
  /// Packets the video decoder reported corrupt (0 for a log).
  [[nodiscard]] std::int64_t corrupt_packets() const noexcept;

 private:
  std::string path_;
  std::optional<MvSource> video_;
  std::unique_ptr<std::ifstream> log_file_;
  std::optional<MvLogReader> log_;
  std::int64_t frames_ = 0;
  int width_px_ = 0;
  int height_px_ = 0;
  double last_time_s_ = 0.0;
};

}  // namespace mvnav::av
