#include "camera_options.hpp"

#include "flag_group.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace mvnav::tools {

namespace {

/// Rethrows a reader's error as the same kind, starting with the flag (so that
/// with_setup_origin can add the setup file's line).
template <typename E>
[[noreturn]] void rethrow_for_flag(const E& e) {
  throw E(fmt::format("--camera-info {}", e.what()));
}

}  // namespace

CameraSetup CameraFlags::setup_for(int width_px, int height_px, const io::CameraInfo* info) const {
  auto check = [](double v, double lo, double hi, const char* flag, const char* expected) {
    if (!(v > lo && v < hi)) throw ConfigError(fmt::format("{} {}: expected {}", flag, v, expected));
  };
  check(height_cm, 0.0, 1e5, "--height-cm", "a positive height in cm");
  check(axis_distance_cm, -1e-12, 1e6, "--axis-distance-cm", "a non-negative distance in cm");
  check(hfov_deg, 0.0, 180.0, "--hfov-deg", "a view angle in (0, 180) degrees");
  check(vfov_deg, 0.0, 180.0, "--vfov-deg", "a view angle in (0, 180) degrees");
  check(offset_cm, -1e5, 1e5, "--offset-cm", "a finite offset in cm");
  check(lateral_offset_cm, -1e5, 1e5, "--lateral-offset-cm", "a finite offset in cm");
  check(yaw_deg, -45.000001, 45.000001, "--yaw-deg", "a mount yaw within +-45 degrees");
  check(roll_deg, -45.000001, 45.000001, "--roll-deg", "a roll within +-45 degrees");
  if (pitch_deg) check(*pitch_deg, 0.0, 90.000001, "--pitch-deg", "a depression in (0, 90] degrees below the horizontal");
  CameraSetup s;
  s.height_m = height_cm / 100.0;
  s.axis_distance_m = axis_distance_cm / 100.0;
  if (pitch_deg) s.set_pitch_rad(deg_to_rad(std::min(*pitch_deg, 90.0)));
  s.lateral_offset_m = lateral_offset_cm / 100.0;
  s.yaw_rad = deg_to_rad(yaw_deg);
  s.roll_rad = deg_to_rad(roll_deg);
  s.hfov_rad = deg_to_rad(hfov_deg);
  s.vfov_rad = deg_to_rad(vfov_deg);
  s.offset_m = offset_cm / 100.0;
  s.width_px = width_px;
  s.height_px = height_px;
  if (info) s.intrinsics = info->intrinsics;  // the lens replaces the view angles
  s.validate();
  return s;
}

const io::CameraInfo* CameraFlags::lens() const {
  if (camera_info.empty()) return nullptr;
  if (!lens_) {
    try {
      lens_ = io::read_camera_info(camera_info);
    } catch (const ConfigError& e) {
      rethrow_for_flag(e);
    } catch (const FormatError& e) {
      rethrow_for_flag(e);
    } catch (const IoError& e) {
      rethrow_for_flag(e);
    }
  }
  return &*lens_;
}

CameraSetup CameraFlags::to_setup(int width_px, int height_px) const {
  const io::CameraInfo* info = lens();
  if (info && (info->width_px != width_px || info->height_px != height_px))
    throw ConfigError(fmt::format("--camera-info '{}' is calibrated for {}x{}, the video is {}x{}", camera_info,
                                  info->width_px, info->height_px, width_px, height_px));
  return setup_for(width_px, height_px, info);
}

CameraForSize CameraFlags::for_size() const {
  return [flags = *this](int width_px, int height_px) { return flags.to_setup(width_px, height_px); };
}

void CameraFlags::validate() const {
  const io::CameraInfo* info = lens();
  (void)setup_for(info ? info->width_px : 320, info ? info->height_px : 240, info);
}

void add_camera_flags(CLI::App& app, CameraFlags& f) {
  const FlagGroup group(app, "Camera setup");
  group.with_default("--height-cm", f.height_cm, "camera lens height above the floor, cm");
  auto* axis = group.with_default("--axis-distance-cm", f.axis_distance_cm, R"(floor distance from the camera's foot
      point to where the optical axis meets the floor, cm (0 = straight down))");
  group.add("--pitch-deg", f.pitch_deg, R"(instead of --axis-distance-cm: depression of the optical axis below the
      horizontal, degrees (90 = straight down))")
      ->excludes(axis);
  auto* hfov = group.with_default("--hfov-deg", f.hfov_deg, R"(horizontal view angle, degrees (not with
      --camera-info: its focal length replaces it))");
  auto* vfov = group.with_default("--vfov-deg", f.vfov_deg, R"(vertical view angle, degrees (not with --camera-info:
      its focal length replaces it))");
  group.add("--camera-info", f.camera_info, R"(calibrated lens: a ROS camera_info YAML (plumb_bob or equidistant) or
      an OpenCV calibration YAML (4 or 5 coefficients = plumb_bob; a key distortion_model: fisheye marks fisheye). Its
      focal lengths replace the view angles, so giving --hfov-deg or --vfov-deg too is an error; the video must have
      the calibrated frame size)")
      ->type_name("FILE")
      ->excludes(hfov)
      ->excludes(vfov);
  group.with_default("--offset-cm", f.offset_cm, "camera ahead of the robot's rotation centre, cm");
  group.with_default("--lateral-offset-cm", f.lateral_offset_cm, "camera left (+) of the robot's centreline, cm");
  group.with_default("--yaw-deg", f.yaw_deg, "mount yaw of the camera, degrees (+ = turned left)");
  group.with_default("--roll-deg", f.roll_deg, R"(camera roll about its optical axis, degrees (+ = image right side
      down))");
}

}  // namespace mvnav::tools
