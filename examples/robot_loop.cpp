// robot_loop: the library in a robot's control loop. Opens a video file or a camera
// (/dev/video0, a URL), runs the odometry pipeline and the precipice detector on every frame,
// prints each PANIC, and ends with the final pose as one line: x_cm y_cm yaw_deg.
// With a serial port as the second argument it drives a Pioneer forward at 10 cm/s and
// stops it (STOP or E_STOP, the library's braking rule) on the first PANIC.
//   robot_loop INPUT [SERIAL_PORT]
#include <mvnav/av/live_source.hpp>
#include <mvnav/camera.hpp>
#include <mvnav/error.hpp>
#include <mvnav/geometry.hpp>
#include <mvnav/pipeline.hpp>
#include <mvnav/precipice.hpp>
#ifdef MVNAV_EXAMPLE_PIONEER
#include <mvnav/pioneer/braking.hpp>
#include <mvnav/pioneer/driver.hpp>
#include <mvnav/pioneer/serial_port.hpp>
#endif

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::fprintf(stderr, "usage: robot_loop INPUT [SERIAL_PORT]\n");
    return 2;
  }
  try {
    mvnav::av::LiveOptions live;
    live.copy_luma = true;       // the pictures refine the vectors
    live.lossless_files = true;  // a file frame by frame; a camera drops the oldest frame
    mvnav::av::LiveSource source(argv[1], live);
    mvnav::CameraSetup camera;  // the thesis rig; a real robot sets its own mount and lens
    camera.width_px = source.width_px();
    camera.height_px = source.height_px();
    mvnav::OdometryPipeline odometry(camera);
    mvnav::PrecipiceDetector detector(camera, mvnav::PrecipiceParams::planar());
    const double near_view_m = mvnav::derive_geometry(camera.ideal()).bottom_distance_m;
#ifdef MVNAV_EXAMPLE_PIONEER
    std::unique_ptr<mvnav::pioneer::PosixSerialPort> port;
    std::unique_ptr<mvnav::pioneer::PioneerDriver> robot;
    if (argc == 3) {
      port = std::make_unique<mvnav::pioneer::PosixSerialPort>(argv[2]);
      robot = std::make_unique<mvnav::pioneer::PioneerDriver>(*port);
      robot->connect();
      robot->enable_motors();
      robot->set_velocity(0.10, 0.0);
    }
#else
    if (argc == 3) throw mvnav::ConfigError("this build has no Pioneer driver (mvnav::pioneer)");
#endif
    bool stopped = false;
    mvnav::av::LiveFrame frame;
    while (source.next(frame)) {
      const mvnav::PipelineFrame& f = odometry.push(frame.field, frame.luma.pixels.empty() ? nullptr : &frame.luma);
      const mvnav::PrecipiceReport& r = detector.update(*f.field, f.step);
#ifdef MVNAV_EXAMPLE_PIONEER
      if (robot) robot->poll(std::chrono::milliseconds(0));  // keep-alive and wheel odometry
#endif
      if (!r.panic) continue;
      std::printf("PANIC at frame %lld (%.2f s): %s\n", static_cast<long long>(r.frame_index), r.time_s,
                  std::string(mvnav::to_string(r.reason)).c_str());
#ifdef MVNAV_EXAMPLE_PIONEER
      if (robot && !stopped) mvnav::pioneer::panic_stop(*robot, mvnav::pioneer::BrakingParams{}, near_view_m);
#endif
      stopped = true;
    }
    (void)near_view_m;
    (void)stopped;
    const mvnav::Pose2& p = odometry.last().pose;
    std::printf("%.2f %.2f %.2f\n", p.x_m * 100.0, p.y_m * 100.0, mvnav::rad_to_deg(p.yaw_rad));
    return 0;
  } catch (const mvnav::Error& e) {
    std::fprintf(stderr, "robot_loop: %s\n", e.what());
    return 1;
  }
}
