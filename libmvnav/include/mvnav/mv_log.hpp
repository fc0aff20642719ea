#pragma once
/// @file mv_log.hpp  The motion-vector log: a CSV of motion fields, one line per vector.
///
/// Format (version 1), UTF-8/ASCII text, '\n' line ends (a trailing '\r' is accepted):
///
///     frame,time_s,type,source,w,h,dst_x,dst_y,motion_x,motion_y,motion_scale,src_x,src_y,frame_w,frame_h
///
/// - `frame`: display-order frame index from 0 (strictly increasing from frame to frame);
///   `time_s`: presentation time in seconds (shortest decimal that round-trips the double),
///   >= 0 and never smaller than the previous frame's (equal is accepted);
///   `type`: picture type I, P, B or ? (unknown).
/// - `source,w,h,dst_x,dst_y,motion_x,motion_y,motion_scale,src_x,src_y`: FFmpeg's
///   AVMotionVector fields with FFmpeg's meanings (see motion_field.hpp): source < 0 past
///   reference, > 0 future; dst = block centre in this frame; the content sits at
///   dst + motion/motion_scale in the reference frame; src = FFmpeg's truncated integer copy.
/// - `frame_w,frame_h`: the frame size in pixels, kMinFrameSidePx..kMaxFrameSidePx
///   (16..8192) each, repeated on every line so each line stands alone.
/// - A frame without vectors (an I-frame, or a P-frame whose blocks are all intra) is one
///   line with the ten vector fields empty: `12,1.2,I,,,,,,,,,,,320,240`.
/// - Lines starting with '#' are comments and are skipped.
///
/// Version 2 adds two columns at the end, `centroid_dx,centroid_dy`: each vector's texture
/// centroid (texture_centroid.hpp), px, shortest round-trip decimals, both empty on an
/// empty-vector line and on the vector lines of a frame without centroids:
///
///     frame,...,frame_w,frame_h,centroid_dx,centroid_dy
///
/// The reader takes either version from the header.
///
/// Writing a sequence of MotionFields and reading it back gives identical MotionFields
/// (version 1: without their centroids).
/// The reader streams: memory stays constant whatever the file size.
#include "mvnav/export.hpp"
#include "mvnav/motion_field.hpp"

#include <cstdint>
#include <iosfwd>
#include <string>
#include <string_view>

namespace mvnav {

/// The header line of the log (without the line end).
inline constexpr std::string_view kMvLogHeader =
    "frame,time_s,type,source,w,h,dst_x,dst_y,motion_x,motion_y,motion_scale,src_x,src_y,frame_w,frame_h";
/// The header line of a version 2 log (with texture centroids).
inline constexpr std::string_view kMvLogHeaderV2 =
    "frame,time_s,type,source,w,h,dst_x,dst_y,motion_x,motion_y,motion_scale,src_x,src_y,frame_w,frame_h,"
    "centroid_dx,centroid_dy";

/// Writes motion fields to a stream in the log format. Not thread-safe.
class MVNAV_API MvLogWriter {
 public:
  /// Writes the header line at once. The stream must outlive the writer.
  /// `centroids`: version 2, with each field's texture centroids (empty where it has none).
  explicit MvLogWriter(std::ostream& out, bool centroids = false);
  /// Appends one frame (one line per vector, or one empty-vector line).
  void write(const MotionField& field);
  [[nodiscard]] std::int64_t frames_written() const noexcept { return frames_; }

 private:
  std::ostream* out_;
  std::string buffer_{};
  std::int64_t frames_ = 0;
  bool centroids_ = false;
};

/// Streams motion fields out of a log. Not thread-safe.
class MVNAV_API MvLogReader {
 public:
  /// Reads and checks the header. `name` (a file name) prefixes error messages.
  /// Throws FormatError when the header is missing or wrong.
  MvLogReader(std::istream& in, std::string name);
  /// Reads the next frame into `out` (reusing its storage); false at the end.
  /// Throws FormatError "name:line: column 'x': expected ..., got '...'" on bad content.
  bool next(MotionField& out);
  /// Number of the last line read (1-based).
  [[nodiscard]] std::int64_t line_number() const noexcept { return line_no_; }

 private:
  bool read_line();
  std::istream* in_;
  std::string name_;
  std::string line_{};
  bool have_pending_ = false;
  bool eof_ = false;
  std::int64_t line_no_ = 0;
  std::int64_t last_frame_ = -1;
  double last_time_s_ = 0.0;
  bool v2_ = false;
  bool centroid_frame_ = false;  ///< the current frame's first line had a centroid
};

/// True when `first_line` is the log's header (used to tell a log from a video).
[[nodiscard]] MVNAV_API bool is_mv_log_header(std::string_view first_line) noexcept;

}  // namespace mvnav
