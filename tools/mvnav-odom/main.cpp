// mvnav-odom: visual odometry of a recorded video, a motion-vector log or a camera. Flags,
// wiring and printing: the run is mvnav::av::OdometryJob (a batch run_odometry_batch), its
// pictures mvnav::viz::OdometryPictures.
#include "camera_options.hpp"
#include "cli_common.hpp"
#include "field_input.hpp"
#include "interrupt.hpp"
#include "live_options.hpp"
#include "odometry_options.hpp"
#include "setup_file.hpp"
#include "snapshot_options.hpp"

#include "mvnav/av/odometry_job.hpp"
#include "mvnav/av/picture_files.hpp"
#include "mvnav/error.hpp"
#include "mvnav/io/batch.hpp"
#include "mvnav/io/trajectory_writer.hpp"
#include "mvnav/io/truth_csv.hpp"
#include "mvnav/long_baseline.hpp"
#include "mvnav/viz/odometry_pictures.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace {

using mvnav::ConfigError;

/// --overlay (video), --snapshot/--snapshot-every (PNG), --plot (SVG map, with --truth).
struct PictureFlags : mvnav::tools::SnapshotFlags {
  std::string overlay;
  std::string plot;
  std::string truth;
  int overlay_scale = 0;  ///< 0 = auto

  [[nodiscard]] bool wants_frames() const noexcept { return !overlay.empty() || wants_snapshots(); }
  [[nodiscard]] bool any() const noexcept { return wants_frames() || !plot.empty(); }
};

struct Options {
  std::string input;
  std::vector<std::string> inputs;  ///< INPUT...: more than one is a batch
  std::string output = "-";
  std::string output_dir;  ///< batch: one trajectory per input here, and the summary
  int jobs = 0;            ///< batch: recordings analysed at once (0 = one per core)
  bool quiet = false;      ///< batch: no per-run summary or progress
  std::string format = "csv";
  std::string dump_mvs;
  int threads = 1;
  int refine_iterations = mvnav::RefineParams{}.iterations;
  int max_baseline = mvnav::LongBaselineParams{}.max_frames;
  std::optional<double> calibrate_distance_cm;
  std::optional<double> calibrate_angle_deg;
  bool live = false;             ///< INPUT through the live path (always for /dev/ paths)
  std::int64_t frames = 0;       ///< stop after this many frames (0 = all)
  double duration_s = 0.0;       ///< stop at this stream time (0 = the end)
  mvnav::tools::LiveFlags live_flags;
  mvnav::tools::CameraFlags camera;
  mvnav::tools::OdometryFlags odometry;
  mvnav::tools::ReferenceIntervalFlags interval;
  PictureFlags pictures;
};

/// Whether the input is a video; refuses a log for the re-encoder path before any output.
bool checked_input(const Options& opt, const mvnav::av::FieldInput& input) {
  if (opt.interval.reencodes() && !input.is_video())
    throw ConfigError(fmt::format("{} needs a video input: '{}' is a motion-vector log (it has no pictures to "
                                  "re-encode)",
                                  opt.interval.reference_interval != "1"
                                      ? "--reference-interval " + opt.interval.reference_interval
                                      : std::string("--me-range-px"),
                                  input.path()));
  return input.is_video();
}

/// The library job's parameters (flags checked first); a camera (or --live) input is read
/// through the live path, which Ctrl-C ends with complete output.
mvnav::av::OdometryJobParams job_params(const Options& opt) {
  const mvnav::VOdometryParams thesis = opt.odometry.to_params();
  opt.camera.validate();
  opt.interval.validate();
  const auto method = opt.odometry.method == "planar" ? mvnav::OdometryMethod::kPlanar : mvnav::OdometryMethod::kThesis;
  mvnav::av::OdometryJobParams p{
      .input = {.threads = opt.threads, .max_frames = opt.frames, .max_duration_s = opt.duration_s},
      .session = {.run = {.pipeline = mvnav::odometry_pipeline_params(method, thesis),
                          .search_range_px = opt.interval.search_range_px,
                          .planar_uses = opt.pictures.wants_frames()},
                  .reencode = opt.interval.encoder_options()},
      .output = opt.output, .format = mvnav::io::trajectory_format(opt.format), .dump_mvs = opt.dump_mvs,
      // The planar method writes a version 2 log: its fields carry texture centroids.
      .dump_texture_centroids = method == mvnav::OdometryMethod::kPlanar};
  mvnav::OdometryPipelineParams& pp = p.session.run.pipeline;
  pp.refine.iterations = opt.refine_iterations;
  pp.max_baseline_frames = opt.max_baseline;
  pp.thesis_debug = opt.pictures.wants_frames();
  if (opt.live || mvnav::av::FieldInput::is_device_path(opt.input)) p.input.live = opt.live_flags.to_interruptible_options();
  return p;
}

