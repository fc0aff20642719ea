#pragma once
// mvnav-odom's search-range checks for files: the known ranges of common encoders and the
// warning when many steps approach it. (The reference-interval path itself, re-encoding the
// decoded pictures, is mvnav::av::IntervalEncoder.)
#include <cstdint>
#include <string>
#include <string_view>

namespace mvnav::tools {

/// The search range, px, that FFmpeg's own encoder of this codec uses by default, for the
/// at-limit warning on files; 0 = not limited by a fixed range (see the .cpp).
[[nodiscard]] double known_search_range_px(std::string_view codec_name);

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
