// mvnav-sim: renders what the thesis camera sees of a flat textured floor while the robot
// drives, encodes it (mvnav::av::MvEncoder) and writes the exact ground truth.
// Parsing and wiring only; the simulator is mvnav::sim.
#include "camera_options.hpp"
#include "cli_common.hpp"
#include "field_input.hpp"
#include "setup_file.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/mv_encoder.hpp"
#include "mvnav/av/sim_recording.hpp"
#include "mvnav/error.hpp"
#include "mvnav/sim/procedural.hpp"
#include "mvnav/sim/run.hpp"
#include "mvnav/sim/simulator.hpp"
#include "mvnav/sim/spec.hpp"
#include "mvnav/version.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using mvnav::ConfigError;
using mvnav::tools::parse_frame_size;

struct Options {
  std::vector<std::string> segments;
  double still_before_s = 0.5;
  double still_after_s = 0.5;
  std::string output;
  std::string truth;
  std::string mv_log;
  std::string frames_dir;
  std::string codec = "mpeg4";
  int quality = 0;
  int gop = 0;
  std::string size = "320x240";
  double fps = 10.0;
  mvnav::tools::CameraFlags camera;
  std::string surface = "carpet";
  std::string texture;
  double texel_cm = 0.3;
  int surface_size_px = 2048;
  std::vector<std::string> rects;
  std::optional<double> edge_distance_cm;
  double edge_angle_deg = 0.0;
  std::string edge_kind = "drop";
  double edge_drop_cm = 20.0;
  double edge_lower_gain = 1.0;
  double noise_sigma = 0.0;
  double exposure = 0.0;
  int blur_subframes = 6;
  double flicker = 0.0;
  std::string glare;
  int supersample = 2;
  std::uint64_t seed = 1;
  bool quiet = false;
};

/// The floor surface from --texture or --surface. Texture problems name the flag and file.
std::shared_ptr<const mvnav::sim::Surface> make_surface(const Options& opt) {
  if (!opt.texture.empty()) {
    if (!(opt.texel_cm > 0.0 && opt.texel_cm <= 100.0))
      throw ConfigError(fmt::format("--texel-cm {}: expected a texel size in (0, 100] cm", opt.texel_cm));
    return mvnav::sim::make_image_surface(mvnav::av::read_floor_texture(opt.texture, "--texture"),
                                          opt.texel_cm / 100.0);
  }
  return mvnav::sim::make_procedural_surface(mvnav::sim::parse_surface_kind(opt.surface, "--surface"), opt.seed,
                                             opt.surface_size_px);
}

void check_output_dir(const std::string& flag, const std::string& path) {
  if (path.empty() || path == "-") return;
  const fs::path dir = fs::path(path).parent_path();
  std::error_code ec;
  if (!dir.empty() && !fs::is_directory(dir, ec))
    throw mvnav::IoError(fmt::format("{} '{}': directory '{}' does not exist", flag, path, dir.string()));
}

