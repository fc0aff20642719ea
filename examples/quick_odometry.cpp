// The README's example: a video to the robot's final pose (the thesis rig's camera).
#include <mvnav/av/mv_source.hpp>
#include <mvnav/error.hpp>
#include <mvnav/pipeline.hpp>

#include <cstdio>

int main(int argc, char** argv) try {
  if (argc != 2) return 2;
  auto video = mvnav::av::MvSource::open(argv[1]);
  mvnav::CameraSetup camera;  // height, view angles, lens, mount: CameraSetup's fields
  camera.width_px = video.width_px();
  camera.height_px = video.height_px();
  mvnav::OdometryPipeline odometry(camera);
  mvnav::MotionField field;
  mvnav::GrayImage picture;
  while (video.next(field, &picture)) odometry.push(field, &picture);
  const mvnav::Pose2& p = odometry.last().pose;
  std::printf("x %.1f cm, y %.1f cm, yaw %.2f deg\n", p.x_m * 100, p.y_m * 100, p.yaw_rad * 57.29577951308232);
} catch (const mvnav::Error& e) {
  std::fprintf(stderr, "%s\n", e.what());
  return 1;
}
