// The in-process closed loop: see closed_loop.hpp.
#include "closed_loop.hpp"

#include "mvnav/av/image_io.hpp"
#include "mvnav/av/mv_encoder.hpp"
#include "mvnav/pioneer/braking.hpp"
#include "mvnav/error.hpp"
#include "mvnav/image.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/vodometry.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <numbers>
#include <optional>
#include <random>

#ifndef MVNAV_SOURCE_DIR
#define MVNAV_SOURCE_DIR "."
#endif

namespace mvnav::loop {
namespace {

using std::chrono::milliseconds;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::optional<sim::FloorEdge> make_edge(const ClosedLoopConfig& c) {
  if (c.edge == EdgeScenario::kNone) return std::nullopt;
  sim::FloorEdge e;
  e.distance_m = c.edge_distance_m;
  e.angle_rad = c.edge_angle_rad;
  switch (c.edge) {
    case EdgeScenario::kPaper:
      e.kind = sim::EdgeKind::kPaper;
      break;
    case EdgeScenario::kStairwell:
      e.kind = sim::EdgeKind::kDrop;
      e.drop_m = 1.5;
      e.lower_gain = 0.6f;
      break;
    case EdgeScenario::kStep:
      e.kind = sim::EdgeKind::kDrop;
      e.drop_m = 0.18;
      e.lower_gain = 0.9f;
      break;
    case EdgeScenario::kNone:
      break;
  }
  return e;
}

/// Edge distances of the camera's foot point and of the nearer front corner of the body.
struct EdgeProbe {
  std::optional<sim::FloorEdge> edge;
  double camera_offset_m = 0.34;
  [[nodiscard]] double camera(const Pose2& pose) const {
    if (!edge) return kNaN;
    return edge->signed_distance_m(pose.transform({camera_offset_m, 0.0}), camera_offset_m);
  }
  [[nodiscard]] double front(const Pose2& pose) const {
    if (!edge) return kNaN;
    return std::min(edge->signed_distance_m(pose.transform({kP2atFrontM, kP2atHalfWidthM}), camera_offset_m),
                    edge->signed_distance_m(pose.transform({kP2atFrontM, -kP2atHalfWidthM}), camera_offset_m));
  }
};

}  // namespace

std::string_view to_string(EdgeScenario e) noexcept {
  switch (e) {
    case EdgeScenario::kNone: return "none";
    case EdgeScenario::kStairwell: return "stairwell";
    case EdgeScenario::kPaper: return "paper";
    case EdgeScenario::kStep: return "step18";
  }
  return "?";
}

void ClosedLoopConfig::validate() const {
  const auto need = [](bool ok, std::string_view field, double v, std::string_view expected) {
    if (!ok) throw ConfigError(fmt::format("ClosedLoopConfig::{} = {}: expected {}", field, v, expected));
  };
  need(std::isfinite(speed_m_s) && speed_m_s > 0.0 && speed_m_s <= 1.2, "speed_m_s", speed_m_s, "(0, 1.2] m/s");
  need(std::isfinite(edge_distance_m) && edge_distance_m > 0.0, "edge_distance_m", edge_distance_m, "> 0 m");
  need(std::isfinite(turn_rad_s) && std::abs(turn_rad_s) <= 2.0, "turn_rad_s", turn_rad_s, "|w| <= 2 rad/s");
  need(std::isfinite(edge_angle_rad) && std::abs(edge_angle_rad) < std::numbers::pi / 2, "edge_angle_rad",
       edge_angle_rad, "|angle| < pi/2");
  need(std::isfinite(edge_free_distance_m) && edge_free_distance_m > 0.0, "edge_free_distance_m",
       edge_free_distance_m, "> 0 m");
  need(std::isfinite(still_s) && still_s >= 0.0 && still_s <= 60.0, "still_s", still_s, "[0, 60] s");
  need(std::isfinite(latency_s) && latency_s >= 0.0 && latency_s <= 5.0, "latency_s", latency_s, "[0, 5] s");
  need(std::isfinite(frame_age_s) && frame_age_s >= 0.0, "frame_age_s", frame_age_s, ">= 0 s");
  need(std::isfinite(fps) && fps > 0.0 && fps <= 100.0, "fps", fps, "(0, 100] Hz");
  need(std::isfinite(auto_margin_m) && auto_margin_m >= 0.0, "auto_margin_m", auto_margin_m, ">= 0 m");
  need(std::isfinite(max_drive_s) && max_drive_s > 0.0, "max_drive_s", max_drive_s, "> 0 s");
  need(sensor.exposure_fraction == 0.0, "sensor.exposure_fraction", sensor.exposure_fraction,
       "0 (the loop renders one pose per frame)");
  camera.validate();
  sensor.validate();
  precipice.validate();
  robot.validate();
}

void place_arc_edge(ClosedLoopConfig& c, double path_m) {
  const pioneer::SimRobotOptions robot{};
  Pose2 p{};
  double v = 0.0, w = 0.0, travelled = 0.0;
  constexpr double kDt = 0.001;
  while (travelled < path_m) {
    v = std::min(c.speed_m_s, v + robot.trans_accel_m_s2 * kDt);
    w = c.turn_rad_s >= 0.0 ? std::min(c.turn_rad_s, w + robot.rot_accel_rad_s2 * kDt)
                            : std::max(c.turn_rad_s, w - robot.rot_accel_rad_s2 * kDt);
    p = compose(p, Pose2{v * kDt, 0.0, w * kDt});
    travelled += v * kDt;
  }
  const double off = c.camera.offset_m;
  const Eigen::Vector2d foot = p.transform({off, 0.0});
  c.edge_angle_rad = p.yaw_rad;
  c.edge_distance_m = std::cos(p.yaw_rad) * (foot.x() - off) + std::sin(p.yaw_rad) * foot.y();
}

std::shared_ptr<const sim::Surface> brick_floor() {
  static std::mutex mutex;
  static std::shared_ptr<const sim::Surface> brick;
  const std::lock_guard lock(mutex);
  if (!brick)
    brick = sim::make_image_surface(av::read_image_gray(std::string(MVNAV_SOURCE_DIR) + "/examples/data/brick.png"),
                                    0.002);
  return brick;
}

std::shared_ptr<const sim::Surface> moved_surface(std::shared_ptr<const sim::Surface> inner, double x_m, double y_m,
                                                  double yaw_rad) {
  return sim::make_moved_surface(std::move(inner), x_m, y_m, yaw_rad);
}

ClosedLoopResult run_closed_loop(const ClosedLoopConfig& config) {
  using WallClock = std::chrono::steady_clock;
  config.validate();
  ClosedLoopResult result;

  // The floor, the scene and the camera.
  std::shared_ptr<const sim::Surface> surface = config.surface;
  if (!surface) {
    std::mt19937_64 rng(config.seed);
    std::uniform_real_distribution<double> pos(0.0, 4.0), ang(-std::numbers::pi, std::numbers::pi);
    const double x0 = pos(rng), y0 = pos(rng), yaw0 = ang(rng);
    surface = moved_surface(brick_floor(), x0, y0, yaw0);
  }
  sim::SceneParams scene;
  scene.camera = config.camera;
  scene.edge = make_edge(config);
  sim::FloorRenderer renderer(scene, surface);
  const sim::Sensor sensor(config.sensor, config.camera.width_px, config.camera.height_px, config.seed);
  const EdgeProbe probe{scene.edge, config.camera.offset_m};
  // The nearest floor the camera sees: the bottom image row, from the camera's foot point.
  const double near_view_m = config.camera.height_m * std::tan(std::atan2(config.camera.axis_distance_m,
                                                                          config.camera.height_m) -
                                                               config.camera.vfov_rad / 2.0);

  av::EncoderOptions eo;
  eo.codec = "mpeg4";
  eo.width_px = config.camera.width_px;
  eo.height_px = config.camera.height_px;
  eo.frame_rate_hz = config.fps;
  av::MvEncoder encoder(eo);
  VOdometryEstimator odometry(config.camera);
  PlanarEstimator planar_estimator;
  PrecipiceDetector detector(odometry.lut(), config.precipice);

  // The robot and the serial session.
  pioneer::SimRobot robot(config.robot);
  pioneer::SimRobotPort port(robot);
  pioneer::DriverOptions dopt;
  dopt.clock = port.clock();
  pioneer::PioneerDriver driver(port, dopt);

  result.min_camera_edge_m = std::numeric_limits<double>::infinity();
  const auto track = [&] {
    const Pose2& p = robot.true_pose();
    if (scene.edge) {
      const double cam = probe.camera(p);
      result.min_camera_edge_m = std::min(result.min_camera_edge_m, cam);
      if (cam < 0.0) result.camera_crossed = true;
      if (probe.front(p) < 0.0) result.front_crossed = true;
    }
  };
  // Runs the session (SIPs, PULSEs) until the robot clock reaches t.
  const auto advance_to = [&](double t) {
    while (robot.time_s() < t - 1e-6) {
      const auto ms = static_cast<long>(std::ceil((t - robot.time_s()) * 1000.0 - 1e-6));
      driver.poll(milliseconds(std::max(1L, ms)));
      track();
    }
  };
  const auto wait_for_rest = [&](double timeout_s) {
    const double until = robot.time_s() + timeout_s;
    while (robot.time_s() < until) {
      driver.poll(milliseconds(100));
      track();
      if (robot.true_vel_m_s() == 0.0 && driver.state().vel_m_s == 0.0 && !driver.state().moving) return true;
    }
    return false;
  };

  driver.connect();
  driver.enable_motors(true);
  if (!driver.wait_for_motors(true, milliseconds(2000)))
    throw pioneer::TimeoutError(fmt::format("closed loop: the motors of '{}' did not enable", port.name()));

  const double period = 1.0 / config.fps;
  const double t0 = (std::floor(robot.time_s() / period) + 1.0) * period;
  const auto still_frames = static_cast<std::int64_t>(std::llround(config.still_s * config.fps));
  double commanded = 0.0;
  double drive_start_s = kNaN;
  double proc_sum_ms = 0.0;
  GrayImage image;
  std::vector<float> reflectance;
  bool stop_sent = false;
  bool observing_stop = false;  // an edge-free run's normal stop, watched (observe_stop_s)
  double rest_since_s = kNaN;

  for (std::int64_t k = 0; !stop_sent; ++k) {
    const double t_k = t0 + static_cast<double>(k) * period;
    advance_to(t_k);
    if (k == still_frames) {
      driver.set_velocity(config.speed_m_s, config.turn_rad_s);
      commanded = config.speed_m_s;
      drive_start_s = robot.time_s();
    }
    // Capture: the camera sees the floor from the robot's true pose now.
    const Pose2 pose = robot.true_pose();
    const double true_vel = robot.true_vel_m_s();
    renderer.render(pose, reflectance);
    sensor.expose(reflectance, k, image);

    // Processing (what the robot's computer does; timed on the wall clock).
    const auto w0 = WallClock::now();
    const MotionField& field = encoder.encode(image.view());
    const OdometryStep step = config.planar ? to_odometry_step(planar_estimator.estimate(field, odometry.lut()))
                                            : odometry.estimate(field);
    PrecipiceContext ctx;
    // Commanded forward once the wheels report at least half the commanded speed; during the
    // ramp from rest the odometry's FORWARD class decides (the first frames of a start carry
    // sub-pixel motion, which with commanded_forward would read as "too few vectors").
    ctx.commanded_forward = commanded > 0.0 && driver.state().vel_m_s >= 0.5 * commanded;
    ctx.frame_age_s = config.frame_age_s;
    const PrecipiceReport& report = detector.update(field, step, ctx);
    const double proc_ms = std::chrono::duration<double, std::milli>(WallClock::now() - w0).count();
    proc_sum_ms += proc_ms;
    result.processing_ms_max = std::max(result.processing_ms_max, proc_ms);
    ++result.frames;

    if (config.record_frames) {
      LoopFrame f;
      f.frame = k;
      f.time_s = t_k;
      f.true_pose = pose;
      f.true_vel_m_s = true_vel;
      f.commanded_vel_m_s = commanded;
      f.sip_vel_m_s = driver.state().vel_m_s;
      f.camera_edge_m = probe.camera(pose);
      f.state = report.state;
      f.panic = report.panic;
      f.reason = report.reason;
      f.processing_ms = proc_ms;
      result.frames_log.push_back(f);
    }

    if (report.panic && observing_stop) {
      ++result.false_panic_frames;  // the normal stop of an edge-free run: every PANIC is false
      if (!result.panicked) {
        result.panicked = true;
        result.panic_reason = report.reason;
        result.panic_frame = k;
        result.panic_time_s = t_k;
        result.panic_speed_m_s = true_vel;
      }
    } else if (report.panic) {
      if (!scene.edge) ++result.false_panic_frames;
      result.panicked = true;
      result.panic_reason = report.reason;
      result.panic_frame = k;
      result.panic_time_s = t_k;
      result.panic_speed_m_s = true_vel;
      result.camera_edge_at_panic_m = probe.camera(pose);
      // The decision reaches the serial line latency_s after the capture.
      advance_to(t_k + config.latency_s);
      // The library's braking rule (mvnav-cliff --pioneer uses the same).
      pioneer::BrakingParams b;
      b.mode = config.stop_command == StopCommand::kEStop  ? pioneer::PanicStop::kEStop
               : config.stop_command == StopCommand::kStop ? pioneer::PanicStop::kStop
                                                           : pioneer::PanicStop::kAuto;
      b.latency_s = config.latency_s;
      b.decel_m_s2 = config.robot.trans_decel_m_s2;
      b.margin_m = config.auto_margin_m;
      result.estop_sent = pioneer::panic_stop(driver, b, near_view_m);
      stop_sent = true;
      result.stop_sent_time_s = robot.time_s();
      result.camera_edge_at_stop_sent_m = probe.camera(robot.true_pose());
      break;
    }
    const bool driving = std::isfinite(drive_start_s);
    const bool edge_free_done = !scene.edge && robot.true_distance_m() >= config.edge_free_distance_m;
    const bool gave_up = driving && (robot.time_s() - drive_start_s > config.max_drive_s ||
                                     (scene.edge && probe.camera(robot.true_pose()) < -0.5));
    if (observing_stop) {
      // Watch the stop: until the robot is at rest and observe_stop_s longer.
      if (robot.true_vel_m_s() != 0.0) rest_since_s = kNaN;
      else if (!std::isfinite(rest_since_s)) rest_since_s = robot.time_s();
      if (std::isfinite(rest_since_s) && robot.time_s() - rest_since_s >= config.observe_stop_s) stop_sent = true;
      if (robot.time_s() - drive_start_s > config.max_drive_s + 10.0) stop_sent = true;
    } else if (edge_free_done || gave_up) {
      driver.stop();  // the normal end of the run, not a PANIC
      if (edge_free_done && config.observe_stop_s > 0.0) observing_stop = true;
      else stop_sent = true;
    }
  }

  result.stopped = wait_for_rest(10.0);
  result.standstill_time_s = robot.time_s();
  result.final_pose = robot.true_pose();
  result.distance_m = robot.true_distance_m();
  result.camera_edge_at_standstill_m = probe.camera(result.final_pose);
  result.front_edge_at_standstill_m = probe.front(result.final_pose);
  if (!scene.edge) result.min_camera_edge_m = kNaN;
  result.processing_ms_mean = result.frames ? proc_sum_ms / static_cast<double>(result.frames) : 0.0;
  encoder.finish();
  result.robot_stops_before_close = robot.stats().stops;
  result.robot_at_rest_before_close = robot.true_vel_m_s() == 0.0;
  driver.close();
  result.robot_stats = robot.stats();
  result.driver_stats = driver.stats();
  return result;
}

}  // namespace mvnav::loop
