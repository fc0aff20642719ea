#include "mvnav/pipeline.hpp"

#include "mvnav/error.hpp"
#include "mvnav/texture_centroid.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace mvnav {

OdometryMethod parse_odometry_method(std::string_view name, std::string_view label) {
  if (name == "planar") return OdometryMethod::kPlanar;
  if (name == "thesis") return OdometryMethod::kThesis;
  throw ConfigError(fmt::format("{} {}: expected planar or thesis", label, name));
}

const char* to_string(StepPath path) noexcept {
  switch (path) {
    case StepPath::kDecoded: return "decoded";
    case StepPath::kRefined: return "refined";
    case StepPath::kLongBaseline: return "long-baseline";
    case StepPath::kAnchor: return "anchor";
  }
  return "?";
}

OdometryPipelineParams odometry_pipeline_params(OdometryMethod method, const VOdometryParams& thesis) {
  OdometryPipelineParams p;
  p.method = method;
  p.thesis = thesis;
  if (thesis.eval_top_fraction != VOdometryParams{}.eval_top_fraction) p.planar.eval_top_fraction = thesis.eval_top_fraction;
  p.planar.drop_leaving_blocks = thesis.drop_leaving_blocks;
  return p;
}

void OdometryPipelineParams::validate() const {
  if (method != OdometryMethod::kPlanar && method != OdometryMethod::kThesis)
    throw ConfigError(fmt::format("odometry pipeline: unknown method {}", static_cast<int>(method)));
  planar.validate();
  thesis.validate();
  refine.validate();
  if (max_baseline_frames < 0 || max_baseline_frames > LongBaselineParams{}.max_frames + 3)
    throw ConfigError(fmt::format("odometry pipeline: max_baseline_frames must be 0..15, got {}", max_baseline_frames));
}

OdometryPipeline::OdometryPipeline(const CameraSetup& setup, const OdometryPipelineParams& params)
    : setup_(setup), params_(params), ideal_lut_(setup.ideal()), normaliser_(params.refine) {
  params_.validate();
  if (params_.method == OdometryMethod::kPlanar) {
    planar_.emplace(setup_, params_.planar);
    if (params_.max_baseline_frames >= 2) {
      LongBaselineParams lp;
      lp.max_frames = params_.max_baseline_frames;
      long_baseline_.emplace(lp);
    }
  } else {
    thesis_.emplace(setup_, params_.thesis);
  }
}

bool OdometryPipeline::usable_picture(const MotionField& raw, const GrayImage* picture) const noexcept {
  return picture != nullptr && params_.refine.iterations > 0 && picture->width_px == raw.width_px() &&
         picture->height_px == raw.height_px();
}

std::optional<Pose2> OdometryPipeline::last_planar_step() const {
  if (!planar_ || planar_->last_step().status != PlanarStatus::kOk) return std::nullopt;
  const PlanarStep& ls = planar_->last_step();
  return Pose2{ls.forward_m, ls.lateral_m, ls.yaw_rad};
}

bool OdometryPipeline::anchor_due(const MotionField& raw, const PlanarStep& one) {
  const bool anchor = raw.type() == PictureType::kI || raw.type() == PictureType::kP;
  if (raw.type() == PictureType::kI) intra_before_ = last_intra_, last_intra_ = raw.frame_index();
  if (!anchor) return false;
  const std::int64_t d = raw.frame_index() - last_anchor_;
  const bool after_b = last_anchor_ >= 0 && d >= 2 && d <= long_baseline_->history();
  last_anchor_before_ = last_anchor_;
  last_anchor_ = raw.frame_index();
  if (after_b || !recent_anchors_.empty()) recent_anchors_.push_front(raw.frame_index());  // B streams only
  if (recent_anchors_.size() > 8) recent_anchors_.pop_back();
  if (after_b) return true;
  // No B-frames: every few frames of fast motion, an I/P frame is measured against the key
  // picture a few frames back, which bounds how far one-frame errors add up.
  const LongBaselineParams& lp = long_baseline_->params();
  // A frame or two reading far too little (rows the codec copied) must not end the keys: the
  // last key span's motion counts too.
  const double one_px = one.status == PlanarStatus::kOk ? one.model_motion_px : planar_->last_step().model_motion_px;
  const double px = std::max(std::isfinite(one_px) ? one_px : 0.0, key_motion_px_);
  if (lp.key_motion_px <= 0 || !(px >= lp.slow_motion_px) || last_key_ < 0) {
    last_key_ = raw.frame_index();
    return false;
  }
  const int n = std::clamp(static_cast<int>(std::ceil(lp.key_motion_px / px)), 2, lp.max_key_frames);
  const std::int64_t k = raw.frame_index() - last_key_;
  if (k < n) return false;
  last_key_ = raw.frame_index();
  if (k > long_baseline_->history()) return false;
  last_anchor_before_ = raw.frame_index() - k;
  return true;
}

