#include <mvnav/av/mv_source.hpp>
#include <mvnav/camera.hpp>
#include <mvnav/io/camera_info.hpp>
#include <mvnav/version.hpp>

#include <cstdio>

int main() {
  const mvnav::CameraModel cam(mvnav::CameraSetup{});
  const bool h264 = mvnav::av::codec_exports_motion_vectors("h264");
  // mvnav::io's private yaml-cpp must reach a static build's consumers.
  const mvnav::io::CameraInfo lens = mvnav::io::parse_camera_info(
      "image_width: 320\nimage_height: 240\n"
      "camera_matrix: {rows: 3, cols: 3, data: [300, 0, 159.5, 0, 300, 119.5, 0, 0, 1]}\n"
      "distortion_model: plumb_bob\ndistortion_coefficients: {rows: 1, cols: 5, data: [-0.1, 0.01, 0, 0, 0]}\n",
      "inline");
  std::printf("mvnav %s fx=%.1f lens fx=%.1f h264=%d\n", MVNAV_VERSION_STRING, cam.fx_px(), lens.intrinsics.fx_px,
              h264 ? 1 : 0);
  return h264 ? 0 : 1;
}
