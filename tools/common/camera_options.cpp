#include "camera_options.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

namespace mvnav::tools {

CameraSetup CameraFlags::to_setup(int width_px, int height_px) const {
  auto check = [](double v, double lo, double hi, const char* flag, const char* expected) {
    if (!(v > lo && v < hi)) throw ConfigError(fmt::format("{} {}: expected {}", flag, v, expected));
  };
  check(height_cm, 0.0, 1e5, "--height-cm", "a positive height in cm");
  check(axis_distance_cm, 0.0, 1e6, "--axis-distance-cm", "a positive distance in cm");
  check(hfov_deg, 0.0, 180.0, "--hfov-deg", "a view angle in (0, 180) degrees");
  check(vfov_deg, 0.0, 180.0, "--vfov-deg", "a view angle in (0, 180) degrees");
  check(offset_cm, -1e5, 1e5, "--offset-cm", "a finite offset in cm");
  CameraSetup s;
  s.height_m = height_cm / 100.0;
  s.axis_distance_m = axis_distance_cm / 100.0;
  s.hfov_rad = deg_to_rad(hfov_deg);
  s.vfov_rad = deg_to_rad(vfov_deg);
  s.offset_m = offset_cm / 100.0;
  s.width_px = width_px;
  s.height_px = height_px;
  s.validate();
  return s;
}

void add_camera_flags(CLI::App& app, CameraFlags& f) {
  const char* group = "Camera setup";
  app.add_option("--height-cm", f.height_cm, "camera lens height above the floor, cm")
      ->group(group)->capture_default_str();
  app.add_option("--axis-distance-cm", f.axis_distance_cm,
                 "floor distance from the camera's foot point to where the optical axis meets the floor, cm")
      ->group(group)->capture_default_str();
  app.add_option("--hfov-deg", f.hfov_deg, "horizontal view angle, degrees")->group(group)->capture_default_str();
  app.add_option("--vfov-deg", f.vfov_deg, "vertical view angle, degrees")->group(group)->capture_default_str();
  app.add_option("--offset-cm", f.offset_cm, "camera ahead of the robot's rotation centre, cm")
      ->group(group)->capture_default_str();
}

}  // namespace mvnav::tools
