#include "mvnav/av/interval_encoder.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <utility>

namespace mvnav::av {
namespace {

/// The controller's params with the encoder's search range when it leaves room above the band
/// (then a motion near it drops the interval to 1 at once).
ReferenceIntervalParams with_range(ReferenceIntervalParams p, int me_range_px) {
  if (me_range_px > 0 && 0.75 * me_range_px > p.max_motion_px) p.search_range_px = me_range_px;
  return p;
}

}  // namespace

IntervalEncoder::IntervalEncoder(const IntervalEncoderOptions& options)
    : options_(options), me_range_px_(options.me_range_px) {
  if (options_.fixed_interval < 1)
    throw ConfigError(fmt::format("reference interval {}: must be at least 1", options_.fixed_interval));
  if (!(options_.max_sigma_px > 0.0))
    throw ConfigError(fmt::format("interval encoder: max_sigma_px must be > 0, got {}", options_.max_sigma_px));
  if (options_.automatic) controller_.emplace(with_range(options_.controller, me_range_px_));
  encoder_.emplace(open_encoder());
}

MvEncoder IntervalEncoder::open_encoder() const {
  EncoderOptions eo;
  eo.codec = "mpeg4";
  eo.width_px = options_.width_px;
  eo.height_px = options_.height_px;
  eo.frame_rate_hz = options_.frame_rate_hz > 0 ? options_.frame_rate_hz : 30.0;
  eo.me_range_px = me_range_px_;
  eo.codec_options = options_.codec_options;
  eo.motion_search = options_.motion_search;
  eo.texture_centroids = options_.texture_centroids;
  eo.texture_centroids_top_fraction = options_.eval_top_fraction;
  return MvEncoder(eo);
}

int IntervalEncoder::interval() const noexcept {
  return controller_ ? controller_->interval() : options_.fixed_interval;
}

bool IntervalEncoder::holding() const noexcept { return controller_.has_value() && options_.remeasure_failed_steps; }

bool IntervalEncoder::due(std::int64_t index, bool last) const {
  if (last_index_ < 0 || last) return true;
  return index - last_index_ >= interval();
}

void IntervalEncoder::hold(std::int64_t index, double time_s, const GrayImage& picture) {
  if (!holding()) return;
  if (step_closed_) {
    held_.clear();
    step_closed_ = false;
  }
  held_.push_back({index, time_s, picture});
}

void IntervalEncoder::encode(std::int64_t index, double time_s, const GrayImage& picture, MotionField& out) {
  if (step_closed_) held_.clear();  // no frame skipped since the last step
  step_closed_ = true;
  if (reopen_pending_) {
    // A new encoder starts with an I-frame: give it the previous picture first so that the
    // step to `picture` is still measured.
    encoder_.reset();
    encoder_.emplace(open_encoder());
    encoder_->encode(reference_.view(), scratch_);
    reopen_pending_ = false;
  }
  encoder_->encode(picture.view(), out);
  out.set_frame_index(index);
  out.set_time_s(time_s);
  if (holding()) step_reference_ = std::move(reference_);
  reference_ = picture;
  step_index_ = index;
  step_time_s_ = time_s;
  if (encoded_ == 0) first_index_ = index;
  last_index_ = index;
  ++encoded_;
}

bool IntervalEncoder::failed(const PlanarStep& step) const noexcept {
  return !std::isfinite(step.model_motion_px) || step.sigma_px > options_.max_sigma_px;
}

bool IntervalEncoder::should_remeasure(const PlanarStep& step, const MotionField& field) const {
  return holding() && step_closed_ && !held_.empty() && field.type() == PictureType::kP &&
         field.frame_index() == step_index_ && failed(step) && !step_reference_.pixels.empty();
}

const std::vector<IntervalEncoder::Step>& IntervalEncoder::remeasure() {
  steps_.clear();
  if (held_.empty() || step_reference_.pixels.empty()) return steps_;
  encoder_.reset();
  encoder_.emplace(open_encoder());
  encoder_->encode(step_reference_.view(), scratch_);  // the I-frame: the step's reference
  reopen_pending_ = false;
  auto add = [&](std::int64_t index, double time_s, GrayImage picture) {
    Step s;
    encoder_->encode(picture.view(), s.field);
    s.field.set_frame_index(index);
    s.field.set_time_s(time_s);
    s.picture = std::move(picture);
    steps_.push_back(std::move(s));
  };
  for (Held& h : held_) add(h.index, h.time_s, std::move(h.picture));
  add(step_index_, step_time_s_, reference_);
  encoded_ += static_cast<std::int64_t>(held_.size());  // k fields replace one
  held_.clear();
  ++remeasured_;
  if (controller_) controller_->reset();
  return steps_;
}

void IntervalEncoder::feedback(const PlanarStep& step, const MotionField& field) {
  const double motion_px = step.model_motion_px;
  const bool p_field = field.type() == PictureType::kP;
  const bool near_limit = near_search_range(field, motion_px, me_range_px_, options_.eval_top_fraction);
  if (controller_) {
    // Near the range the vectors under-read the motion (truncated or intra-coded blocks), so
    // they must not lengthen the interval; a long P step that failed (mostly intra blocks or
    // a wrong match: usually a motion too large to match) likewise: back to every frame.
    if (near_limit || (p_field && failed(step) && controller_->interval() > 1) ||
        (p_field && field.empty()))
      controller_->reset();
    else
      controller_->update(motion_px);
  }
  // Automatic, near the search range at every frame already: re-open with a doubled range.
  if (controller_ && me_range_px_ > 0 && me_range_px_ < options_.max_me_range_px && interval() == 1 && near_limit) {
    me_range_px_ = std::min(2 * me_range_px_, options_.max_me_range_px);
    ++range_raises_;
    reopen_pending_ = true;
    controller_.emplace(with_range(options_.controller, me_range_px_));  // at interval 1, like the one it replaces
  }
}

double IntervalEncoder::mean_interval() const noexcept {
  if (encoded_ < 2) return 1.0;
  return static_cast<double>(last_index_ - first_index_) / static_cast<double>(encoded_ - 1);
}

}  // namespace mvnav::av
