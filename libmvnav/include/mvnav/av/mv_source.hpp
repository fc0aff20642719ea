#pragma once
/// @file mv_source.hpp  Motion fields from any video libavformat opens (file, raw stream,
/// device URL), decoded with FFmpeg's motion-vector export. No FFmpeg header reaches users.
#include "mvnav/export.hpp"
#include "mvnav/image.hpp"
#include "mvnav/motion_field.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace mvnav::av {

/// How to open and decode a source.
struct SourceOptions {
  /// Decoder threads. 1 = single-threaded; > 1 uses slice threads only (frame threads
  /// would add a frame of latency per thread).
  int threads = 1;
  /// Force a demuxer by name ("v4l2", "h264", ...); empty = probe.
  std::string input_format{};
  /// Demuxer options, e.g. {"video_size","320x240"}, {"framerate","10"}, {"input_format","h264"}.
  std::vector<std::pair<std::string, std::string>> demuxer_options{};
  /// Frames a second thread decodes ahead of next() (0 = none: decoded in next()). For
  /// recordings, so decoding and analysis overlap; a live source would only add latency.
  int decode_ahead_frames = 0;
  /// Frame rate assumed when the stream has no usable timestamps or rate, Hz.
  double fallback_frame_rate_hz = 25.0;
};

/// Frames decoded so far, and the stream's frame count when the container knows it.
struct Progress {
  std::int64_t frames_done = 0;
  std::optional<std::int64_t> frames_total{};
};

/// True when FFmpeg's decoder for this codec (by FFmpeg codec name, e.g. "h264",
/// "mpeg4", "hevc") exports motion vectors: h264, mpeg1video, mpeg2video, mpeg4, h263
/// (and h263p/h263i, flv1, msmpeg4v1-3, wmv1-2, which share the same decoder core).
[[nodiscard]] MVNAV_API bool codec_exports_motion_vectors(std::string_view codec_name) noexcept;

/// A decoder yielding one MotionField per decoded frame, in display order.
/// Move-only; not thread-safe (use one per thread; with decode_ahead_frames it runs its own
/// decoding thread, joined when it is destroyed).
class MVNAV_API MvSource {
 public:
  /// Opens `url` and its first video stream.
  /// Throws IoError (cannot open / no video stream) or DecodeError (the codec cannot
  /// export motion vectors, or the decoder does not open), naming the url.
  [[nodiscard]] static MvSource open(const std::string& url, const SourceOptions& options = {});
  /// Opens a video held in memory (a whole file: container or raw stream, probed unless
  /// options.input_format names a demuxer); `name` stands for the url in messages and url().
  /// Nothing outside the bytes is opened (a playlist's entries are refused). The bytes are
  /// not copied: `data` must outlive the MvSource. Throws as open().
  [[nodiscard]] static MvSource open_memory(std::span<const std::uint8_t> data, const SourceOptions& options = {},
                                            std::string name = "<memory>");

  MvSource(MvSource&&) noexcept;
  MvSource& operator=(MvSource&&) noexcept;
  MvSource(const MvSource&) = delete;
  MvSource& operator=(const MvSource&) = delete;
  ~MvSource();

  /// Decodes the next frame into `out` (reusing its storage). When `luma` is given it
  /// receives the frame's luma plane. Returns false at the end of the stream.
  /// Throws DecodeError when the stream is corrupt beyond what the decoder conceals.
  bool next(MotionField& out, GrayImage* luma = nullptr);
  /// Convenience form of next(); allocates a new field per call.
  [[nodiscard]] std::optional<MotionField> next();

  [[nodiscard]] const std::string& url() const noexcept;
  /// FFmpeg's name of the stream's codec ("h264", "mpeg4", ...).
  [[nodiscard]] std::string codec_name() const;
  [[nodiscard]] int width_px() const noexcept;
  [[nodiscard]] int height_px() const noexcept;
  /// Nominal frame rate, Hz (the fallback when the stream does not say).
  [[nodiscard]] double frame_rate_hz() const noexcept;
  [[nodiscard]] Progress progress() const noexcept;
  /// Packets the decoder rejected as corrupt (concealed errors are not counted).
  [[nodiscard]] std::int64_t corrupt_packets() const noexcept;

 private:
  struct Impl;
  explicit MvSource(std::unique_ptr<Impl> impl) noexcept;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mvnav::av
