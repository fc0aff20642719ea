// mvnav-pioneer-sim --render-to: see render.hpp.
#include "render.hpp"

#include "cli_common.hpp"
#include "field_input.hpp"

#include "mvnav/av/image_io.hpp"
#include "mvnav/error.hpp"
#include "mvnav/sim/procedural.hpp"
#include "mvnav/sim/simulator.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <limits>
#include <numbers>
#include <sys/stat.h>
#include <unistd.h>

namespace mvnav::tools {
namespace {

namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

std::shared_ptr<const sim::Surface> make_floor(const RenderFlags& f) {
  if (!f.texture.empty()) {
    if (!(f.texel_cm > 0.0 && f.texel_cm <= 100.0))
      throw ConfigError(fmt::format("--texel-cm {}: expected a texel size in (0, 100] cm", f.texel_cm));
    std::error_code ec;
    if (!fs::is_regular_file(f.texture, ec))
      throw IoError(fmt::format("--texture '{}': no such file (expected a PNG image)", f.texture));
    try {
      return sim::make_image_surface(av::read_image_gray(f.texture), f.texel_cm / 100.0);
    } catch (const mvnav::Error& e) {
      throw FormatError(fmt::format("--texture '{}': not a readable image (expected a PNG): {}", f.texture, e.what()));
    }
  }
  const auto kind = sim::surface_kind_from_string(f.surface);
  if (!kind) throw ConfigError(fmt::format("--surface '{}': expected carpet, tiles, glossy or paper", f.surface));
  return sim::make_procedural_surface(*kind, f.seed);
}

struct TruthRow {
  std::int64_t frame;
  double time_s;
  Pose2 pose;
  double edge_m;
  double cmd_vel_m_s;
  double true_vel_m_s;
  bool delivered;
};

}  // namespace

struct RobotCamera::Impl {
  RenderFlags flags;
  Pose2 start_inverse;
  int width = 0, height = 0;
  std::optional<sim::FloorRenderer> renderer;
  std::optional<sim::Sensor> sensor;
  std::optional<sim::FloorEdge> edge;
  double camera_offset_m = 0.34;
  bool fifo = false;
  int fd = -1;
  bool reader_gone = false;
  std::int64_t next_frame = 0;
  std::int64_t delivered = 0, undelivered = 0;
  std::optional<double> first_delivery_s;  // robot time of the first delivered frame
  std::int64_t withheld = 0;               // frames held back by --camera-stall
  std::vector<std::uint8_t> pending;  // the rest of the frame being written
  std::size_t pending_at = 0;
  std::vector<float> reflectance;
  GrayImage image;
  std::vector<TruthRow> rows;
  bool crossed = false;
  double min_edge_m = std::numeric_limits<double>::infinity();
  std::string write_error;

  [[nodiscard]] Pose2 local(const Pose2& true_pose) const { return compose(start_inverse, true_pose); }
  [[nodiscard]] double edge_distance(const Pose2& p) const {
    if (!edge) return kNaN;
    return edge->signed_distance_m(p.transform({camera_offset_m, 0.0}), camera_offset_m);
  }

  void try_open() {
    if (fd >= 0 || reader_gone) return;
    // A FIFO opens non-blocking for writing only once a reader has it open (ENXIO before).
    fd = ::open(flags.render_to.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC | (fifo ? 0 : O_CREAT | O_TRUNC), 0644);
    if (fd < 0 && !(fifo && errno == ENXIO))
      throw OutputError(fmt::format("--render-to '{}': cannot open: {}", flags.render_to, std::strerror(errno)));
  }

