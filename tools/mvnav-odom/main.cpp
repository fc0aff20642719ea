// mvnav-odom: visual odometry of a recorded video or motion-vector log. Flags, wiring and
// printing: the run is mvnav::av::OdometrySession, its pictures mvnav::viz::OdometryPictures.
#include "camera_options.hpp"
#include "cli_common.hpp"
#include "field_input.hpp"
#include "odometry_options.hpp"
#include "setup_file.hpp"
#include "snapshot_options.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/odometry_session.hpp"
#include "mvnav/av/picture_files.hpp"
#include "mvnav/error.hpp"
#include "mvnav/io/batch.hpp"
#include "mvnav/io/trajectory_writer.hpp"
#include "mvnav/io/truth_csv.hpp"
#include "mvnav/long_baseline.hpp"
#include "mvnav/mv_log.hpp"
#include "mvnav/viz/odometry_pictures.hpp"
#include "mvnav/version.hpp"

#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <thread>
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
  mvnav::tools::CameraFlags camera;
  mvnav::tools::OdometryFlags odometry;
  mvnav::tools::ReferenceIntervalFlags interval;
  PictureFlags pictures;
};

mvnav::io::TrajectoryFormat trajectory_format(const std::string& name) {
  if (name == "tum") return mvnav::io::TrajectoryFormat::kTum;
  if (name == "kitti") return mvnav::io::TrajectoryFormat::kKitti;
  return mvnav::io::TrajectoryFormat::kCsv;
}

/// The --calibrate-* biases of a thesis run.
void print_calibration(const Options& opt, const mvnav::VOdometryParams& p, double distance_m, double turn_rad) {
  if (opt.calibrate_distance_cm) {
    const double measured_cm = distance_m * 100.0, truth = *opt.calibrate_distance_cm;
    const bool fw = truth > 0;
    const auto bias = mvnav::corrected_bias(measured_cm, truth, fw ? p.fw_bias : p.bw_bias);
    if (!bias)
      throw ConfigError(fmt::format("--calibrate-distance-cm {}: the run measured {:.3f} cm, cannot calibrate a bias "
                                    "from it (needs the same sign and a non-zero distance)",
                                    truth, measured_cm));
    fmt::print(stderr, "calibration: measured {:.2f} cm, true {:.2f} cm -> {} = {:.4f} (setup file: {} = {:.4f})\n",
               measured_cm, truth, fw ? "--fw-bias" : "--bw-bias", *bias, fw ? "fw-bias" : "bw-bias", *bias);
  }
  if (opt.calibrate_angle_deg) {
    const double measured_deg = mvnav::rad_to_deg(turn_rad), truth = *opt.calibrate_angle_deg;
    const auto bias = mvnav::corrected_bias(measured_deg, truth, p.turn_bias);
    if (!bias)
      throw ConfigError(fmt::format("--calibrate-angle-deg {}: the run measured {:.3f} deg, cannot calibrate a bias "
                                    "from it (needs the same sign and a non-zero angle)",
                                    truth, measured_deg));
    fmt::print(stderr, "calibration: measured {:.2f} deg, true {:.2f} deg -> --turn-bias = {:.4f} (setup file: "
               "turn-bias = {:.4f})\n",
               measured_deg, truth, *bias, *bias);
  }
}

/// Flag errors before any input is opened or output written.
void validate_flags(const Options& opt) {
  opt.camera.validate();
  (void)opt.interval.fixed_interval();
  if (opt.interval.automatic()) mvnav::ReferenceIntervalParams{.max_interval = opt.interval.max_interval}.validate();
}