/// The simulation from the flags; everything the command line can get wrong is checked
/// before any output is started.
mvnav::sim::SimParams make_sim_params(const Options& opt, int width, int height) {
  if (!(opt.fps > 0.0 && opt.fps <= 1000.0)) throw ConfigError(fmt::format("--fps {}: expected (0, 1000] Hz", opt.fps));
  mvnav::sim::SimParams params;
  params.frame_rate_hz = opt.fps;
  params.seed = opt.seed;
  params.scene.camera = opt.camera.to_setup(width, height);
  params.scene.quality.samples_u = opt.supersample;
  params.scene.quality.max_samples_v = 4 * opt.supersample;
  for (const std::string& r : opt.rects) params.scene.rects.push_back(mvnav::sim::parse_rect(r, "--rect"));
  if (opt.edge_distance_cm) {
    mvnav::sim::FloorEdge e;
    e.distance_m = *opt.edge_distance_cm / 100.0;
    e.angle_rad = mvnav::deg_to_rad(opt.edge_angle_deg);
    e.kind = opt.edge_kind == "void"    ? mvnav::sim::EdgeKind::kVoid
             : opt.edge_kind == "paper" ? mvnav::sim::EdgeKind::kPaper
                                        : mvnav::sim::EdgeKind::kDrop;
    if (!(opt.edge_drop_cm > 0.0 && opt.edge_drop_cm <= 1e4))
      throw ConfigError(fmt::format("--edge-drop-cm {}: expected a positive depth in cm", opt.edge_drop_cm));
    e.drop_m = opt.edge_drop_cm / 100.0;
    if (!(opt.edge_lower_gain >= 0.0 && opt.edge_lower_gain <= 1.0))
      throw ConfigError(fmt::format("--edge-lower-gain {}: expected a brightness factor in [0, 1]", opt.edge_lower_gain));
    e.lower_gain = static_cast<float>(opt.edge_lower_gain);
    params.scene.edge = e;
  }
  params.sensor.noise_sigma_levels = opt.noise_sigma;
  params.sensor.exposure_fraction = opt.exposure;
  params.sensor.blur_subframes = opt.blur_subframes;
  params.sensor.flicker_amplitude = opt.flicker;
  if (!opt.glare.empty()) params.sensor.glare = mvnav::sim::parse_glare(opt.glare, "--glare");
  params.validate();
  return params;
}

void check_outputs(const Options& opt) {
  if (opt.output == "-") throw ConfigError("--output -: the video cannot go to stdout; give a file name");
  if (opt.truth == "-" && opt.mv_log == "-")
    throw ConfigError("--truth - and --mv-log - both on stdout: give one of them a file");
  check_output_dir("--output", opt.output);
  check_output_dir("--truth", opt.truth);
  check_output_dir("--mv-log", opt.mv_log);
  if (!opt.frames_dir.empty()) {
    std::error_code ec;
    if (!fs::is_directory(opt.frames_dir, ec))
      throw mvnav::IoError(fmt::format("--frames-dir '{}': not an existing directory", opt.frames_dir));
  }
}

/// The encoder of --output / --mv-log (none without either); its errors name the flags.
std::optional<mvnav::av::MvEncoder> make_encoder(const Options& opt, int width, int height) {
  std::optional<mvnav::av::MvEncoder> encoder;
  if (opt.output.empty() && opt.mv_log.empty()) return encoder;
  mvnav::av::EncoderOptions eo;
  eo.codec = opt.codec;
  eo.width_px = width;
  eo.height_px = height;
  eo.frame_rate_hz = opt.fps;
  eo.quality = opt.quality;
  eo.gop_frames = opt.gop;
  eo.output_path = opt.output;
  auto reword = [&](const std::string& m) {
    return fmt::format("--codec {} --quality {} --gop {} --size {}{}: {}", opt.codec, opt.quality, opt.gop, opt.size,
                       opt.output.empty() ? "" : " --output '" + opt.output + "'", m);
  };
  try {
    encoder.emplace(eo);
  } catch (const ConfigError& e) {
    throw ConfigError(reword(e.what()));
  } catch (const mvnav::Error& e) {
    throw mvnav::IoError(reword(e.what()));
  }
  return encoder;
}

/// Renders, encodes and writes every frame (mvnav::av::record_simulation).
void simulate(const Options& opt, mvnav::sim::SimRun& run, std::optional<mvnav::av::MvEncoder>& encoder) {
  mvnav::tools::OutputFile truth_file(opt.truth);
  mvnav::tools::OutputFile mv_file(opt.mv_log);
  mvnav::tools::ProgressLine progress(!opt.quiet && mvnav::tools::stderr_is_terminal());
  mvnav::av::SimRecording out;
  out.encoder = encoder ? &*encoder : nullptr;
  out.truth = truth_file.active() ? &truth_file.stream() : nullptr;
  out.mv_log = mv_file.active() ? &mv_file.stream() : nullptr;
  out.frames_dir = opt.frames_dir;
  out.progress = [&](std::int64_t done, std::int64_t total) { progress.update(done, total); };
  mvnav::av::record_simulation(run, out);
  progress.finish();
  truth_file.commit();
  mv_file.commit();
}

