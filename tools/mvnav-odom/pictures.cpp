#include "pictures.hpp"

#include "field_input.hpp"

#include "mvnav/error.hpp"
#include "mvnav/io/truth_csv.hpp"

#include <fmt/format.h>

#include <filesystem>

namespace mvnav::tools {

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

namespace {

viz::OdometryPicturesParams pictures_params(const PictureFlags& f) {
  return {!f.overlay.empty(), f.snapshots, f.snapshot_every, f.overlay_scale, !f.plot.empty()};
}

}  // namespace

Pictures::Pictures(const PictureFlags& flags, const std::string& input_path, bool input_is_video)
    : flags_(flags), input_path_(input_path), pictures_(pictures_params(flags)), files_(flags.overlay) {
  if (flags_.wants_frames() && !input_is_video)
    throw ConfigError(fmt::format("--overlay/--snapshot need a video input: '{}' is a motion-vector log, which holds "
                                  "no pictures (run on the video it came from)",
                                  input_path));
  if (!flags_.truth.empty() && flags_.plot.empty())
    throw ConfigError("--truth is drawn on the --plot map: give --plot FILE.svg too");
  check_snapshot_flags(flags_);
  if (!flags_.truth.empty())
    for (const io::TruthRow& r : io::read_truth_csv(flags_.truth)) truth_.push_back(r.pose);
}

void Pictures::add(const OdometryRunFrame& frame, const GrayImage& picture, const CameraSetup& setup,
                   double eval_top_fraction, double frame_rate_hz) {
  if (!flags_.any()) return;
  const auto painted = pictures_.add(viz::picture_frame(frame, &picture), setup, eval_top_fraction);
  if (painted.canvas == nullptr) return;
  const viz::RgbImage& c = *painted.canvas;
  const av::RgbView view{c.width_px(), c.height_px(), c.data(), c.stride_bytes()};
  if (files_.has_video()) files_.add_video_frame(view, frame_rate_hz);
  if (painted.snapshot) files_.write_still(snapshot_path(flags_, input_path_, frame.field->frame_index()), view);
}

void Pictures::finish() {
  if (!pictures_.missing_snapshots().empty())
    throw FormatError(fmt::format("--snapshot {}: '{}' has no such frame (its frames are 0..{})",
                                  *pictures_.missing_snapshots().begin(), input_path_, pictures_.last_frame_index()));
  files_.finish();
  const std::string title = fmt::format("mvnav-odom: {}", std::filesystem::path(input_path_).filename().string());
  if (const auto svg = pictures_.map_svg(title, truth_)) {
    OutputFile out(flags_.plot);
    out.stream() << *svg;
    out.commit();
  }
}

}  // namespace mvnav::tools