/// The pictures: what is painted is mvnav::viz, the files mvnav::av; the plot a text file.
class Pictures {
 public:
  /// Checks the flags against the input; reads --truth now, so a bad file fails before any output.
  Pictures(const PictureFlags& flags, const std::string& input_path, bool input_is_video)
      : flags_(flags),
        input_path_(input_path),
        pictures_({!flags.overlay.empty(), flags.snapshots, flags.snapshot_every, flags.overlay_scale,
                   !flags.plot.empty()}),
        files_(flags.overlay) {
    if (flags_.wants_frames() && !input_is_video)
      throw ConfigError(fmt::format("--overlay/--snapshot need a video input: '{}' is a motion-vector log, which "
                                    "holds no pictures (run on the video it came from)",
                                    input_path));
    if (!flags_.truth.empty() && flags_.plot.empty())
      throw ConfigError("--truth is drawn on the --plot map: give --plot FILE.svg too");
    mvnav::tools::check_snapshot_flags(flags_);
    if (!flags_.truth.empty()) truth_ = mvnav::io::read_truth_poses(flags_.truth);
  }

  void add(const mvnav::OdometryRunFrame& frame, const mvnav::GrayImage& picture, const mvnav::OdometryRun& run,
           double frame_rate_hz) {
    if (!flags_.any()) return;
    const auto painted = pictures_.add(mvnav::viz::picture_frame(frame, &picture), run.ideal_lut().setup(),
                                       run.eval_top_fraction());
    if (painted.canvas == nullptr) return;
    const mvnav::viz::RgbImage& c = *painted.canvas;
    const mvnav::av::RgbView view{c.width_px(), c.height_px(), c.data(), c.stride_bytes()};
    if (files_.has_video()) files_.add_video_frame(view, frame_rate_hz);
    if (painted.snapshot)
      files_.write_still(mvnav::tools::snapshot_path(flags_, input_path_, frame.field->frame_index()), view);
  }

  /// Completes the overlay, writes the plot; a requested snapshot not in the input is an error.
  void finish() {
    pictures_.check_snapshots_taken(input_path_);
    files_.finish();
    const auto name = std::filesystem::path(input_path_).filename().string();
    if (const auto svg = pictures_.map_svg(fmt::format("mvnav-odom: {}", name), truth_))
      mvnav::io::write_text_file(flags_.plot, *svg);
  }

 private:
  PictureFlags flags_;
  std::string input_path_;
  mvnav::viz::OdometryPictures pictures_;
  mvnav::av::PictureFiles files_;
  std::vector<mvnav::Pose2> truth_;
};

/// One run: the library's job, its pictures, the summary.
class OdomRun {
 public:
  explicit OdomRun(const Options& opt)
      : opt_(opt),
        job_(opt.input, opt.camera.for_size(), with_pictures(job_params(opt))),
        progress_(!opt.quiet && mvnav::tools::stderr_is_terminal()) {}

