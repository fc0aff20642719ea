#include "pictures.hpp"

#include "cli_common.hpp"
#include "field_input.hpp"
#include "truth_csv.hpp"

#include "mvnav/av/video_writer.hpp"
#include "mvnav/error.hpp"
#include "mvnav/geometry.hpp"
#include "mvnav/viz/svg.hpp"

#include <fmt/format.h>

#include <filesystem>

namespace mvnav::tools {

namespace {

av::RgbView view_of(const viz::RgbImage& img) {
  return av::RgbView{img.width_px(), img.height_px(), img.data(), img.stride_bytes()};
}

/// Runs `f`, turning write failures of the library into OutputError (exit code 4).
template <class F>
void as_output(F&& f) {
  try {
    f();
  } catch (const OutputError&) {
    throw;
  } catch (const IoError& e) {
    throw OutputError(e.what());
  } catch (const DecodeError& e) {
    throw OutputError(e.what());
  }
}

}  // namespace

viz::OdometryOverlayText overlay_text(const MotionField& field, StepStatus status, MotionClass motion,
                                      int valid_blocks, double step_m, double step_rad, double distance_m,
                                      double turn_rad, const Pose2& pose) {
  viz::OdometryOverlayText t;
  t.frame_index = field.frame_index();
  t.time_s = field.time_s();
  t.type = field.type();
  t.status = status;
  t.motion = motion;
  t.valid_blocks = valid_blocks;
  t.step_m = step_m;
  t.step_rad = step_rad;
  t.distance_m = distance_m;
  t.turn_rad = turn_rad;
  t.x_m = pose.x_m;
  t.y_m = pose.y_m;
  t.yaw_rad = pose.yaw_rad;
  return t;
}

void add_picture_flags(CLI::App& app, PictureFlags& f) {
  const std::string g = "Pictures";
  app.add_option("--overlay", f.overlay,
                 "write the input video with the analysis drawn on it (macroblock grid, vectors coloured by vote, "
                 "virtual square, vanishing point, motion and distance) to this file (.mp4/.mkv/.avi); video input only")
      ->group(g);
  add_snapshot_flags(app, f, g);
  app.add_option("--overlay-scale", f.overlay_scale,
                 "upscale factor of overlay and snapshots (0 = auto: x1 with --overlay, whose encoding cost grows with the "
                 "pixels; snapshots alone about 640 px wide)")
      ->check(CLI::Range(0, 8))
      ->capture_default_str()
      ->group(g);
  app.add_option("--plot", f.plot,
                 "write the trajectory map (path on a metric grid in cm, start and end poses) as SVG to this file")
      ->group(g);
  app.add_option("--truth", f.truth,
                 "simulator truth CSV (mvnav-sim --truth) drawn on the --plot map with the end-point error")
      ->group(g);
}

Pictures::Pictures(const PictureFlags& flags, const std::string& input_path, bool input_is_video)
    : flags_(flags), input_path_(input_path), pending_snapshots_(flags.snapshots.begin(), flags.snapshots.end()) {
  if (flags_.wants_frames() && !input_is_video)
    throw ConfigError(fmt::format("--overlay/--snapshot need a video input: '{}' is a motion-vector log, which holds "
                                  "no pictures (run on the video it came from)",
                                  input_path));
  if (!flags_.truth.empty() && flags_.plot.empty())
    throw ConfigError("--truth is drawn on the --plot map: give --plot FILE.svg too");
  check_snapshot_flags(flags_);
  if (!flags_.truth.empty())
    for (const TruthRow& r : read_truth_csv(flags_.truth)) truth_.push_back(r.pose);
}

Pictures::~Pictures() = default;

std::string Pictures::snapshot_path(std::int64_t frame) const {
  return tools::snapshot_path(flags_, input_path_, frame);
}

void Pictures::add(const PictureFrame& frame, const CameraSetup& setup, double eval_top_fraction, double frame_rate_hz) {
  ++frames_;
  last_frame_index_ = frame.field->frame_index();
  if (!flags_.plot.empty()) {
    if (path_.empty()) path_.push_back(Pose2{});  // the start, before the first frame's step
    path_.push_back(Pose2{frame.text.x_m, frame.text.y_m, frame.text.yaw_rad});
  }
  if (!flags_.wants_frames()) return;
  const std::int64_t n = frame.field->frame_index();
  const bool snap = pending_snapshots_.count(n) > 0 || (flags_.snapshot_every > 0 && n % flags_.snapshot_every == 0);
  if (!snap && flags_.overlay.empty()) return;
  if (!overlay_) {
    viz::OverlayStyle style;
    // Auto: x1 when writing a video (the encoder's cost grows with the pixels: at x2 a
    // 320x240 run costs 7.4x a plain run, at x1 2.8x; the 5x7 font stays legible), about
    // 640 px wide for snapshots alone.
    style.scale = flags_.overlay_scale != 0 ? flags_.overlay_scale : (flags_.overlay.empty() ? 0 : 1);
    overlay_.emplace(derive_geometry(setup), style, eval_top_fraction);
  }
  const GrayImage empty;
  const GrayImage& luma = frame.luma != nullptr ? *frame.luma : empty;
  if (frame.planar_uses != nullptr)
    overlay_->render_planar(luma, *frame.field, *frame.planar_uses, frame.planar_dominant, frame.text, canvas_);
  else
    overlay_->render(luma, *frame.field, frame.classification, frame.text, canvas_);
  if (!flags_.overlay.empty()) {
    as_output([&] {
      if (!video_) {
        av::VideoWriterOptions o;
        o.frame_rate_hz = frame_rate_hz > 0 ? frame_rate_hz : 10.0;
        o.threads = 2;
        video_ = std::make_unique<av::VideoWriter>(flags_.overlay, canvas_.width_px(), canvas_.height_px(), o);
      }
      video_->write(view_of(canvas_));
    });
  }
  if (snap) {
    const std::string path = snapshot_path(n);
    as_output([&] { av::write_png_rgb(path, view_of(canvas_)); });
    pending_snapshots_.erase(n);
    written_.push_back(path);
  }
}

void Pictures::finish() {
  if (!pending_snapshots_.empty())
    throw FormatError(fmt::format("--snapshot {}: '{}' has no such frame (its frames are 0..{})",
                                  *pending_snapshots_.begin(), input_path_, last_frame_index_));
  if (video_) {
    as_output([&] { video_->finish(); });
    written_.push_back(flags_.overlay);
  }
  if (!flags_.plot.empty() && !path_.empty()) {
    viz::TrajectoryMap map;
    map.title = fmt::format("mvnav-odom: {}", std::filesystem::path(input_path_).filename().string());
    map.estimate = path_;
    map.truth = truth_;
    const std::string svg = viz::trajectory_map_svg(map);
    OutputFile out(flags_.plot);
    out.stream() << svg;
    out.commit();
    written_.push_back(flags_.plot);
  }
}

}  // namespace mvnav::tools