std::int64_t OdometryPipeline::intra_back(const MotionField& raw) const noexcept {
  const std::int64_t intra = last_intra_ == raw.frame_index() ? intra_before_ : last_intra_;
  return intra < 0 ? 0 : raw.frame_index() - intra;
}

bool OdometryPipeline::measure_anchor(const MotionField& raw, const GrayImage& picture, int top_px,
                                      const PlanarStep& one, PlanarStep& out) {
  // Seeded by the poses since the key picture and this frame's fit (or, without an estimate,
  // the motion carried on).
  const PlanarStep& seed = one.status == PlanarStatus::kOk ? one : planar_->last_step();
  auto against = [&](int d) {
    // Searches that keep failing are made less often (SearchOdds): the frame keeps its own
    // field's step then.
    SearchOdds& odds = recent_anchors_.empty() ? key_search_odds_ : anchor_search_odds_;
    const bool search = odds.worth();
    const bool back = normaliser_.measure_back(d, long_baseline_->predicted(d, seed), long_field_, top_px, search);
    if (search) odds.record(normaliser_.last_back());
    if (!back) return false;
    if (params_.planar.use_texture_centroids) compute_texture_centroids(picture.view(), long_field_, top_px);
    const PlanarStep measured = planar_->measure(long_field_);
    if (!long_baseline_->anchor_step(d, measured, seed, long_field_.size(), out)) return false;
    anchor_velocity_ = step_fraction(measured, d);
    frame_.key_frames_back = d;
    return true;
  };
  // After B-frames the I picture, when near: P pictures carry the coding errors of those
  // they were predicted from (see measure_long), an I picture only its own.
  const int d = static_cast<int>(raw.frame_index() - last_anchor_before_);
  const std::int64_t di = intra_back(raw);
  const double near_px = long_baseline_->params().intra_anchor_motion_px;
  const bool intra = !recent_anchors_.empty() && near_px > 0.0 && di > d && di <= long_baseline_->history() &&
                     static_cast<double>(di) * seed.model_motion_px <= near_px;
  if (!(intra && against(static_cast<int>(di))) && !against(d)) return false;
  key_motion_px_ = anchor_velocity_.model_motion_px;
  ++anchor_steps_;
  frame_.path = StepPath::kAnchor;
  return true;
}

bool OdometryPipeline::measure_long(const MotionField& raw, const GrayImage& picture, int top_px,
                                    const PlanarStep& one, PlanarStep& out) {
  int d = long_baseline_->baseline(one);
  // With B-frames, the key is the first I/P picture at least that far back: better coded.
  if (d >= 2)
    for (const std::int64_t a : recent_anchors_)
      if (const std::int64_t k = raw.frame_index() - a; k >= d) {
        if (k <= long_baseline_->history()) d = static_cast<int>(k);
        break;
      }
  // Better still the last I picture, when far enough and kept: a P picture's detail is copied
  // from the one before, so its errors add up until the next I-frame (ffmpeg's MPEG-4 at its
  // default rate: 0.3 px behind the floor three P-frames on; docs/decisions.md).
  if (const std::int64_t k = intra_back(raw); d >= 2 && k >= d && k <= long_baseline_->history()) d = static_cast<int>(k);
  // No whole-picture search: a slow frame's fit predicts its motion to a pixel or two, so where
  // that finds nothing (a cut, the camera covered) the costly search finds nothing either.
  if (d < 2 || !normaliser_.measure_back(d, long_baseline_->predicted(d, one), long_field_, top_px, false))
    return false;
  if (params_.planar.use_texture_centroids) compute_texture_centroids(picture.view(), long_field_, top_px);
  if (!long_baseline_->step(d, planar_->measure(long_field_), one, out)) return false;
  ++long_steps_;
  frame_.path = StepPath::kLongBaseline;
  frame_.key_frames_back = d;
  return true;
}