  int run() {
    job_.run([this](const mvnav::OdometryRunFrame& f, const mvnav::GrayImage& picture) {
      pictures_->add(f, picture, job_.result(), job_.input().frame_rate_hz());
    }, [this](const mvnav::av::Progress& p) { progress_.update(p.frames_done, p.frames_total ? *p.frames_total : -1); });
    progress_.finish();
    pictures_->finish();
    job_.commit();
    if (!opt_.quiet) fmt::print(stderr, "{}", job_.summary("mvnav-odom: "));
    if (mvnav::tools::interrupted())
      fmt::print(stderr, "mvnav-odom: interrupted ({}); the output is complete\n", mvnav::tools::interrupt_signal_name());
    mvnav::report_bias_calibration(job_.result(), opt_.calibrate_distance_cm, opt_.calibrate_angle_deg,
                                   [](const std::string& line) { fmt::print(stderr, "{}\n", line); });
    return mvnav::tools::kExitOk;
  }

 private:
  /// The pictures are checked against the opened input before any output is opened.
  mvnav::av::OdometryJobParams with_pictures(mvnav::av::OdometryJobParams p) {
    p.check_input = [this](const mvnav::av::FieldInput& in) {
      pictures_.emplace(opt_.pictures, opt_.input, checked_input(opt_, in));
      if (const auto* live = in.live()) mvnav::tools::print_live_setup("mvnav-odom", *live);
    };
    return p;
  }

  const Options& opt_;
  std::optional<Pictures> pictures_;  // made by the job's input check, so before job_
  mvnav::av::OdometryJob job_;
  mvnav::tools::ProgressLine progress_;
};

/// Many recordings (mvnav::av::run_odometry_batch): one progress line, the summary.
int run_batch(const Options& opt) {
  if (opt.output_dir.empty()) throw ConfigError("several inputs need --output-dir DIR (one trajectory file each)");
  if (opt.output != "-" || !opt.dump_mvs.empty() || opt.pictures.any())
    throw ConfigError("with several inputs -o, --dump-mvs and the picture flags do not apply: each input's "
                      "trajectory goes to --output-dir");
  if (opt.calibrate_distance_cm || opt.calibrate_angle_deg)
    throw ConfigError("--calibrate-* calibrates from one run of known length: give one input, without --output-dir");
  mvnav::av::OdometryJobParams job = job_params(opt);
  job.check_input = [&opt](const mvnav::av::FieldInput& in) { (void)checked_input(opt, in); };
  const auto entries = mvnav::av::run_odometry_batch(
      opt.inputs, {.output_dir = opt.output_dir, .jobs = opt.jobs}, opt.camera.for_size(), job,
      [](std::size_t done, std::size_t total) { fmt::print(stderr, "\rmvnav-odom: {} of {} recordings done", done, total); });
  fmt::print(stderr, "\n{}", mvnav::io::batch_summary_markdown(entries));
  const auto failed = std::count_if(entries.begin(), entries.end(), [](const auto& e) { return !e.error.empty(); });
  if (failed > 0) fmt::print(stderr, "mvnav-odom: {} of {} recordings failed (see the error column)\n", failed, entries.size());
  return failed > 0 ? mvnav::tools::kExitInput : mvnav::tools::kExitOk;
}

void add_picture_flags(CLI::App& app, PictureFlags& f) {
  const std::string g = "Pictures";
  app.add_option("--overlay", f.overlay,
                 "write the input video with the analysis drawn on it (macroblock grid, vectors coloured by vote, "
                 "virtual square, vanishing point, motion and distance) to this file (.mp4/.mkv/.avi); video input only")
      ->group(g);
  mvnav::tools::add_snapshot_flags(app, f, g);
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

void add_camera_input_flags(CLI::App& app, Options& opt) {
  const std::string g = "Live input";
  app.add_flag("--live", opt.live,
               "read INPUT through the live path, as mvnav-cliff does: a camera, FIFO, pipe or URL (a file: every "
               "frame; --realtime paces it). A path under /dev/ (/dev/videoN) always is. The run ends at --frames, "
               "--duration-s or Ctrl-C (exit 0, output complete); an input lost mid-run is exit 3, the rows so far "
               "ending '# incomplete: ...'")
      ->group(g);
  app.add_option("--frames", opt.frames, "stop after this many frames (0 = all)")
      ->check(CLI::NonNegativeNumber)->capture_default_str()->group(g);
  app.add_option("--duration-s", opt.duration_s, "stop at this much stream time, s (0 = the input's end or Ctrl-C)")
      ->check(CLI::NonNegativeNumber)->capture_default_str()->group(g);
  mvnav::tools::add_live_flags(app, opt.live_flags);
}

}  // namespace

