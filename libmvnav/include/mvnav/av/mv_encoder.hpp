#pragma once
/// @file mv_encoder.hpp  The live path (thesis Fig. 6.1): raw frames -> encoder ->
/// decoder with vector export -> one MotionField per frame, with zero frame delay.
#include "mvnav/export.hpp"
#include "mvnav/image.hpp"
#include "mvnav/motion_field.hpp"

#include <cstdint>
#include <memory>
#include <string>

namespace mvnav::av {

/// Encoder settings. Whatever the codec, the encoder is set up for clean motion fields:
/// P-frames only (no B-frames), one reference frame, no lookahead, scene-cut I-frames
/// off, quarter-pel where the codec has it (mpeg4 qpel, H.264).
/// The mpeg family's motion search (ignored by libx264, whose preset decides).
enum class MotionSearch : std::uint8_t {
  /// SAD, diamond 2: what the precipice detector's thresholds and benches were measured with
  /// (mvnav-cliff, LiveSource, mvnav-sim, mvnav-capture).
  kSad,
  /// SATD (Hadamard-transformed differences) for the full- and quarter-pel search, diamond 4:
  /// better odometry at more encoder CPU (docs/decisions.md). IntervalEncoder's default.
  kSatd,
};

struct MVNAV_API EncoderOptions {
  /// "mpeg4" (quarter-pel), "libx264" (alias "h264"), "mpeg2video",
  /// "h263" (H.263+ is used when the size is not a standard H.263 size).
  std::string codec = "mpeg4";
  int width_px = 320;
  int height_px = 240;
  double frame_rate_hz = 10.0;
  /// Quantiser: 0 = codec default (mpeg family qscale 2, libx264 crf 23). mpeg family
  /// 1..31 (qscale), libx264 0..51 (crf).
  int quality = 0;
  /// Frames between I-frames; 0 = one I-frame at the start only.
  int gop_frames = 0;
  /// Motion search range, px; 0 = codec default.
  int me_range_px = 0;
  /// Also write the encoded stream here (container from the extension; empty = no file).
  std::string output_path{};
  /// Encoder threads (slice threads for libx264; 1 = single-threaded).
  int threads = 1;
  /// Motion search of the mpeg family (codec_options may still override its keys).
  MotionSearch motion_search = MotionSearch::kSad;
  /// Give each field the texture centroids of its blocks (texture_centroid.hpp), computed
  /// from the input picture: the planar estimator then compares each vector with the motion
  /// at that point. IntervalEncoder's default.
  bool texture_centroids = false;
  /// Only for blocks whose centre is at or below this fraction of the height (the planar
  /// estimator's eval_top_fraction), in [0, 1): the rest get none computed (offset 0).
  double texture_centroids_top_fraction = 0.0;
  /// Extra encoder AVOptions, "key=value:key=value" (e.g. "dia_size=2:cmp=sad"); applied
  /// after, and so overriding, the settings above. Unknown keys are an error when opening.
  std::string codec_options{};

  /// Throws ConfigError naming the field when a value is out of range.
  void validate() const;
};

/// Encoder plus decoder. Move-only; not thread-safe.
class MVNAV_API MvEncoder {
 public:
  /// Opens encoder, decoder and (optionally) the output file.
  /// Throws ConfigError (bad options, including settings the encoder refuses) or
  /// DecodeError/IoError (codec or file failures).
  explicit MvEncoder(const EncoderOptions& options);
  MvEncoder(MvEncoder&&) noexcept;
  MvEncoder& operator=(MvEncoder&&) noexcept;
  MvEncoder(const MvEncoder&) = delete;
  MvEncoder& operator=(const MvEncoder&) = delete;
  /// Without finish() (e.g. while an exception unwinds) the partial output file is deleted:
  /// the file appears under its name only once finish() completed it.
  ~MvEncoder();

  /// Encodes `frame` (gray or YUV 4:2:0 of the configured size) as the next frame and
  /// returns its motion field (frame index from 0, time = index / frame rate).
  /// Precondition: frame size equals the options' size (throws ConfigError otherwise).
  const MotionField& encode(const ImageView& frame);
  /// Same, into a caller-owned field.
  void encode(const ImageView& frame, MotionField& out);
  /// Flushes the encoder and writes the file trailer. Idempotent.
  void finish();

  [[nodiscard]] std::int64_t frames_encoded() const noexcept;
  /// Bytes of encoded video produced so far.
  [[nodiscard]] std::int64_t bytes_encoded() const noexcept;
  /// Name of the FFmpeg encoder actually used (e.g. "h263p" for a 320x240 "h263").
  [[nodiscard]] std::string encoder_name() const;
  [[nodiscard]] const EncoderOptions& options() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mvnav::av
