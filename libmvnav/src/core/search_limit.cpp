#include "mvnav/search_limit.hpp"

#include <fmt/format.h>

#include <cmath>

namespace mvnav {

// Search ranges of the common encoders (FFmpeg 5.1 and x264 sources), as absolute limits on
// a vector (what can truncate a step):
//  - FFmpeg's mpegvideo encoders (mpeg4, mpeg1video, mpeg2video, h263p): AVCodecContext::me_range
//    0 means "no limit": get_limits() in motion_est.c bounds the EPZS search only by MAX_MV
//    (4096 sub-pel units) and by the frame (unrestricted MVs reach 16 px past the edge), and
//    the f_code is picked per frame from the vectors found (ff_get_best_fcode, f_code <= 7:
//    +-512 px for MPEG-4 quarter-pel). With me_range > 0 the limit is absolute, and a block
//    beyond it is coded intra (ff_fix_long_mvs) rather than truncated.
//  - libx264 (h264): --merange bounds the search around the motion-vector predictor, not the
//    vector itself: coherent floor motion carries the predictor along, so steps far beyond
//    the range are found. No fixed absolute range: 0.
//  - H.263 without the unrestricted-MV mode (FFmpeg's h263/h263p default): f_code is always 1,
//    vectors are limited to [-16, 15.5] px, longer ones become intra blocks.
double known_search_range_px(std::string_view codec_name) {
  if (codec_name == "h263") return 16.0;
  return 0.0;
}

void SearchLimitMonitor::add(double median_px, bool at_limit_status) {
  if (!(range_px_ > 0.0)) return;
  ++steps_;
  if (at_limit_status || (std::isfinite(median_px) && median_px > 0.75 * range_px_)) ++near_;
}

double SearchLimitMonitor::share() const noexcept {
  return steps_ > 0 ? static_cast<double>(near_) / static_cast<double>(steps_) : 0.0;
}

std::string SearchLimitMonitor::warning(const std::string& input, double max_share) const {
  if (steps_ == 0 || share() <= max_share) return {};
  return fmt::format(
      "warning: '{}': {} of {} steps ({:.0f} %) have their vectors near the encoder's search range ({:g} px): "
      "blocks beyond it are truncated or intra-coded, so these steps are unreliable (usually too short); record "
      "at a higher frame rate (or with a larger search range), or drive slower",
      input, near_, steps_, 100.0 * share(), range_px_);
}

}  // namespace mvnav
