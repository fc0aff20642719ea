#include "mvnav/sim/simulator.hpp"

#include "random.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <cmath>

namespace mvnav::sim {

void SimParams::validate() const {
  scene.validate();
  sensor.validate();
  if (!(frame_rate_hz > 0.0 && frame_rate_hz <= 1000.0))
    throw ConfigError(fmt::format("simulator: frame rate must be in (0, 1000] Hz, got {}", frame_rate_hz));
}

Simulator::Simulator(const SimParams& params, Trajectory trajectory, std::shared_ptr<const Surface> surface)
    : params_((params.validate(), params)),
      trajectory_(std::move(trajectory)),
      renderer_(params_.scene, std::move(surface)),
      sensor_(params_.sensor, params_.scene.camera.width_px, params_.scene.camera.height_px,
              detail::hash(params_.seed, 0x5E45)) {
  frame_count_ = trajectory_.frame_count(params_.frame_rate_hz);
  exposure_offsets_s_ = sensor_.exposure_offsets_s(1.0 / params_.frame_rate_hz);
}

double Simulator::frame_time_s(std::int64_t frame) const noexcept {
  return static_cast<double>(frame) / params_.frame_rate_hz;
}

FrameTruth Simulator::truth(std::int64_t frame) const noexcept {
  FrameTruth t;
  t.frame = frame;
  t.time_s = frame_time_s(frame);
  t.pose = trajectory_.pose_at(t.time_s);
  t.velocity = trajectory_.velocity_at(t.time_s);
  if (params_.scene.edge) {
    const Eigen::Vector2d foot = t.pose.transform({params_.scene.camera.offset_m, 0.0});
    t.edge_distance_m = params_.scene.edge->signed_distance_m(foot, params_.scene.camera.offset_m);
  }
  return t;
}

void Simulator::render_reflectance(std::int64_t frame, std::vector<float>& out) {
  const double t = frame_time_s(frame);
  poses_.clear();
  for (const double dt : exposure_offsets_s_) poses_.push_back(trajectory_.pose_at(t + dt));
  renderer_.render(poses_, out);
}

void Simulator::render(std::int64_t frame, GrayImage& out) {
  render_reflectance(frame, reflectance_);
  sensor_.expose(reflectance_, frame, out);
}

std::string truth_csv_header(bool with_edge) {
  return with_edge ? "frame,time_s,x_cm,y_cm,yaw_deg,edge_dist_cm" : "frame,time_s,x_cm,y_cm,yaw_deg";
}

namespace {
/// Rounds away a "-0.000000": values that print as zero print as zero.
double tidy(double v) { return std::abs(v) < 5e-7 ? 0.0 : v; }
}  // namespace

std::string format_truth_row(const FrameTruth& t, bool with_edge) {
  std::string row = fmt::format("{},{:.6f},{:.6f},{:.6f},{:.6f}", t.frame, tidy(t.time_s), tidy(100.0 * t.pose.x_m),
                                tidy(100.0 * t.pose.y_m), tidy(rad_to_deg(t.pose.yaw_rad)));
  if (with_edge) {
    row += ',';
    if (t.edge_distance_m) row += fmt::format("{:.6f}", tidy(100.0 * *t.edge_distance_m));
  }
  return row;
}

}  // namespace mvnav::sim
