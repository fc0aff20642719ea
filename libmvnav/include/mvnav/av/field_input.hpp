#pragma once
/// @file field_input.hpp  Motion fields from a recording or a camera: a video (through
/// MvSource), a motion-vector log (mv_log.hpp), told apart by the log's header line, or a
/// live input (a camera, FIFO, pipe or URL, through LiveSource). What mvnav-odom, the
/// calibration tool and the Python module read their input with.
#include "mvnav/av/live_source.hpp"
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

/// How a FieldInput reads.
struct FieldInputOptions {
  /// The video decoder's slice threads.
  int threads = 1;
  /// Read through LiveSource with these options (a camera, FIFO, pipe, URL, or a file, every
  /// frame of it unless paced with `realtime`). A path under /dev/ (not /dev/stdin or
  /// /dev/fd/) is always read so, with default options when none are given. The input always
  /// delivers pictures (copy_luma) and reads files frame by frame (lossless_files).
  std::optional<LiveOptions> live{};
  /// End normally after this many frames (0 = no limit).
  std::int64_t max_frames = 0;
  /// End normally at the first frame whose stream time reaches this, s (0 = no limit).
  double max_duration_s = 0.0;
};

class MVNAV_API FieldInput {
 public:
  /// Throws mvnav::Error kinds naming `path` when it cannot be read (an empty file is a
  /// FormatError; a missing or busy camera an IoError naming the device). `threads`: the
  /// video decoder's slice threads.
  FieldInput(const std::string& path, int threads);
  FieldInput(const std::string& path, const FieldInputOptions& options);
  /// True when `path` names a device read live by default (under /dev/, not /dev/stdin or /dev/fd/).
  [[nodiscard]] static bool is_device_path(const std::string& path) noexcept;

  bool next(MotionField& out);
  /// Same; for a video or a live input, `luma` (when given) also receives the frame's luma
  /// plane. A log has no pictures: `luma` is left untouched. A live input that stops mid-run
  /// throws StreamLost naming it; an interrupt (LiveOptions::interrupt) ends it normally.
  bool next(MotionField& out, GrayImage* luma);
  /// True when the input has pictures (a video or a live input), false for a motion-vector log.
  [[nodiscard]] bool is_video() const noexcept { return video_.has_value() || live_ != nullptr; }
  /// The path or URL as given.
  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  /// True when read through LiveSource.
  [[nodiscard]] bool is_live() const noexcept { return live_ != nullptr; }
  [[nodiscard]] Progress progress() const;
  /// FFmpeg's codec name of the vectors' stream ("mpeg4", "h264", ...; a live input's
  /// encoder when it re-encodes); empty for a motion-vector log.
  [[nodiscard]] std::string codec_name() const;
  /// "mpeg4 video", "motion-vector log", or the live source's description.
  [[nodiscard]] std::string description() const;
  /// A video's frame size; a log's last frame's (0 before the first).
  [[nodiscard]] int width_px() const noexcept { return width_px_; }
  [[nodiscard]] int height_px() const noexcept { return height_px_; }
  /// A video's frame rate; a log's from its frames' times so far (0 before two frames).
  [[nodiscard]] double frame_rate_hz() const noexcept;
  /// Packets the video decoder reported corrupt (0 for a log or a live input).
  [[nodiscard]] std::int64_t corrupt_packets() const noexcept;
  /// The live source (nullptr unless is_live()).
  [[nodiscard]] const LiveSource* live() const noexcept { return live_.get(); }

 private:
  bool next_frame(MotionField& out, GrayImage* luma);

  std::string path_;
  FieldInputOptions options_;
  std::optional<MvSource> video_;
  std::unique_ptr<LiveSource> live_;
  LiveFrame live_frame_;
  std::unique_ptr<std::ifstream> log_file_;
  std::optional<MvLogReader> log_;
  std::int64_t frames_ = 0;
  int width_px_ = 0;
  int height_px_ = 0;
  double last_time_s_ = 0.0;
};

}  // namespace mvnav::av
