#pragma once
// mvnav-odom's reference-interval path: the input's decoded pictures re-encoded with
// mvnav::av::MvEncoder (mpeg4, quarter-pel), the encoder given only every k-th camera frame
// (k fixed or chosen by mvnav::ReferenceIntervalController), and the encoder's search range
// raised when steps at interval 1 approach it. Plus the search-range warning for files.
#include "mvnav/av/mv_encoder.hpp"
#include "mvnav/image.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/reference_interval.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace mvnav::tools {

/// The search range, px, that FFmpeg's own encoder of this codec uses by default, for the
/// at-limit warning on files; 0 = not limited by a fixed range (see the .cpp).
[[nodiscard]] double known_search_range_px(std::string_view codec_name);

struct ReencoderOptions {
  bool automatic = false;       ///< ReferenceIntervalController chooses k
  int fixed_interval = 1;       ///< k when not automatic (>= 1)
  ReferenceIntervalParams controller{};
  int me_range_px = 0;          ///< 0 = codec default (no range raising)
  int max_me_range_px = 64;     ///< the range is doubled up to this
  double eval_top_fraction = 0.4;  ///< the method's evaluated area, for search_limit_share()
  int width_px = 320;
  int height_px = 240;
  double frame_rate_hz = 30.0;
};

/// Chooses which camera frames to encode and encodes them. Not thread-safe.
class Reencoder {
 public:
  explicit Reencoder(const ReencoderOptions& options);
  /// Whether camera frame `index` (0-based, consecutive) is due: the first frame, `last`
  /// (the final camera frame, so that no motion at the end is lost), or interval() frames
  /// after the previous encoded one.
  [[nodiscard]] bool due(std::int64_t index, bool last) const;
  /// Encodes camera frame `index` taken at `time_s`; `out` gets its field with the camera
  /// frame's index and time.
  void encode(std::int64_t index, double time_s, const GrayImage& picture, MotionField& out);
  /// The step just encoded measured `median_px` (NaN = unknown: intra frame, no vectors)
  /// and its field is `field`. Auto: updates the interval and, at interval 1 with the median
  /// above half the search range or more than 20 % of the vectors within 1 px of it, re-opens
  /// the encoder with double the range (up to max_me_range_px) before the next frame.
  void feedback(double median_px, const MotionField& field);

  [[nodiscard]] int interval() const noexcept;
  /// Mean camera frames per encoded step (1 before the second encoded frame).
  [[nodiscard]] double mean_interval() const noexcept;
  [[nodiscard]] std::int64_t frames_encoded() const noexcept { return encoded_; }
  /// The encoder's current search range, px (0 = codec default).
  [[nodiscard]] int me_range_px() const noexcept { return me_range_px_; }
  /// How often the encoder was re-opened with a doubled range.
  [[nodiscard]] int range_raises() const noexcept { return range_raises_; }

 private:
  void open_encoder();
  ReencoderOptions options_;
  std::optional<ReferenceIntervalController> controller_;
  std::optional<av::MvEncoder> encoder_;
  GrayImage reference_;           ///< the last encoded picture (to prime a re-opened encoder)
  MotionField scratch_;
  int me_range_px_ = 0;
  int range_raises_ = 0;
  bool reopen_pending_ = false;
  std::int64_t encoded_ = 0;
  std::int64_t first_index_ = 0;
  std::int64_t last_index_ = -1;
};

/// Counts steps near the encoder's search range and prints one warning at the end.
class SearchLimitMonitor {
 public:
  /// `range_px` 0 = unknown: nothing is counted.
  explicit SearchLimitMonitor(double range_px) : range_px_(range_px) {}
  /// One P step: its median |motion| (px) and whether the planar fit flagged it at the limit.
  void add(double median_px, bool at_limit_status);
  /// Share of counted steps near the limit, [0, 1].
  [[nodiscard]] double share() const noexcept;
  /// The warning line (empty when at most `max_share` of the steps were near the limit).
  [[nodiscard]] std::string warning(const std::string& input, double max_share = 0.2) const;

 private:
  double range_px_ = 0.0;
  std::int64_t steps_ = 0;
  std::int64_t near_ = 0;
};

}  // namespace mvnav::tools