/// Whether the input is a video; refuses a log for the re-encoder path, and a lens file for
/// another frame size, before any output.
bool checked_input(const Options& opt, const mvnav::tools::FieldInput& input) {
  if (opt.interval.reencodes() && !input.is_video())
    throw ConfigError(fmt::format("{} needs a video input: '{}' is a motion-vector log (it has no pictures to "
                                  "re-encode)",
                                  opt.interval.reference_interval != "1"
                                      ? "--reference-interval " + opt.interval.reference_interval
                                      : std::string("--me-range-px"),
                                  opt.input));
  if (input.width_px() > 0 && input.height_px() > 0) (void)opt.camera.to_setup(input.width_px(), input.height_px());
  return input.is_video();
}

mvnav::av::OdometrySessionParams session_params(const Options& opt, const mvnav::VOdometryParams& thesis) {
  mvnav::av::OdometrySessionParams p;
  mvnav::OdometryPipelineParams& pp = p.run.pipeline;
  pp.method = opt.odometry.method == "planar" ? mvnav::OdometryMethod::kPlanar : mvnav::OdometryMethod::kThesis;
  pp.thesis = thesis;
  // The planar fit uses more of the image by default (0.4); an explicit --eval-top-fraction wins.
  if (thesis.eval_top_fraction != mvnav::VOdometryParams{}.eval_top_fraction)
    pp.planar.eval_top_fraction = thesis.eval_top_fraction;
  pp.planar.drop_leaving_blocks = thesis.drop_leaving_blocks;
  pp.refine.iterations = opt.refine_iterations;
  pp.max_baseline_frames = opt.max_baseline;
  pp.thesis_debug = p.run.planar_uses = opt.pictures.wants_frames();
  p.run.search_range_px = opt.interval.search_range_px;
  if (!opt.interval.reencodes()) return p;
  mvnav::av::IntervalEncoderOptions& e = p.reencode.emplace();
  e.automatic = opt.interval.automatic();
  e.fixed_interval = opt.interval.fixed_interval();
  e.controller = mvnav::ReferenceIntervalParams{.max_interval = opt.interval.max_interval};
  e.me_range_px = opt.interval.me_range_px;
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
    if (!flags_.truth.empty())
      for (const mvnav::io::TruthRow& r : mvnav::io::read_truth_csv(flags_.truth)) truth_.push_back(r.pose);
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
    if (!pictures_.missing_snapshots().empty())
      throw mvnav::FormatError(fmt::format("--snapshot {}: '{}' has no such frame (its frames are 0..{})",
                                           *pictures_.missing_snapshots().begin(), input_path_,
                                           pictures_.last_frame_index()));
    files_.finish();
    const auto name = std::filesystem::path(input_path_).filename().string();
    if (const auto svg = pictures_.map_svg(fmt::format("mvnav-odom: {}", name), truth_)) {
      mvnav::tools::OutputFile out(flags_.plot);
      out.stream() << *svg;
      out.commit();
    }
  }

 private:
  PictureFlags flags_;
  std::string input_path_;
  mvnav::viz::OdometryPictures pictures_;
  mvnav::av::PictureFiles files_;
  std::vector<mvnav::Pose2> truth_;
};

/// One run: the input, the library's session and the outputs.
class OdomRun {
 public:
  explicit OdomRun(const Options& opt)
      : opt_(opt),
        thesis_(opt.odometry.to_params()),
        input_((validate_flags(opt), opt.input), opt.threads),
        pictures_(opt.pictures, opt.input, checked_input(opt, input_)),
        out_(opt.output),
        dump_(opt.dump_mvs),
        writer_(out_.stream(), trajectory_format(opt.format)),
        progress_(!opt.quiet && mvnav::tools::stderr_is_terminal()) {
    // The planar method writes a version 2 log: its fields carry texture centroids.
    if (dump_.active()) mv_writer_.emplace(dump_.stream(), opt.odometry.method == "planar");
    session_.emplace([&opt](int w, int h) { return opt.camera.to_setup(w, h); }, session_params(opt, thesis_),
                     mvnav::av::StreamInfo{opt.input, input_.width_px(), input_.height_px(), input_.frame_rate_hz(),
                                           input_.codec_name()});
  }