void print_summary(const Options& opt, mvnav::sim::SimRun& run, const mvnav::sim::Trajectory& trajectory, int width,
                   int height, const std::optional<mvnav::av::MvEncoder>& encoder) {
  const mvnav::sim::RunTimings& t = run.timings();
  const double n = static_cast<double>(run.frames());
  fmt::print(stderr,
             "mvnav-sim: {} frames {}x{} at {} fps, {:.2f} s of driving; floor {} ({:.0f} ms to build), "
             "{:.1f} samples/px ({:.0f} ms tables)\n",
             run.frames(), width, height, opt.fps, trajectory.duration_s(),
             opt.texture.empty() ? opt.surface : "'" + opt.texture + "'", t.surface_ms,
             static_cast<double>(run.simulator().renderer().sample_count()) / (static_cast<double>(width) * height),
             t.tables_ms);
  // Wall-clock times; the render's CPU time too, which a busy machine does not inflate.
  fmt::print(stderr, "mvnav-sim: render {:.2f} ms/frame ({:.0f} frames/s; CPU {:.2f} ms/frame)", t.render_ms / n,
             1000.0 * n / t.render_ms, t.render_cpu_ms / n);
  if (encoder)
    fmt::print(stderr, ", encode+decode ({}) {:.2f} ms/frame, {:.1f} kB", encoder->encoder_name(), t.encode_ms / n,
               static_cast<double>(encoder->bytes_encoded()) / 1000.0);
  fmt::print(stderr, "; overall {:.0f} frames/s\n", 1000.0 * n / t.total_ms);
}

int run(const Options& opt) {
  std::vector<mvnav::sim::Segment> segments;
  for (const std::string& s : opt.segments) segments.push_back(mvnav::sim::parse_segment(s, "--segment"));
  for (const auto& [flag, v] : {std::pair{"--still-before-s", opt.still_before_s}, {"--still-after-s", opt.still_after_s}})
    if (!(v >= 0.0 && v <= 1e5)) throw ConfigError(fmt::format("{} {}: expected a time >= 0 s", flag, v));
  const auto [width, height] = parse_frame_size(opt.size);
  const mvnav::sim::SimParams params = make_sim_params(opt, width, height);
  const mvnav::sim::Trajectory trajectory(std::move(segments), opt.still_before_s, opt.still_after_s);
  const std::int64_t frames = trajectory.frame_count(opt.fps);
  if (frames > 1'000'000)
    throw ConfigError(fmt::format("the run would take {} frames ({:.0f} s at {} fps); at most 1000000", frames,
                                  trajectory.duration_s(), opt.fps));
  check_outputs(opt);
  // Outputs (mvnav::io::OutputTarget: regular files appear under their names when complete).
  std::optional<mvnav::av::MvEncoder> encoder = make_encoder(opt, width, height);
  // The floor and the simulator (after the outputs: encoder settings fail fast).
  mvnav::sim::SimRun sim(params, trajectory, [&opt] { return make_surface(opt); });
  simulate(opt, sim, encoder);
  if (!opt.quiet) print_summary(opt, sim, trajectory, width, height, encoder);
  return mvnav::tools::kExitOk;
}

void add_trajectory_flags(CLI::App& app, Options& opt) {
  const char* traj = "Trajectory";
  app.add_option("--segment", opt.segments,
                 "drive at V_CM_S (forward cm/s, negative = backward) and W_DEG_S (turn rate, degrees/s, "
                 "counter-clockwise = left positive) for SECONDS (> 0); repeatable, driven in order")
      ->type_name("V_CM_S,W_DEG_S,SECONDS")
      ->allow_extra_args(false)
      ->group(traj);
  app.add_option("--still-before-s", opt.still_before_s, "standing still before the first segment, s (>= 0)")
      ->capture_default_str()
      ->group(traj);
  app.add_option("--still-after-s", opt.still_after_s, "standing still after the last segment, s (>= 0)")
      ->capture_default_str()
      ->group(traj);
}

