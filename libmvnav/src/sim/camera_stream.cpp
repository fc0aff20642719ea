#include "mvnav/sim/camera_stream.hpp"

#include "mvnav/error.hpp"
#include "mvnav/io/frame_stream.hpp"

#include <fmt/format.h>

#include <numbers>

namespace mvnav::sim {

CameraStream::CameraStream(const RobotCameraParams& params, std::shared_ptr<const Surface> floor,
                           const Pose2& start_pose, const std::string& path, std::string label)
    : camera_(params, std::move(floor), start_pose),
      out_(std::make_unique<io::FrameStream>(path)),
      label_(std::move(label)) {}

CameraStream::~CameraStream() = default;

void CameraStream::service(const RobotSample& now) {
  try {
    out_->service();
    if (const GrayImage* frame = camera_.capture(now, out_->ready())) out_->write(frame->pixels);
  } catch (const OutputError& e) {
    throw OutputError(fmt::format("{} {}", label_, e.what()));
  }
}

void CameraStream::finish(const RobotSample& now) {
  service(now);
  out_->close();
}

void CameraStream::write_truth_csv(std::ostream& os) const {
  os << camera_truth_csv_header() << '\n';
  for (const CameraTruth& r : camera_.truth()) os << format_camera_truth_row(r) << '\n';
}

std::string CameraStream::summary(const RobotSample& now, std::string_view stall_label) const {
  constexpr double kRadToDeg = 180.0 / std::numbers::pi;
  const RobotCameraStats& st = camera_.stats();
  const Pose2 p = camera_.local(now.true_pose);
  const bool at_rest = now.true_vel_m_s == 0.0;
  std::string s = fmt::format("render: {} frames written, {} not delivered{}{}; final pose x_cm={:.1f} y_cm={:.1f} "
                              "yaw_deg={:.2f} ({})",
                              st.delivered, st.undelivered,
                              st.withheld > 0 ? fmt::format(" ({} withheld by {})", st.withheld, stall_label) : "",
                              out_->error().empty() ? "" : fmt::format(" (output closed: {})", out_->error()),
                              p.x_m * 100, p.y_m * 100, p.yaw_rad * kRadToDeg, at_rest ? "at rest" : "still moving");
  if (camera_.has_edge())
    s += fmt::format(", camera-to-edge {:.1f} cm{}, crossed the edge: {}", camera_.edge_distance_m(p) * 100,
                     at_rest ? " at the final stop" : " (not stopped)", st.crossed ? "yes" : "no");
  return s;
}

}  // namespace mvnav::sim
