// mvnav-pioneer-sim --render-to: see render.hpp.
#include "render.hpp"

#include "cli_common.hpp"
#include "field_input.hpp"
#include "flag_group.hpp"

#include "mvnav/av/sim_recording.hpp"
#include "mvnav/error.hpp"
#include "mvnav/io/output_target.hpp"
#include "mvnav/sim/procedural.hpp"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <numbers>

namespace mvnav::tools {
namespace {

namespace fs = std::filesystem;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

std::shared_ptr<const sim::Surface> make_floor(const RenderFlags& f) {
  if (!f.texture.empty()) {
    if (!(f.texel_cm > 0.0 && f.texel_cm <= 100.0))
      throw ConfigError(fmt::format("--texel-cm {}: expected a texel size in (0, 100] cm", f.texel_cm));
    std::error_code ec;
    if (!fs::is_regular_file(f.texture, ec))
      throw IoError(fmt::format("--texture '{}': no such file (expected a PNG image)", f.texture));
    return sim::make_image_surface(av::read_floor_texture(f.texture, "--texture"), f.texel_cm / 100.0);
  }
  return sim::make_procedural_surface(sim::parse_surface_kind(f.surface, "--surface"), f.seed);
}

/// --render-to and --truth name a file or FIFO in an existing directory.
void check_output_paths(const RenderFlags& f) {
  io::check_output_path(f.render_to, "--render-to");
  std::error_code ec;
  const fs::path dir = fs::path(f.truth).parent_path();
  if (!f.truth.empty() && !dir.empty() && !fs::is_directory(dir, ec))
    throw OutputError(fmt::format("--truth '{}': directory '{}' does not exist", f.truth, dir.string()));
}

}  // namespace

sim::FloorEdge EdgeFlags::to_edge() const {
  sim::FloorEdge e;
  if (!std::isfinite(*distance_cm))
    throw ConfigError(fmt::format("--edge-distance-cm {}: expected a finite distance", *distance_cm));
  e.distance_m = *distance_cm / 100.0;
  e.angle_rad = angle_deg / kRadToDeg;
  e.kind = kind == "void" ? sim::EdgeKind::kVoid : kind == "paper" ? sim::EdgeKind::kPaper : sim::EdgeKind::kDrop;
  if (!(drop_cm > 0.0 && drop_cm <= 1e4))
    throw ConfigError(fmt::format("--edge-drop-cm {}: expected a positive depth in cm", drop_cm));
  e.drop_m = drop_cm / 100.0;
  if (!(lower_gain >= 0.0 && lower_gain <= 1.0))
    throw ConfigError(fmt::format("--edge-lower-gain {}: expected a brightness factor in [0, 1]", lower_gain));
  e.lower_gain = static_cast<float>(lower_gain);
  return e;
}

void add_render_flags(CLI::App& app, RenderFlags& f) {
  const FlagGroup cam(app, "Camera (--render-to)");
  cam.add("--render-to", f.render_to, R"(render what the thesis camera sees from the robot's TRUE pose, in real time
      at --fps, and write raw gray8 frames (WxH bytes each, no header) to this FIFO (mkfifo; frames are delivered once
      a reader opens it; a frame due while the previous one is still being written is dropped and counted) or regular
      file. Read it with FFmpeg's rawvideo demuxer: -f rawvideo -video_size 320x240 -pixel_format gray -framerate 10)");
  cam.add("--truth", f.truth, R"(with --render-to: per-frame truth CSV written on exit:
      frame,time_s,x_cm,y_cm,yaw_deg (rotation centre relative to the start pose),edge_dist_cm (camera foot point to
      the edge, + = ahead),cmd_vel_cm_s,true_vel_cm_s,delivered)");
  cam.with_default("--size", f.size, "frame size, pixels")
      ->type_name("WxH");
  cam.with_default("--fps", f.fps, "frame rate, frames per second");
  add_camera_flags(app, f.camera);
  const FlagGroup floor(app, "Floor (--render-to)");
  auto* surface = floor.with_default("--surface", f.surface, "procedural floor: carpet, tiles, glossy, paper")
      ->check(CLI::IsMember({"carpet", "tiles", "glossy", "paper"}));
  floor.add("--texture", f.texture, "floor photograph (PNG), tiled over the floor")
      ->excludes(surface);
  floor.with_default("--texel-cm", f.texel_cm, "size of one --texture pixel on the floor, cm");
  floor.add("--edge-distance-cm", f.edge.distance_cm, R"(a straight floor edge this far ahead of the camera's foot
      point at the start pose, perpendicular)");
  floor.with_default("--edge-angle-deg", f.edge.angle_deg, R"(edge normal from the start heading, counter-clockwise,
      deg)");
  floor.with_default("--edge-kind", f.edge.kind, R"(beyond the edge: drop (a lower floor --edge-drop-cm down), void
      (black), paper (white paper))")
      ->check(CLI::IsMember({"drop", "void", "paper"}));
  floor.with_default("--edge-drop-cm", f.edge.drop_cm, "depth of the lower floor for --edge-kind drop, cm");
  floor.with_default("--edge-lower-gain", f.edge.lower_gain, "brightness factor of the lower floor, 0..1");
  floor.with_default("--noise-sigma", f.noise_sigma, "Gaussian sensor noise, grey levels (0..64)");
  floor.with_default("--seed", f.seed, "random seed (procedural floor, sensor noise)");
  cam.add("--camera-stall", f.camera_stall, R"(fault: the camera delivers no frame from AT_S s after its first
      delivered frame, for FOR_S s (the FIFO stays open; counted as not delivered))")
      ->expected(2)
      ->delimiter(',')
      ->type_name("AT_S,FOR_S");
}

std::unique_ptr<sim::CameraStream> make_camera(const RenderFlags& flags, const Pose2& start_pose) {
  if (!flags.truth.empty() && flags.render_to.empty()) throw ConfigError("--truth needs --render-to");
  if (flags.truth == "-") throw ConfigError("--truth -: stdout carries the pty path; give a file name");
  const auto [width, height] = parse_frame_size(flags.size);
  if (!(flags.fps > 0.0 && flags.fps <= 100.0)) throw ConfigError(fmt::format("--fps {}: expected (0, 100] Hz", flags.fps));
  sim::RobotCameraParams p;
  p.frame_rate_hz = flags.fps;
  p.seed = flags.seed;
  p.scene.camera = flags.camera.to_setup(width, height);
  if (flags.edge.distance_cm) p.scene.edge = flags.edge.to_edge();
  if (!flags.camera_stall.empty() &&
      !(flags.camera_stall.size() == 2 && flags.camera_stall[0] >= 0.0 && flags.camera_stall[1] > 0.0 &&
        std::isfinite(flags.camera_stall[0] + flags.camera_stall[1])))
    throw ConfigError("--camera-stall: expected AT_S,FOR_S with AT_S >= 0 and FOR_S > 0 seconds");
  if (!flags.camera_stall.empty()) {
    p.stall_at_s = flags.camera_stall[0];
    p.stall_for_s = flags.camera_stall[1];
  }
  if (!(flags.noise_sigma >= 0.0 && flags.noise_sigma <= 64.0))
    throw ConfigError(fmt::format("--noise-sigma {}: expected 0..64 grey levels", flags.noise_sigma));
  p.sensor.noise_sigma_levels = flags.noise_sigma;
  p.validate();
  check_output_paths(flags);  // before the (slow) floor is built
  return std::make_unique<sim::CameraStream>(p, make_floor(flags), start_pose, flags.render_to, "--render-to");
}

std::string finish_camera(sim::CameraStream& camera, const RenderFlags& flags, const sim::RobotSample& now) {
  camera.finish(now);
  if (!flags.truth.empty()) {
    OutputFile out(flags.truth);
    camera.write_truth_csv(out.stream());
    out.commit();
  }
  return camera.summary(now, "--camera-stall");
}

}  // namespace mvnav::tools
