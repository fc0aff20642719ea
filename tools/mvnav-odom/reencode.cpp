#include "reencode.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace mvnav::tools {
namespace {

/// search_limit_share() above which a P field is "at the limit" (as PlanarParams::at_limit_share's
/// default for the share of vectors).
constexpr double kAtLimitShare = 0.2;

}  // namespace

// Search ranges of the common encoders (FFmpeg 5.1 and x264 sources), as absolute limits on
// a vector (what can truncate a step):
//  - FFmpeg's mpegvideo encoders (mpeg4, mpeg1video, mpeg2video, h263p): AVCodecContext::me_range
//    0 means "no limit": get_limits() in motion_est.c bounds the EPZS search only by MAX_MV
//    (4096 sub-pel units) and by the frame (unrestricted MVs reach 16 px past the edge), and
//    the f_code is picked per frame from the vectors found (ff_get_best_fcode, f_code <= 7:
//    +-512 px for MPEG-4 quarter-pel). With me_range > 0 the limit is absolute, and a block
//    beyond it is coded intra (ff_fix_long_mvs) rather than truncated.
//  - libx264 (h264): --merange (default 16 px, kept by FFmpeg's wrapper unless me_range is set)
//    bounds the search around the motion-vector predictor, not the vector itself: coherent
//    floor motion carries the predictor along, so steps far beyond 16 px are found (a 50 cm/s
//    10 fps clip has 20 px vectors and reads 100.05 cm of 100). No fixed absolute range: 0.
//  - H.263 without the unrestricted-MV mode (FFmpeg's h263/h263p default): f_code is always 1,
//    vectors are limited to [-16, 15.5] px, longer ones become intra blocks.
double known_search_range_px(std::string_view codec_name) {
  if (codec_name == "h263") return 16.0;
  return 0.0;
}

Reencoder::Reencoder(const ReencoderOptions& options) : options_(options), me_range_px_(options.me_range_px) {
  if (options_.fixed_interval < 1)
    throw ConfigError(fmt::format("--reference-interval {}: must be at least 1", options_.fixed_interval));
  if (options_.automatic) {
    ReferenceIntervalParams p = options_.controller;
    // The controller resets to 1 at once when a median is near a known range (only when the
    // range leaves room above the band).
    if (me_range_px_ > 0 && 0.75 * me_range_px_ > p.max_motion_px) p.search_range_px = me_range_px_;
    controller_.emplace(p);
  }
  open_encoder();
}

void Reencoder::open_encoder() {
  av::EncoderOptions eo;
  eo.codec = "mpeg4";
  eo.width_px = options_.width_px;
  eo.height_px = options_.height_px;
  eo.frame_rate_hz = options_.frame_rate_hz > 0 ? options_.frame_rate_hz : 30.0;
  eo.me_range_px = me_range_px_;
  encoder_.reset();
  encoder_.emplace(eo);
}

int Reencoder::interval() const noexcept { return controller_ ? controller_->interval() : options_.fixed_interval; }

bool Reencoder::due(std::int64_t index, bool last) const {
  if (last_index_ < 0 || last) return true;
  return index - last_index_ >= interval();
}

void Reencoder::encode(std::int64_t index, double time_s, const GrayImage& picture, MotionField& out) {
  if (reopen_pending_) {
    // A new encoder starts with an I-frame: give it the previous picture first so that the
    // step to `picture` is still measured.
    open_encoder();
    encoder_->encode(reference_.view(), scratch_);
    reopen_pending_ = false;
  }
  encoder_->encode(picture.view(), out);
  out.set_frame_index(index);
  out.set_time_s(time_s);
  reference_ = picture;
  if (encoded_ == 0) first_index_ = index;
  last_index_ = index;
  ++encoded_;
}

void Reencoder::feedback(double median_px, const MotionField& field) {
  const bool near_limit = me_range_px_ > 0 && field.type() == PictureType::kP &&
                          ((std::isfinite(median_px) && median_px > 0.5 * me_range_px_) ||
                           search_limit_share(field, me_range_px_, options_.eval_top_fraction) > kAtLimitShare);
  // Near the range the vectors under-read the motion (truncated or intra-coded blocks), so
  // their median must not lengthen the interval: back to every frame instead.
  // A P field without any vector is all intra: usually a motion too large to match.
  const bool all_intra = field.type() == PictureType::kP && field.empty();
  if (controller_) {
    if (near_limit || all_intra)
      controller_->reset();
    else
      controller_->update(median_px);
  }
  // Auto, near the search range at every frame already: re-open with a doubled range.
  if (controller_ && me_range_px_ > 0 && me_range_px_ < options_.max_me_range_px && interval() == 1 && near_limit) {
    me_range_px_ = std::min(2 * me_range_px_, options_.max_me_range_px);
    ++range_raises_;
    reopen_pending_ = true;
    if (controller_) {
      ReferenceIntervalParams p = options_.controller;
      if (0.75 * me_range_px_ > p.max_motion_px) p.search_range_px = me_range_px_;
      controller_.emplace(p);  // at interval 1, like the one it replaces
    }
  }
}

double Reencoder::mean_interval() const noexcept {
  if (encoded_ < 2) return 1.0;
  return static_cast<double>(last_index_ - first_index_) / static_cast<double>(encoded_ - 1);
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

}  // namespace mvnav::tools