  int run() {
    const auto t0 = std::chrono::steady_clock::now();
    const auto sink = [this](const mvnav::OdometryRunFrame& f, const mvnav::GrayImage& picture) {
      if (mv_writer_) mv_writer_->write(*f.raw);
      writer_.write(f.row);
      if (rows_) rows_->push_back(f.row);
      pictures_.add(f, picture, session_->run(), input_.frame_rate_hz());
    };
    mvnav::MotionField raw;
    mvnav::GrayImage luma;
    while (input_.next(raw, input_.is_video() ? &luma : nullptr)) {
      session_->push(raw, input_.is_video() ? &luma : nullptr, sink);
      const auto p = input_.progress();
      progress_.update(p.frames_done, p.frames_total ? *p.frames_total : -1);
    }
    session_->finish(sink);
    progress_.finish();
    pictures_.finish();
    out_.commit();
    dump_.commit();
    if (!opt_.quiet) print_summary(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    const mvnav::OdometryRun& r = session_->run();
    if (r.planar() && (opt_.calibrate_distance_cm || opt_.calibrate_angle_deg))
      throw ConfigError("--calibrate-* applies to --method thesis (the planar method takes no biases)");
    if (!r.planar()) print_calibration(opt_, thesis_, r.distance_m(), r.turn_rad());
    return mvnav::tools::kExitOk;
  }

  /// Batch: keep every row (to score against a truth file).
  void keep_rows(std::vector<mvnav::OdometryRow>* rows) { rows_ = rows; }
  [[nodiscard]] const mvnav::OdometryRun& result() const { return session_->run(); }

 private:
  void print_summary(double secs) const {
    const mvnav::OdometryRun& r = session_->run();
    fmt::print(stderr,
               "{}: {} frames ({} {}x{}), distance {:.2f} cm, angle {:.2f} deg, end pose x {:.2f} cm y {:.2f} cm "
               "yaw {:.2f} deg, {:.0f} frames/s{}\n",
               opt_.input, r.frames(), input_.description(), input_.width_px(), input_.height_px(),
               r.distance_m() * 100, mvnav::rad_to_deg(r.turn_rad()), r.pose().x_m * 100, r.pose().y_m * 100,
               mvnav::rad_to_deg(r.pose().yaw_rad), secs > 0 ? static_cast<double>(r.frames()) / secs : 0.0,
               session_->reencode_summary(input_.progress().frames_done));
    // Which path the steps took: refined on the pictures, or the decoded vectors as they are.
    if (r.pipeline() != nullptr && r.pipeline()->refined_fields() > 0)
      fmt::print(stderr, "mvnav-odom: {}\n", mvnav::refine_summary(*r.pipeline()));
    if (const std::string w = r.search_limit().warning(opt_.input); !w.empty()) fmt::print(stderr, "mvnav-odom: {}\n", w);
  }

  const Options& opt_;
  mvnav::VOdometryParams thesis_;
  mvnav::tools::FieldInput input_;
  Pictures pictures_;
  mvnav::tools::OutputFile out_;
  mvnav::tools::OutputFile dump_;
  mvnav::io::TrajectoryWriter writer_;
  mvnav::tools::ProgressLine progress_;
  std::optional<mvnav::MvLogWriter> mv_writer_;
  std::optional<mvnav::av::OdometrySession> session_;
  std::vector<mvnav::OdometryRow>* rows_ = nullptr;
};

/// Many recordings: each through its own OdomRun on a worker, its trajectory in --output-dir,
/// a truth file next to it scored; one progress line; the summary as CSV and Markdown.
int run_batch(const Options& opt) {
  if (opt.output_dir.empty()) throw ConfigError("several inputs need --output-dir DIR (one trajectory file each)");
  if (opt.output != "-" || !opt.dump_mvs.empty() || opt.pictures.any())
    throw ConfigError("with several inputs -o, --dump-mvs and the picture flags do not apply: each input's "
                      "trajectory goes to --output-dir");
  if (opt.calibrate_distance_cm || opt.calibrate_angle_deg)
    throw ConfigError("--calibrate-* calibrates from one run of known length: give one input, without --output-dir");
  validate_flags(opt);
  std::error_code ec;
  std::filesystem::create_directories(opt.output_dir, ec);
  if (ec) throw mvnav::OutputError(fmt::format("--output-dir '{}': cannot create it: {}", opt.output_dir, ec.message()));
  const char* ext = opt.format == "csv" ? ".csv" : opt.format == "tum" ? ".tum" : ".kitti.txt";
  std::vector<mvnav::io::BatchEntry> entries(opt.inputs.size());
  std::atomic<int> done{0};
  const int jobs = opt.jobs > 0 ? opt.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  mvnav::io::run_jobs(jobs, opt.inputs.size(), [&](std::size_t i) {
    mvnav::io::BatchEntry& e = entries[i];
    e.file = opt.inputs[i];
    try {
      Options one = opt;
      one.input = opt.inputs[i];
      one.quiet = true;
      one.output = (std::filesystem::path(opt.output_dir) / (std::filesystem::path(one.input).stem().string() + ext)).string();
      std::vector<mvnav::OdometryRow> rows;
      OdomRun run(one);
      run.keep_rows(&rows);
      (void)run.run();
      const mvnav::OdometryRun& r = run.result();
      e.frames = r.frames();
      e.distance_m = r.distance_m();
      e.turn_rad = r.turn_rad();
      e.end_pose = r.pose();
      if (const auto truth = mvnav::io::truth_file_next_to(one.input))
        e.score = mvnav::io::score_against_truth(rows, mvnav::io::read_truth_csv(truth->string()), truth->string());
    } catch (const std::exception& ex) {
      e.error = ex.what();
    }
  }, [&](std::size_t) {
    fmt::print(stderr, "\rmvnav-odom: {} of {} recordings done", ++done, opt.inputs.size());
  });
  fmt::print(stderr, "\n");
  for (const auto& [name, text] : {std::pair{"summary.csv", mvnav::io::batch_summary_csv(entries)},
                                   std::pair{"summary.md", mvnav::io::batch_summary_markdown(entries)}}) {
    mvnav::tools::OutputFile out((std::filesystem::path(opt.output_dir) / name).string());
    out.stream() << text;
    out.commit();
  }
  fmt::print(stderr, "{}", mvnav::io::batch_summary_markdown(entries));
  int failed = 0;
  for (const auto& e : entries) failed += e.error.empty() ? 0 : 1;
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

}  // namespace

int main(int argc, char** argv) {
  constexpr const char* kHelp = R"(mvnav-odom: visual odometry from the motion vectors of a recorded video.
INPUT is a video (any file or URL FFmpeg opens whose codec exports motion vectors:
h264, mpeg4, mpeg1/2video, h263) or a motion-vector log written by --dump-mvs.
Per-frame CSV (or TUM, KITTI) on stdout or -o; a summary on stderr. Several INPUTs with
--output-dir: a batch (one trajectory each, summary.csv and summary.md).)";
  mvnav::tools::ToolApp tool({"mvnav-odom", kHelp, "setup file (TOML: key = value per flag, e.g. height-cm = 31)"});
  CLI::App& app = tool.app();
  Options opt;
  app.add_option("INPUT", opt.inputs,
                 "video file, URL or motion-vector log (.csv); several: a batch (needs --output-dir)")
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
  return tool.run(argc, argv, [&] {
    if (opt.inputs.size() > 1 || !opt.output_dir.empty()) return run_batch(opt);
    opt.input = opt.inputs.front();
    if (opt.output == "-" && opt.dump_mvs == "-")
      throw mvnav::ConfigError("--dump-mvs - and the trajectory both on stdout: give one of them a file");
    return OdomRun(opt).run();
  });
}