int main(int argc, char** argv) {
  constexpr const char* kHelp = R"(mvnav-odom: visual odometry from the motion vectors of a recorded video or a camera.
INPUT is a video (any file or URL FFmpeg opens whose codec exports motion vectors: h264,
mpeg4, mpeg1/2video, h263), a motion-vector log written by --dump-mvs, or a camera (see
--live). Per-frame CSV (or TUM, KITTI) on stdout or -o; a summary on stderr. Several INPUTs
with --output-dir: a batch (one trajectory each, summary.csv and summary.md).)";
  mvnav::tools::ToolApp tool({"mvnav-odom", kHelp, "setup file (TOML: key = value per flag, e.g. height-cm = 31)"});
  CLI::App& app = tool.app();
  Options opt;
  app.add_option("INPUT", opt.inputs,
                 "video file, URL, motion-vector log (.csv) or camera (/dev/videoN); several: a batch (needs --output-dir)")
      ->required();
  app.add_option("--output-dir", opt.output_dir,
                 "batch: write each input's trajectory here (NAME.csv/.tum/.kitti.txt) and summary.csv, summary.md "
                 "(file, frames, distance, angle, end pose; APE/RPE where NAME_truth.csv sits next to the input)");
  app.add_option("--jobs", opt.jobs, "batch: recordings analysed at once (0 = one per core)")
      ->check(CLI::Range(0, 256))
      ->capture_default_str();
  app.add_option("-o,--output", opt.output, "per-frame trajectory file ('-' = stdout)")->capture_default_str();
  app.add_option("--format", opt.format,
                 "csv: frame,time_s,type,motion,valid_blocks,step_cm,step_deg,distance_cm,angle_deg,x_cm,y_cm,yaw_deg;"
                 " tum: 'time_s x_m y_m z_m qx qy qz qw'; kitti: the 3x4 [R|t] of each pose, 12 numbers a line")
      ->check(CLI::IsMember({"csv", "tum", "kitti"}))
      ->capture_default_str();
  app.add_option("--dump-mvs", opt.dump_mvs,
                 "also write every frame's motion vectors to this CSV log ('-' = stdout); format: mv_log.hpp "
                 "(version 2, with texture centroids, for --method planar)");
  mvnav::tools::add_refine_flag(app, opt.refine_iterations,
                                ", normalised to one frame from the picture types, as for a motion-vector log)");
  app.add_option("--max-baseline", opt.max_baseline,
                 "motion under 8 px a frame on the image is measured against the picture up to this many "
                 "frames back (for about 8 px of motion), each frame keeping its own step: rounding and noise "
                 "then count once per baseline, not per frame (planar method, video input; 0 or 1 = every "
                 "frame against the previous one)")
      ->check(CLI::Range(0, 15))
      ->capture_default_str();
  mvnav::tools::add_threads_flag(app, opt.threads);
  app.add_option("--calibrate-distance-cm", opt.calibrate_distance_cm,
                 "true distance of this run, cm: print the fw/bw bias that would have made it exact");
  app.add_option("--calibrate-angle-deg", opt.calibrate_angle_deg,
                 "true turn of this run, degrees (counter-clockwise +): print the turn bias that makes it exact");
  mvnav::tools::add_camera_flags(app, opt.camera);
  mvnav::tools::add_odometry_flags(app, opt.odometry);
  mvnav::tools::add_reference_interval_flags(app, opt.interval);
  add_picture_flags(app, opt.pictures);
  add_camera_input_flags(app, opt);
  return tool.run(argc, argv, [&] {
    if (opt.inputs.size() > 1 || !opt.output_dir.empty()) return run_batch(opt);
    opt.input = opt.inputs.front();
    if (opt.output == "-" && opt.dump_mvs == "-")
      throw mvnav::ConfigError("--dump-mvs - and the trajectory both on stdout: give one of them a file");
    return OdomRun(opt).run();
  });
}
