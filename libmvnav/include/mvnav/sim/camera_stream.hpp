#pragma once
/// @file camera_stream.hpp  The closed loop's camera as a stream: a RobotCamera
/// (robot_camera.hpp) whose frames go, as raw gray8 (WxH bytes each, no header) and never
/// blocking the caller, to a FIFO or a file (mvnav::io::FrameStream), with its truth CSV
/// and a one-line summary at the end. What mvnav-pioneer-sim --render-to runs. POSIX; not
/// thread-safe.
#include "mvnav/export.hpp"
#include "mvnav/pose2.hpp"
#include "mvnav/sim/robot_camera.hpp"

#include <memory>
#include <ostream>
#include <string>
#include <string_view>

namespace mvnav::io {
class FrameStream;
}

namespace mvnav::sim {

class MVNAV_API CameraStream {
 public:
  /// The camera (throws as RobotCamera) and its output at `path`, opened when it can be: a
  /// FIFO once a reader has it. Output errors are OutputErrors starting with `label` (e.g.
  /// the flag that named the path).
  CameraStream(const RobotCameraParams& params, std::shared_ptr<const Surface> floor, const Pose2& start_pose,
               const std::string& path, std::string label);
  ~CameraStream();
  CameraStream(const CameraStream&) = delete;
  CameraStream& operator=(const CameraStream&) = delete;

  /// Time of the next frame on the robot clock, s.
  [[nodiscard]] double next_frame_s() const noexcept { return camera_.next_frame_s(); }
  /// Every loop turn: a frame when one is due and the output takes it; the output pushed.
  void service(const RobotSample& now);
  /// The last turn (the final pose counts for the edge crossing), then closes the output
  /// after giving a slow reader a moment for the frame in flight (EOF for the reader).
  void finish(const RobotSample& now);
  /// The truth CSV: header and one row per frame slot.
  void write_truth_csv(std::ostream& os) const;
  /// "render: N frames written, M not delivered...; final pose ... (at rest)" and, with an
  /// edge, the camera-to-edge distance and whether it was crossed; no line end.
  /// `stall_label` names the stall fault in "(K withheld by <stall_label>)".
  [[nodiscard]] std::string summary(const RobotSample& now, std::string_view stall_label) const;
  [[nodiscard]] const RobotCamera& camera() const noexcept { return camera_; }

 private:
  RobotCamera camera_;
  std::unique_ptr<io::FrameStream> out_;
  std::string label_;
};

}  // namespace mvnav::sim
