#include "mvnav/av/interval_odometry.hpp"

#include <fmt/format.h>

namespace mvnav::av {

IntervalOdometry::IntervalOdometry(OdometryRun& run, const IntervalEncoderOptions& options)
    : run_(run), options_(options), encoder_(options), planar_params_(run.params().pipeline.planar) {}

void IntervalOdometry::push(double time_s, const GrayImage& picture, const StepSink& sink) {
  if (holding_) analyse(next_index_ - 1, false, sink);
  if (picture.width_px != options_.width_px || picture.height_px != options_.height_px) {
    // Odd sizes: crop to the even size the encoder takes.
    held_ = GrayImage(options_.width_px, options_.height_px);
    for (int y = 0; y < held_.height_px; ++y)
      for (int x = 0; x < held_.width_px; ++x) held_.at(x, y) = picture.at(x, y);
  } else {
    held_ = picture;
  }
  held_time_s_ = time_s;
  holding_ = true;
  ++next_index_;
}

void IntervalOdometry::finish(const StepSink& sink) {
  if (!holding_) return;
  holding_ = false;
  analyse(next_index_ - 1, true, sink);
}

void IntervalOdometry::analyse(std::int64_t index, bool last, const StepSink& sink) {
  if (!encoder_.due(index, last)) {
    encoder_.hold(index, held_time_s_, held_);
    return;
  }
  encoder_.encode(index, held_time_s_, held_, encoded_);
  if (!encoder_.should_remeasure(probe(encoded_), encoded_)) {
    encoder_.feedback(record(encoded_, held_, sink), encoded_);
    return;
  }
  // A long step that failed (mostly intra blocks, or a wrong match): its frames one by one.
  pending_step_.reset();
  pending_meter_.reset();
  const auto& steps = encoder_.remeasure();
  PlanarStep fit;
  for (const auto& s : steps) fit = record(s.field, s.picture, sink);
  if (!steps.empty()) encoder_.feedback(fit, steps.back().field);
}

void IntervalOdometry::start(const MotionField& field) {
  const CameraSetup& setup = run_.camera_for(field);
  if (planar_ || thesis_) return;
  planar_params_.exact_positions = !run_.rectifier().is_identity();
  if (run_.planar())
    planar_.emplace(setup, planar_params_);
  else
    thesis_.emplace(setup, run_.params().pipeline.thesis);
}

const PlanarStep& IntervalOdometry::probe(const MotionField& field) {
  start(field);
  if (planar_) return *(pending_step_ = planar_->measure(field));
  if (!step_meter_) step_meter_.emplace(planar_params_);
  return *(pending_meter_ = step_meter_->estimate(run_.rectifier().apply(field), run_.ideal_lut()));
}

PlanarStep IntervalOdometry::record(const MotionField& field, const GrayImage& picture, const StepSink& sink) {
  start(field);
  frame_ = PipelineFrame{};
  frame_.frame_index = field.frame_index();
  frame_.time_s = field.time_s();
  frame_.type = field.type();
  frame_.field = &field;
  if (planar_) {
    frame_.planar = planar_->apply(pending_step_ ? *pending_step_ : planar_->measure(field));
    pending_step_.reset();
    frame_.step = to_odometry_step(frame_.planar);
    frame_.pose = planar_->pose(), frame_.distance_m = planar_->distance_m(), frame_.turn_rad = planar_->turn_rad();
  } else {
    const bool debug = run_.params().pipeline.thesis_debug;
    frame_.step = thesis_->update(field, debug ? &debug_ : nullptr);
    frame_.debug = debug ? &debug_ : nullptr;
    frame_.pose = thesis_->pose(), frame_.distance_m = thesis_->distance_m(), frame_.turn_rad = thesis_->turn_rad();
  }
  sink(run_.record(frame_, field, field), picture);
  // The interval follows the planar fit's image motion of the step, whatever the method: the
  // raw median of a slow robot's vectors is 0 (most round to zero) and would hold the
  // interval as if the robot were still.
  PlanarStep fit;  // model_motion_px NaN: unknown
  if (planar_) {
    fit = frame_.planar;
  } else if (field.type() != PictureType::kI) {
    if (!step_meter_) step_meter_.emplace(planar_params_);
    fit = pending_meter_ ? *pending_meter_ : step_meter_->estimate(run_.rectifier().apply(field), run_.ideal_lut());
  }
  pending_meter_.reset();
  return fit;
}

std::string IntervalOdometry::summary(std::int64_t camera_frames) const {
  std::string text = fmt::format(", re-encoded with mpeg4 ({} of {} camera frames), mean reference interval {:.2f} "
                                 "frames ({})",
                                 encoder_.frames_encoded(), camera_frames, encoder_.mean_interval(),
                                 options_.automatic ? "auto" : "fixed");
  if (encoder_.remeasured_steps() > 0)
    text += fmt::format(", {} step{} re-measured frame by frame", encoder_.remeasured_steps(),
                        encoder_.remeasured_steps() == 1 ? "" : "s");
  if (encoder_.me_range_px() > 0)
    text += fmt::format(", search range {} px (raised {} times)", encoder_.me_range_px(), encoder_.range_raises());
  return text;
}

}  // namespace mvnav::av