  void push() {
    while (fd >= 0 && pending_at < pending.size()) {
      const ssize_t n = ::write(fd, pending.data() + pending_at, pending.size() - pending_at);
      if (n > 0) {
        pending_at += static_cast<std::size_t>(n);
        continue;
      }
      if (n < 0 && (errno == EAGAIN || errno == EINTR)) return;  // the reader is slow: later
      // The reader went away (EPIPE) or the file failed: stop writing, keep serving the robot.
      write_error = n < 0 ? std::strerror(errno) : "short write";
      ::close(fd);
      fd = -1;
      reader_gone = true;
      pending.clear();
      pending_at = 0;
    }
    if (pending_at >= pending.size()) {
      pending.clear();
      pending_at = 0;
    }
  }
};

void add_render_flags(CLI::App& app, RenderFlags& f) {
  const char* cam = "Camera (--render-to)";
  app.add_option("--render-to", f.render_to,
                 "render what the thesis camera sees from the robot's TRUE pose, in real time at --fps, and write raw "
                 "gray8 frames (WxH bytes each, no header) to this FIFO (mkfifo; frames are delivered once a reader "
                 "opens it; a frame due while the previous one is still being written is dropped and counted) or "
                 "regular file. Read it with FFmpeg's rawvideo demuxer: -f rawvideo -video_size 320x240 "
                 "-pixel_format gray -framerate 10")
      ->group(cam);
  app.add_option("--truth", f.truth,
                 "with --render-to: per-frame truth CSV written on exit: frame,time_s,x_cm,y_cm,yaw_deg (rotation "
                 "centre relative to the start pose),edge_dist_cm (camera foot point to the edge, + = ahead),"
                 "cmd_vel_cm_s,true_vel_cm_s,delivered")
      ->group(cam);
  app.add_option("--size", f.size, "frame size, pixels")->type_name("WxH")->capture_default_str()->group(cam);
  app.add_option("--fps", f.fps, "frame rate, frames per second")->capture_default_str()->group(cam);
  add_camera_flags(app, f.camera);
  const char* floor = "Floor (--render-to)";
  auto* surface = app.add_option("--surface", f.surface, "procedural floor: carpet, tiles, glossy, paper")
                      ->check(CLI::IsMember({"carpet", "tiles", "glossy", "paper"}))
                      ->capture_default_str()
                      ->group(floor);
  app.add_option("--texture", f.texture, "floor photograph (PNG), tiled over the floor")->excludes(surface)->group(floor);
  app.add_option("--texel-cm", f.texel_cm, "size of one --texture pixel on the floor, cm")
      ->capture_default_str()
      ->group(floor);
  app.add_option("--edge-distance-cm", f.edge_distance_cm,
                 "a straight floor edge this far ahead of the camera's foot point at the start pose, perpendicular")
      ->group(floor);
  app.add_option("--edge-angle-deg", f.edge_angle_deg, "edge normal from the start heading, counter-clockwise, deg")
      ->capture_default_str()
      ->group(floor);
  app.add_option("--edge-kind", f.edge_kind,
                 "beyond the edge: drop (a lower floor --edge-drop-cm down), void (black), paper (white paper)")
      ->check(CLI::IsMember({"drop", "void", "paper"}))
      ->capture_default_str()
      ->group(floor);
  app.add_option("--edge-drop-cm", f.edge_drop_cm, "depth of the lower floor for --edge-kind drop, cm")
      ->capture_default_str()
      ->group(floor);
  app.add_option("--edge-lower-gain", f.edge_lower_gain, "brightness factor of the lower floor, 0..1")
      ->capture_default_str()
      ->group(floor);
  app.add_option("--noise-sigma", f.noise_sigma, "Gaussian sensor noise, grey levels (0..64)")
      ->capture_default_str()
      ->group(floor);
  app.add_option("--seed", f.seed, "random seed (procedural floor, sensor noise)")->capture_default_str()->group(floor);
  app.add_option("--camera-stall", f.camera_stall,
                 "fault: the camera delivers no frame from AT_S s after its first delivered frame, for FOR_S s (the "
                 "FIFO stays open; counted as not delivered)")
      ->expected(2)
      ->delimiter(',')
      ->type_name("AT_S,FOR_S")
      ->group(cam);
}

RobotCamera::RobotCamera(const RenderFlags& flags, const Pose2& start_pose) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.flags = flags;
  m.start_inverse = start_pose.inverse();
  if (!flags.truth.empty() && flags.render_to.empty()) throw ConfigError("--truth needs --render-to");
  if (flags.truth == "-") throw ConfigError("--truth -: stdout carries the pty path; give a file name");
  std::tie(m.width, m.height) = parse_frame_size(flags.size);
  if (!(flags.fps > 0.0 && flags.fps <= 100.0)) throw ConfigError(fmt::format("--fps {}: expected (0, 100] Hz", flags.fps));
  sim::SceneParams scene;
  scene.camera = flags.camera.to_setup(m.width, m.height);
  m.camera_offset_m = scene.camera.offset_m;
  if (flags.edge_distance_cm) {
    sim::FloorEdge e;
    if (!std::isfinite(*flags.edge_distance_cm))
      throw ConfigError(fmt::format("--edge-distance-cm {}: expected a finite distance", *flags.edge_distance_cm));
    e.distance_m = *flags.edge_distance_cm / 100.0;
    e.angle_rad = flags.edge_angle_deg / kRadToDeg;
    e.kind = flags.edge_kind == "void"    ? sim::EdgeKind::kVoid
             : flags.edge_kind == "paper" ? sim::EdgeKind::kPaper
                                          : sim::EdgeKind::kDrop;
    if (!(flags.edge_drop_cm > 0.0 && flags.edge_drop_cm <= 1e4))
      throw ConfigError(fmt::format("--edge-drop-cm {}: expected a positive depth in cm", flags.edge_drop_cm));
    e.drop_m = flags.edge_drop_cm / 100.0;
    if (!(flags.edge_lower_gain >= 0.0 && flags.edge_lower_gain <= 1.0))
      throw ConfigError(fmt::format("--edge-lower-gain {}: expected a brightness factor in [0, 1]", flags.edge_lower_gain));
    e.lower_gain = static_cast<float>(flags.edge_lower_gain);
    scene.edge = e;
    m.edge = e;
  }
  if (!flags.camera_stall.empty() &&
      !(flags.camera_stall.size() == 2 && flags.camera_stall[0] >= 0.0 && flags.camera_stall[1] > 0.0 &&
        std::isfinite(flags.camera_stall[0] + flags.camera_stall[1])))
    throw ConfigError("--camera-stall: expected AT_S,FOR_S with AT_S >= 0 and FOR_S > 0 seconds");
  if (!(flags.noise_sigma >= 0.0 && flags.noise_sigma <= 64.0))
    throw ConfigError(fmt::format("--noise-sigma {}: expected 0..64 grey levels", flags.noise_sigma));
  sim::SensorParams sp;
  sp.noise_sigma_levels = flags.noise_sigma;
  sp.validate();
  scene.validate();

