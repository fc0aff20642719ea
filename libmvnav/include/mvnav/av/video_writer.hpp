#pragma once
/// @file video_writer.hpp  RGB frames -> a video file through libavcodec (YUV 4:2:0 via
/// swscale) and libavformat. For overlay videos; not for analysis (use MvEncoder for that).
/// No FFmpeg header reaches users.
#include "mvnav/export.hpp"

#include <cstdint>
#include <memory>
#include <string>

namespace mvnav::av {

/// A non-owning view of an 8-bit RGB24 image (R, G, B per pixel, rows `stride_bytes` apart).
struct RgbView {
  int width_px = 0;
  int height_px = 0;
  const std::uint8_t* data = nullptr;
  int stride_bytes = 0;
};

/// Writes an RGB image as PNG (libavcodec's PNG encoder, RGB24), as "<path>.part" renamed to
/// `path` once complete. Throws IoError (cannot write), ConfigError (empty image) or
/// DecodeError (encoder failure), naming the path.
MVNAV_API void write_png_rgb(const std::string& path, const RgbView& image);

/// Video writer settings.
struct MVNAV_API VideoWriterOptions {
  /// FFmpeg encoder name: "mpeg4" (always available), "libx264", "mpeg2video", ...
  std::string codec = "mpeg4";
  double frame_rate_hz = 10.0;  ///< > 0
  /// Quantiser for the mpeg family (qscale 1..31, lower = better; 0 = 3), crf for libx264
  /// (0..51; 0 = 20).
  int quality = 0;
  /// Frames between I-frames (0 = 12).
  int gop_frames = 0;
  /// Encoder threads (1 = single-threaded).
  int threads = 1;
  /// Encode on a second thread: write() converts the frame to YUV 4:2:0 on the caller's
  /// thread and queues it (at most 3 frames in flight); an encoder or write error then
  /// surfaces from a later write() or from finish(). False encodes inside write().
  bool background = true;
  /// Throws ConfigError naming the field when a value is out of range.
  void validate() const;
};

/// Encodes RGB frames of one fixed size into a file whose container is chosen from the
/// extension (.mp4, .mkv, .avi, ...). The file is written as "<path>.part" and renamed by
/// finish(); without finish() (an exception, an abandoned writer) the partial file is
/// deleted. Move-only; not thread-safe.
class MVNAV_API VideoWriter {
 public:
  /// Opens encoder and file. Width and height must be positive and even (4:2:0).
  /// Throws ConfigError (bad size/options, unknown extension), DecodeError (encoder) or
  /// IoError (cannot create the file), naming the path.
  VideoWriter(const std::string& path, int width_px, int height_px, const VideoWriterOptions& options = {});
  VideoWriter(VideoWriter&&) noexcept;
  VideoWriter& operator=(VideoWriter&&) noexcept;
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;
  ~VideoWriter();

  /// Appends one frame (shown for 1 / frame_rate_hz), converted to YUV 4:2:0 (BT.601,
  /// limited range, chroma averaged over 2 x 2 pixels). Throws ConfigError when its size
  /// differs from the writer's, IoError/DecodeError on encoder or write failures (after
  /// which, as after any exception here, the writer is closed and the partial file deleted).
  void write(const RgbView& frame);
  /// Flushes the encoder, writes the trailer and renames the file. Idempotent.
  void finish();

  [[nodiscard]] std::int64_t frames_written() const noexcept;
  [[nodiscard]] const std::string& path() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mvnav::av
