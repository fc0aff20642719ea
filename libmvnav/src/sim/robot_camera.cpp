#include "mvnav/sim/robot_camera.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <numbers>

namespace mvnav::sim {

void RobotCameraParams::validate() const {
  sensor.validate();
  scene.validate();
  if (!(frame_rate_hz > 0.0 && frame_rate_hz <= 100.0))
    throw ConfigError(fmt::format("robot camera: frame_rate_hz must be in (0, 100], got {}", frame_rate_hz));
  if (!(stall_at_s >= 0.0 && stall_for_s >= 0.0 && std::isfinite(stall_at_s + stall_for_s)))
    throw ConfigError("robot camera: stall_at_s and stall_for_s must be finite and >= 0");
}

namespace {

const RobotCameraParams& checked(const RobotCameraParams& p) {
  p.validate();
  return p;
}

}  // namespace

RobotCamera::RobotCamera(const RobotCameraParams& params, std::shared_ptr<const Surface> floor, const Pose2& start_pose)
    : params_(checked(params)),
      start_inverse_(start_pose.inverse()),
      renderer_(params_.scene, std::move(floor)),
      sensor_(params_.sensor, params_.scene.camera.width_px, params_.scene.camera.height_px, params_.seed) {}

double RobotCamera::next_frame_s() const noexcept {
  return static_cast<double>(next_frame_) / params_.frame_rate_hz;
}

double RobotCamera::edge_distance_m(const Pose2& p) const {
  if (!params_.scene.edge) return std::numeric_limits<double>::quiet_NaN();
  const double offset_m = params_.scene.camera.offset_m;
  return params_.scene.edge->signed_distance_m(p.transform({offset_m, 0.0}), offset_m);
}

bool RobotCamera::stalled(double time_s) const noexcept {
  if (params_.stall_for_s <= 0.0 || !first_delivery_s_) return false;
  const double since = time_s - *first_delivery_s_;
  return since >= params_.stall_at_s && since < params_.stall_at_s + params_.stall_for_s;
}

const GrayImage* RobotCamera::capture(const RobotSample& s, bool can_deliver) {
  const Pose2 pose = local(s.true_pose);
  if (has_edge() && edge_distance_m(pose) < 0.0) stats_.crossed = true;
  if (s.time_s + 1e-9 < next_frame_s()) return nullptr;
  // A frame is due: capture it from the true pose now.
  const std::int64_t k = next_frame_++;
  // If the loop fell behind by more than a frame, skip the missed slots (a camera would).
  const auto behind = static_cast<std::int64_t>(std::floor(s.time_s * params_.frame_rate_hz)) - k;
  if (behind > 0) {
    next_frame_ += behind;
    stats_.undelivered += behind;
  }
  const bool withheld = stalled(s.time_s);
  if (!withheld) {
    renderer_.render(pose, reflectance_);
    sensor_.expose(reflectance_, k, image_);
  }
  const bool deliver = can_deliver && !withheld;
  if (deliver) {
    ++stats_.delivered;
    if (!first_delivery_s_) first_delivery_s_ = s.time_s;
  } else {
    ++stats_.undelivered;
    if (withheld) ++stats_.withheld;
  }
  rows_.push_back({k, s.time_s, pose, edge_distance_m(pose), s.commanded_vel_m_s, s.true_vel_m_s, deliver});
  return deliver ? &image_ : nullptr;
}

const char* camera_truth_csv_header() noexcept {
  return "frame,time_s,x_cm,y_cm,yaw_deg,edge_dist_cm,cmd_vel_cm_s,true_vel_cm_s,delivered";
}

std::string format_camera_truth_row(const CameraTruth& r) {
  constexpr double kRadToDeg = 180.0 / std::numbers::pi;
  return fmt::format("{},{:.3f},{:.3f},{:.3f},{:.4f},{},{:.2f},{:.2f},{}", r.frame, r.time_s, r.pose.x_m * 100,
                     r.pose.y_m * 100, r.pose.yaw_rad * kRadToDeg,
                     std::isfinite(r.edge_m) ? fmt::format("{:.3f}", r.edge_m * 100) : std::string(),
                     r.commanded_vel_m_s * 100, r.true_vel_m_s * 100, r.delivered ? 1 : 0);
}

}  // namespace mvnav::sim
