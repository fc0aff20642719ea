#include <mvnav/av/mv_source.hpp>
#include <mvnav/camera.hpp>
#include <mvnav/version.hpp>

#include <cstdio>

int main() {
  const mvnav::CameraModel cam(mvnav::CameraSetup{});
  const bool h264 = mvnav::av::codec_exports_motion_vectors("h264");
  std::printf("mvnav %s fx=%.1f h264=%d\n", MVNAV_VERSION_STRING, cam.fx_px(), h264 ? 1 : 0);
  return h264 ? 0 : 1;
}