  // Output paths, before the (slow) floor is built.
  std::error_code ec;
  const fs::file_status st = fs::status(flags.render_to, ec);
  m.fifo = fs::is_fifo(st);
  if (!m.fifo) {
    if (fs::is_directory(st)) throw OutputError(fmt::format("--render-to '{}': is a directory", flags.render_to));
    const fs::path dir = fs::path(flags.render_to).parent_path();
    if (!dir.empty() && !fs::is_directory(dir, ec))
      throw OutputError(fmt::format("--render-to '{}': directory '{}' does not exist", flags.render_to, dir.string()));
  }
  if (!flags.truth.empty()) {
    const fs::path dir = fs::path(flags.truth).parent_path();
    if (!dir.empty() && !fs::is_directory(dir, ec))
      throw OutputError(fmt::format("--truth '{}': directory '{}' does not exist", flags.truth, dir.string()));
  }
  m.renderer.emplace(scene, make_floor(flags));
  m.sensor.emplace(sp, m.width, m.height, flags.seed);
  m.try_open();
}

RobotCamera::~RobotCamera() {
  if (impl_ && impl_->fd >= 0) ::close(impl_->fd);
}

double RobotCamera::next_frame_s() const noexcept {
  return static_cast<double>(impl_->next_frame) / impl_->flags.fps;
}

