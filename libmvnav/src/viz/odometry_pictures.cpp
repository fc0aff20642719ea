#include "mvnav/viz/odometry_pictures.hpp"

#include "mvnav/error.hpp"
#include "mvnav/geometry.hpp"

#include <fmt/format.h>

namespace mvnav::viz {

OdometryOverlayText overlay_text(const MotionField& field, StepStatus status, const OdometryRow& row) {
  OdometryOverlayText t;
  t.frame_index = field.frame_index();
  t.time_s = field.time_s();
  t.type = field.type();
  t.status = status;
  t.motion = row.motion;
  t.valid_blocks = row.valid_blocks;
  t.step_m = row.step_m;
  t.step_rad = row.step_rad;
  t.distance_m = row.distance_m;
  t.turn_rad = row.angle_rad;
  t.x_m = row.pose.x_m;
  t.y_m = row.pose.y_m;
  t.yaw_rad = row.pose.yaw_rad;
  return t;
}

OdometryPictureFrame picture_frame(const OdometryRunFrame& frame, const GrayImage* luma) {
  OdometryPictureFrame p;
  p.field = frame.field;
  p.luma = luma;
  p.classification = frame.classification;
  p.text = overlay_text(*frame.field, frame.status, frame.row);
  p.planar_uses = frame.planar_uses;
  if (frame.planar_uses != nullptr) p.planar_dominant = frame.frame->planar.dominant;
  return p;
}

OdometryPictures::OdometryPictures(const OdometryPicturesParams& params)
    : params_(params), pending_snapshots_(params.snapshots.begin(), params.snapshots.end()) {}

OdometryPictures::Painted OdometryPictures::add(const OdometryPictureFrame& frame, const CameraSetup& setup,
                                                double eval_top_fraction) {
  const std::int64_t n = frame.field->frame_index();
  last_frame_index_ = n;
  if (params_.map) {
    if (path_.empty()) path_.push_back(Pose2{});  // the start, before the first frame's step
    path_.push_back(Pose2{frame.text.x_m, frame.text.y_m, frame.text.yaw_rad});
  }
  if (!params_.wants_frames()) return {};
  const bool snap = pending_snapshots_.count(n) > 0 || (params_.snapshot_every > 0 && n % params_.snapshot_every == 0);
  if (!snap && !params_.video) return {};
  if (!overlay_) {
    OverlayStyle style;
    // Auto: x1 when writing a video (the 5x7 font stays legible), else about 640 px wide.
    style.scale = params_.scale != 0 ? params_.scale : (params_.video ? 1 : 0);
    overlay_.emplace(derive_geometry(setup), style, eval_top_fraction);
  }
  const GrayImage empty;
  const GrayImage& luma = frame.luma != nullptr ? *frame.luma : empty;
  if (frame.planar_uses != nullptr)
    overlay_->render_planar(luma, *frame.field, *frame.planar_uses, frame.planar_dominant, frame.text, canvas_);
  else
    overlay_->render(luma, *frame.field, frame.classification, frame.text, canvas_);
  if (snap) pending_snapshots_.erase(n);
  return {&canvas_, snap};
}

std::optional<std::string> OdometryPictures::map_svg(const std::string& title, const std::vector<Pose2>& truth) const {
  if (path_.empty()) return std::nullopt;
  TrajectoryMap map;
  map.title = title;
  map.estimate = path_;
  map.truth = truth;
  return trajectory_map_svg(map);
}

void OdometryPictures::check_snapshots_taken(const std::string& input) const {
  if (pending_snapshots_.empty()) return;
  throw FormatError(fmt::format("--snapshot {}: '{}' has no such frame (its frames are 0..{})",
                                *pending_snapshots_.begin(), input, last_frame_index_));
}

}  // namespace mvnav::viz