void add_output_flags(CLI::App& app, Options& opt) {
  const char* out = "Output";
  app.add_option("-o,--output", opt.output,
                 "encoded video, written through the encoder (container from the extension: .mp4, .mkv, .avi, "
                 ".m4v, .h264 ...); written under a temporary name and renamed when complete")
      ->group(out);
  app.add_option("--truth", opt.truth,
                 "ground-truth CSV, one row per frame: frame,time_s,x_cm,y_cm,yaw_deg of the rotation centre in the "
                 "start frame (x forward, y left, yaw counter-clockwise, continuous: not wrapped), plus "
                 "edge_dist_cm with --edge-distance-cm: signed perpendicular distance from the camera's foot point "
                 "to the edge line, positive while the edge is ahead")
      ->group(out);
  app.add_option("--mv-log", opt.mv_log, "also write the decoded motion vectors of every frame (mv_log.hpp format)")
      ->group(out);
  app.add_option("--frames-dir", opt.frames_dir, "also write every rendered frame as DIR/frame_NNNNN.png")->group(out);
  app.add_option("--codec", opt.codec, "video codec: mpeg4 (quarter-pel), h264 = libx264, mpeg2video, h263")
      ->check(CLI::IsMember({"mpeg4", "h264", "libx264", "mpeg2video", "h263"}))
      ->capture_default_str()
      ->group(out);
  app.add_option("--quality", opt.quality, "quantiser: 0 = codec default; mpeg4/mpeg2video/h263 qscale 1..31, "
                                           "libx264 crf 0..51 (lower = better)")
      ->check(CLI::Range(0, 51))
      ->capture_default_str()
      ->group(out);
  app.add_option("--gop", opt.gop, "frames between I-frames (0 = one I-frame at the start only)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str()
      ->group(out);
}

void add_camera_and_floor_flags(CLI::App& app, Options& opt) {
  const char* cam = "Camera setup";
  app.add_option("--size", opt.size, "frame size, pixels")->type_name("WxH")->capture_default_str()->group(cam);
  app.add_option("--fps", opt.fps, "frame rate, frames per second")->capture_default_str()->group(cam);
  mvnav::tools::add_camera_flags(app, opt.camera);
  app.add_option("--supersample", opt.supersample,
                 "samples across each pixel (1..8; down a pixel they follow the floor footprint's anisotropy, up to "
                 "4x this); 2 is alias-free, 4 is sharper and four times as slow")
      ->check(CLI::Range(1, 8))
      ->capture_default_str()
      ->group(cam);

  const char* floor = "Floor";
  auto* surface_opt =
      app.add_option("--surface", opt.surface,
                     "procedural floor: carpet (fine multi-octave noise), tiles (30 cm tiles, dark grout lines, "
                     "little texture), glossy (low contrast), paper (plain white, textureless)")
          ->check(CLI::IsMember({"carpet", "tiles", "glossy", "paper"}))
          ->capture_default_str()
          ->group(floor);
  app.add_option("--texture", opt.texture,
                 "floor photograph (PNG, read with libavcodec; converted to grey), tiled over the floor; image "
                 "columns run along the start heading")
      ->excludes(surface_opt)
      ->group(floor);
  app.add_option("--texel-cm", opt.texel_cm, "size of one --texture pixel on the floor, cm")
      ->capture_default_str()
      ->group(floor);
  app.add_option("--surface-size-px", opt.surface_size_px,
                 "procedural texture size (power of two; period = size x about 1 mm); smaller builds faster")
      ->check(CLI::IsMember({64, 128, 256, 512, 1024, 2048, 4096}))
      ->capture_default_str()
      ->group(floor);
  app.add_option("--rect", opt.rects,
                 "textureless rectangle on the floor, start frame: centre X_CM,Y_CM, sides LENGTH_CM (along its "
                 "ANGLE_DEG, default 0 = the start heading) and WIDTH_CM, uniform GREY level (default 153); repeatable")
      ->type_name("X_CM,Y_CM,LENGTH_CM,WIDTH_CM[,ANGLE_DEG[,GREY]]")
      ->allow_extra_args(false)
      ->group(floor);
  app.add_option("--edge-distance-cm", opt.edge_distance_cm,
                 "adds a straight floor edge (precipice) this far ahead of the camera's start foot point, measured "
                 "perpendicular to the edge")
      ->group(floor);
  app.add_option("--edge-angle-deg", opt.edge_angle_deg,
                 "direction of the edge's normal from the start heading, counter-clockwise; 0 = the edge crosses the "
                 "path at right angles, 40 = the thesis' side approach")
      ->capture_default_str()
      ->group(floor);
  app.add_option("--edge-kind", opt.edge_kind,
                 "beyond the edge: drop (a lower floor --edge-drop-cm down, same surface), void (black), paper "
                 "(white paper at floor level, the thesis' simulated precipice)")
      ->check(CLI::IsMember({"drop", "void", "paper"}))
      ->capture_default_str()
      ->group(floor);
  app.add_option("--edge-drop-cm", opt.edge_drop_cm, "depth of the lower floor for --edge-kind drop, cm")
      ->capture_default_str()
      ->group(floor);
  app.add_option("--edge-lower-gain", opt.edge_lower_gain,
                 "brightness factor of the lower floor (0..1; 1 = as lit as the upper floor, so only motion tells "
                 "the drop)")
      ->capture_default_str()
      ->group(floor);
}

void add_sensor_flags(CLI::App& app, Options& opt) {
  const char* sensor = "Sensor";
  app.add_option("--noise-sigma", opt.noise_sigma, "Gaussian sensor noise, standard deviation in grey levels (0..64)")
      ->capture_default_str()
      ->group(sensor);
  app.add_option("--exposure", opt.exposure,
                 "exposure time as a fraction of the frame interval (0..1), centred on the frame time: motion blur")
      ->capture_default_str()
      ->group(sensor);
  app.add_option("--blur-subframes", opt.blur_subframes, "poses averaged over the exposure (2..64)")
      ->capture_default_str()
      ->group(sensor);
  app.add_option("--flicker", opt.flicker,
                 "brightness flicker: each frame's gain drawn uniformly from [1 - A, 1 + A] (0..0.9)")
      ->capture_default_str()
      ->group(sensor);
  app.add_option("--glare", opt.glare,
                 "camera-fixed glare spot: Gaussian blob at pixel U_PX,V_PX with sigma RADIUS_PX, STRENGTH grey levels "
                 "at its centre")
      ->type_name("U_PX,V_PX,RADIUS_PX,STRENGTH")
      ->group(sensor);
  app.add_option("--seed", opt.seed, "random seed (procedural floor, noise, flicker)")->capture_default_str();
  app.add_flag("-q,--quiet", opt.quiet, "no summary on stderr");
}

}  // namespace

int main(int argc, char** argv) {
  constexpr const char* kHelp = R"(mvnav-sim: renders what the thesis camera sees of a flat textured floor while the robot drives, encodes it and writes the exact ground truth.
The robot stands still for --still-before-s, drives each --segment in order (constant velocity, exact circular arcs), then stands still for --still-after-s. Frame i is taken at i / fps.
Rendering is exact ray-plane intersection per sample, box-filtered pixels with filtered (mip-mapped) texture; see mvnav/sim/renderer.hpp. A summary (frames, render and encode ms/frame, frames/s) goes to stderr at the end.
Example: mvnav-sim --segment 10,0,10 --output run.mp4 --truth run.csv)";
  mvnav::tools::ToolApp tool({"mvnav-sim", kHelp, "setup file (TOML: key = value per flag, e.g. height-cm = 31)"});
  CLI::App& app = tool.app();
  Options opt;

  add_trajectory_flags(app, opt);
  add_output_flags(app, opt);
  add_camera_and_floor_flags(app, opt);
  add_sensor_flags(app, opt);
  return tool.run(argc, argv, [&] { return run(opt); });
}