void RobotCamera::service(const pioneer::SimRobot& robot) {
  Impl& m = *impl_;
  const Pose2 pose = m.local(robot.true_pose());
  if (m.edge) {
    const double d = m.edge_distance(pose);
    m.min_edge_m = std::min(m.min_edge_m, d);
    if (d < 0.0) m.crossed = true;
  }
  m.try_open();
  m.push();
  if (robot.time_s() + 1e-9 < next_frame_s()) return;
  // A frame is due: capture it from the true pose now.
  const std::int64_t k = m.next_frame++;
  // If the loop fell behind by more than a frame, skip the missed slots (a camera would).
  const auto behind = static_cast<std::int64_t>(std::floor(robot.time_s() * m.flags.fps)) - k;
  if (behind > 0) {
    m.next_frame += behind;
    m.undelivered += behind;
  }
  bool stalled = false;
  if (!m.flags.camera_stall.empty() && m.first_delivery_s) {
    const double since = robot.time_s() - *m.first_delivery_s;
    stalled = since >= m.flags.camera_stall[0] && since < m.flags.camera_stall[0] + m.flags.camera_stall[1];
  }
  if (!stalled) {
    m.renderer->render(pose, m.reflectance);
    m.sensor->expose(m.reflectance, k, m.image);
  }
  const bool deliver = m.fd >= 0 && m.pending.empty() && !stalled;
  if (deliver) {
    m.pending = m.image.pixels;
    m.pending_at = 0;
    ++m.delivered;
    if (!m.first_delivery_s) m.first_delivery_s = robot.time_s();
    m.push();
  } else {
    ++m.undelivered;
    if (stalled) ++m.withheld;
  }
  m.rows.push_back({k, robot.time_s(), pose, m.edge_distance(pose), robot.vel_setpoint_m_s(), robot.true_vel_m_s(),
                    deliver});
}

std::string RobotCamera::finish(const pioneer::SimRobot& robot) {
  Impl& m = *impl_;
  service(robot);  // the final pose counts for the crossing check
  // Give a slow reader a moment for the frame in flight, then close (EOF for the reader).
  for (int i = 0; i < 100 && m.fd >= 0 && !m.pending.empty(); ++i) {
    ::usleep(10000);
    m.push();
  }
  if (m.fd >= 0) ::close(m.fd);
  m.fd = -1;
  if (!m.flags.truth.empty()) {
    OutputFile out(m.flags.truth);
    out.stream() << "frame,time_s,x_cm,y_cm,yaw_deg,edge_dist_cm,cmd_vel_cm_s,true_vel_cm_s,delivered\n";
    for (const TruthRow& r : m.rows)
      out.stream() << fmt::format("{},{:.3f},{:.3f},{:.3f},{:.4f},{},{:.2f},{:.2f},{}\n", r.frame, r.time_s,
                                  r.pose.x_m * 100, r.pose.y_m * 100, r.pose.yaw_rad * kRadToDeg,
                                  std::isfinite(r.edge_m) ? fmt::format("{:.3f}", r.edge_m * 100) : std::string(),
                                  r.cmd_vel_m_s * 100, r.true_vel_m_s * 100, r.delivered ? 1 : 0);
    out.commit();
  }
  const Pose2 p = m.local(robot.true_pose());
  std::string s = fmt::format("render: {} frames written, {} not delivered{}{}; final pose x_cm={:.1f} y_cm={:.1f} "
                              "yaw_deg={:.2f} ({})",
                              m.delivered, m.undelivered,
                              m.withheld > 0 ? fmt::format(" ({} withheld by --camera-stall)", m.withheld) : "",
                              m.write_error.empty() ? "" : fmt::format(" (output closed: {})", m.write_error),
                              p.x_m * 100, p.y_m * 100, p.yaw_rad * kRadToDeg,
                              robot.true_vel_m_s() == 0.0 ? "at rest" : "still moving");
  if (m.edge)
    s += fmt::format(", camera-to-edge {:.1f} cm{}, crossed the edge: {}", m.edge_distance(p) * 100,
                     robot.true_vel_m_s() == 0.0 ? " at the final stop" : " (not stopped)", m.crossed ? "yes" : "no");
  return s;
}

}  // namespace mvnav::tools
