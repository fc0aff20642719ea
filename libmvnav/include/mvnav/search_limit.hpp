#pragma once
/// @file search_limit.hpp  Whether a recording's steps approach its encoder's motion search
/// range: the known ranges of common encoders, and a counter of the steps near the range with
/// the warning a run reports at its end. Pure; not thread-safe.
#include "mvnav/export.hpp"

#include <cstdint>
#include <string>
#include <string_view>

namespace mvnav {

/// The search range, px, that FFmpeg's own encoder of this codec uses by default, for the
/// at-limit warning on files; 0 = not limited by a fixed range (see search_limit.cpp).
[[nodiscard]] MVNAV_API double known_search_range_px(std::string_view codec_name);

/// Counts steps near an encoder's search range.
class MVNAV_API SearchLimitMonitor {
 public:
  /// `range_px` 0 = unknown: nothing is counted.
  explicit SearchLimitMonitor(double range_px = 0.0) : range_px_(range_px) {}
  /// One P step: its median |motion| (px; NaN = unknown) and whether the estimator flagged
  /// it at the limit.
  void add(double median_px, bool at_limit_status);
  [[nodiscard]] double range_px() const noexcept { return range_px_; }
  /// Steps counted, and those near the limit.
  [[nodiscard]] std::int64_t steps() const noexcept { return steps_; }
  [[nodiscard]] std::int64_t near_limit() const noexcept { return near_; }
  /// Share of counted steps near the limit, [0, 1].
  [[nodiscard]] double share() const noexcept;
  /// The warning line naming `input` (empty when at most `max_share` of the steps were near
  /// the limit).
  [[nodiscard]] std::string warning(const std::string& input, double max_share = 0.2) const;

 private:
  double range_px_ = 0.0;
  std::int64_t steps_ = 0;
  std::int64_t near_ = 0;
};

}  // namespace mvnav