PlanarStep OdometryPipeline::measure_planar(const MotionField& raw, const GrayImage& picture, int top_px) {
  const PlanarStep one = planar_->measure(field_);
  const bool anchor = anchor_due(raw, one);
  PlanarStep st;
  if (measure_long(raw, picture, top_px, one, st)) return st;
  // An I/P frame after B-frames (or a key frame of fast motion): measured against the last
  // I/P (key) picture, it corrects what the frames between read; at a low rate those may be
  // copies and blends that match nothing well.
  if (anchor && measure_anchor(raw, picture, top_px, one, st)) return st;
  return one;
}

void OdometryPipeline::apply_planar(const PlanarStep& step) {
  const PlanarStep& st = planar_->apply(step);
  frame_.planar = st;
  frame_.step = to_odometry_step(st);
  frame_.pose = planar_->pose();
  frame_.distance_m = planar_->distance_m();
  frame_.turn_rad = planar_->turn_rad();
  if (!long_baseline_) return;
  long_baseline_->record(planar_->pose(), st.model_motion_px);
  // Slower than the kept pictures reach: this frame becomes the key picture held beyond them
  // (with B-frames an I/P picture: better coded).
  const bool coded_well = recent_anchors_.empty() || frame_.type == PictureType::kI || frame_.type == PictureType::kP;
  if (frame_.path != StepPath::kDecoded && coded_well && st.status == PlanarStatus::kOk &&
      long_baseline_->key_due(st.model_motion_px) &&
      normaliser_.hold_key())
    long_baseline_->hold_key();
}

void OdometryPipeline::apply_thesis(const MotionField& field) {
  frame_.step = thesis_->update(field, params_.thesis_debug ? &debug_ : nullptr);
  frame_.debug = params_.thesis_debug ? &debug_ : nullptr;
  frame_.pose = thesis_->pose();
  frame_.distance_m = thesis_->distance_m();
  frame_.turn_rad = thesis_->turn_rad();
}

const PipelineFrame& OdometryPipeline::push(const MotionField& raw, const GrayImage* picture) {
  if (raw.width_px() != setup_.width_px || raw.height_px() != setup_.height_px)
    throw FormatError(fmt::format("odometry pipeline: frame {} is {}x{}, the camera setup's frames are {}x{}",
                                  raw.frame_index(), raw.width_px(), raw.height_px(), setup_.width_px,
                                  setup_.height_px));
  const bool planar = planar_.has_value();
  const bool pic = usable_picture(raw, picture);
  const double top_fraction = planar ? params_.planar.eval_top_fraction : params_.thesis.eval_top_fraction;
  const int top_px = static_cast<int>(top_fraction * raw.height_px());
  // The second seed of each block: the flow the last planar step predicts.
  const std::optional<Pose2> last = last_planar_step();
  if (pic && frames_with_pictures_++ == 0) normaliser_.set_camera(setup_);
  // The held key picture is gone without a picture, and is counted in frames: a gap ends it.
  if (long_baseline_ && (!pic || (last_frame_index_ >= 0 && raw.frame_index() != last_frame_index_ + 1)))
    long_baseline_->drop_key();
  last_frame_index_ = raw.frame_index();
  // Slow by the last step: the long measurement carries the step, this field only chooses,
  // seeds and checks it, from every third block (docs/decisions.md: no less accurate than every other).
  const bool slow = long_baseline_ && pic && long_baseline_->baseline(planar_->last_step()) >= 2;
  frame_ = PipelineFrame{};
  frame_.frame_index = raw.frame_index();
  frame_.time_s = raw.time_s();
  frame_.type = raw.type();
  frame_.refine = normaliser_.process(raw, pic ? picture : nullptr, field_, top_px, last ? &*last : nullptr, slow ? 3 : 1);
  frame_.path = pic ? StepPath::kRefined : StepPath::kDecoded;
  frame_.field = &field_;
  ++frames_;
  if (!planar) {
    apply_thesis(field_);
    return frame_;
  }
  if (params_.planar.use_texture_centroids && pic) compute_texture_centroids(picture->view(), field_, top_px);
  if (!pic) {
    // No pictures: the fit of the whole span the vectors cover, then one frame's share of it.
    frame_.field = &raw;
    apply_planar(step_fraction(planar_->measure(raw), std::max(1, frame_.refine.typical_distance())));
  } else if (long_baseline_) {
    apply_planar(measure_planar(raw, *picture, top_px));
    // The anchor's step also corrected what the B-frames carried: carry on its span's mean.
    if (frame_.path == StepPath::kAnchor) planar_->carry(anchor_velocity_);
  } else {
    apply_planar(planar_->measure(field_));
  }
  return frame_;
}

}  // namespace mvnav
