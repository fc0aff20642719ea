// mvnav-odom: visual odometry of a recorded video or motion-vector log. Flags, wiring and
// printing: the run is mvnav/odometry_run.hpp (mvnav/av/interval_odometry.hpp re-encoding).
#include "camera_options.hpp"
#include "cli_common.hpp"
#include "field_input.hpp"
#include "odometry_options.hpp"
#include "pictures.hpp"
#include "setup_file.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/interval_odometry.hpp"
#include "mvnav/error.hpp"
#include "mvnav/io/trajectory_writer.hpp"
#include "mvnav/long_baseline.hpp"
#include "mvnav/mv_log.hpp"
#include "mvnav/odometry_run.hpp"
#include "mvnav/reference_interval.hpp"
#include "mvnav/search_limit.hpp"
#include "mvnav/vector_refine.hpp"
#include "mvnav/version.hpp"

#include <fmt/format.h>

#include <chrono>
#include <optional>
#include <string>

namespace {

using mvnav::ConfigError;

struct Options {
  std::string input;
  std::string output = "-";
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
  mvnav::tools::PictureFlags pictures;
};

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

/// The run's parameters from the flags.
mvnav::OdometryRunParams run_params(const Options& opt, const mvnav::VOdometryParams& thesis,
                                    const mvnav::tools::FieldInput& input) {
  mvnav::OdometryRunParams p;
  mvnav::OdometryPipelineParams& pp = p.pipeline;
  pp.method = opt.odometry.method == "planar" ? mvnav::OdometryMethod::kPlanar : mvnav::OdometryMethod::kThesis;
  pp.thesis = thesis;
  // The planar fit uses more of the image by default (0.4); an explicit --eval-top-fraction wins.
  if (thesis.eval_top_fraction != mvnav::VOdometryParams{}.eval_top_fraction)
    pp.planar.eval_top_fraction = thesis.eval_top_fraction;
  pp.planar.drop_leaving_blocks = thesis.drop_leaving_blocks;
  pp.refine.iterations = opt.refine_iterations;
  pp.max_baseline_frames = opt.max_baseline;
  pp.thesis_debug = p.planar_uses = opt.pictures.wants_frames();
  // The search range of the vectors analysed: the input's (flag, else by codec) for a file;
  // the re-encoder's when it is fixed; unknown (no at-limit check) when auto may raise it.
  if (!opt.interval.reencodes())
    p.search_range_px = opt.interval.search_range_px > 0 ? opt.interval.search_range_px
                                                         : mvnav::known_search_range_px(input.codec_name());
  else if (!opt.interval.automatic())
    p.search_range_px = opt.interval.me_range_px;
  pp.planar.search_range_px = p.search_range_px;
  pp.planar.validate();
  return p;
}

mvnav::av::IntervalEncoderOptions reencoder_options(const Options& opt, const mvnav::OdometryRun& run,
                                                    const mvnav::tools::FieldInput& input) {
  mvnav::av::IntervalEncoderOptions ro;
  ro.automatic = opt.interval.automatic();
  ro.fixed_interval = opt.interval.fixed_interval();
  ro.controller = mvnav::ReferenceIntervalParams{.max_interval = opt.interval.max_interval};
  ro.me_range_px = opt.interval.me_range_px;
  ro.eval_top_fraction = run.eval_top_fraction();
  ro.width_px = input.width_px() & ~1;
  ro.height_px = input.height_px() & ~1;
  ro.frame_rate_hz = input.frame_rate_hz();
  return ro;
}

/// One run: the input, the library's OdometryRun (re-encoded by IntervalOdometry for
/// --reference-interval / --me-range-px) and the outputs.
class OdomRun {
 public:
  explicit OdomRun(const Options& opt)
      : opt_(opt),
        thesis_(opt.odometry.to_params()),
        input_((validate_flags(opt), opt.input), opt.threads),
        pictures_(opt.pictures, opt.input, checked_input(opt, input_)),
        out_(opt.output),
        dump_(opt.dump_mvs),
        writer_(out_.stream(), opt.format == "tum" ? mvnav::io::TrajectoryFormat::kTum
                                                   : mvnav::io::TrajectoryFormat::kCsv),
        run_([&opt](int w, int h) { return opt.camera.to_setup(w, h); }, run_params(opt, thesis_, input_), opt.input),
        progress_(mvnav::tools::stderr_is_terminal()) {
    // The planar method writes a version 2 log: its fields carry texture centroids.
    if (dump_.active()) mv_writer_.emplace(dump_.stream(), run_.planar());
    if (opt.interval.reencodes()) reencoder_.emplace(run_, reencoder_options(opt, run_, input_));
  }

  int run() {
    const auto t0 = std::chrono::steady_clock::now();
    const auto sink = [this](const mvnav::OdometryRunFrame& f, const mvnav::GrayImage& picture) { emit(f, picture); };
    mvnav::MotionField raw;
    mvnav::GrayImage* luma = input_.is_video() ? &luma_ : nullptr;
    while (input_.next(raw, luma)) {
      if (reencoder_)
        reencoder_->push(raw.time_s(), luma_, sink);
      else
        emit(run_.push(raw, luma), luma_);
      const auto p = input_.progress();
      progress_.update(p.frames_done, p.frames_total ? *p.frames_total : -1);
    }
    if (reencoder_) reencoder_->finish(sink);
    progress_.finish();
    if (!run_.started()) throw mvnav::FormatError(fmt::format("'{}' holds no frames", opt_.input));
    pictures_.finish();
    out_.commit();
    dump_.commit();
    print_summary(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (run_.planar() && (opt_.calibrate_distance_cm || opt_.calibrate_angle_deg))
      throw ConfigError("--calibrate-* applies to --method thesis (the planar method takes no biases)");
    if (!run_.planar()) print_calibration(opt_, thesis_, run_.distance_m(), run_.turn_rad());
    return mvnav::tools::kExitOk;
  }

 private:
  /// One recorded frame's outputs: the vector log, the row, the pictures.
  void emit(const mvnav::OdometryRunFrame& f, const mvnav::GrayImage& picture) {
    if (mv_writer_) mv_writer_->write(*f.raw);
    writer_.write(f.row);
    pictures_.add(f, picture, run_.ideal_lut().setup(), run_.eval_top_fraction(), input_.frame_rate_hz());
  }

  void print_summary(double secs) const {
    const mvnav::Pose2& pose = run_.pose();
    fmt::print(stderr,
               "{}: {} frames ({} {}x{}), distance {:.2f} cm, angle {:.2f} deg, end pose x {:.2f} cm y {:.2f} cm "
               "yaw {:.2f} deg, {:.0f} frames/s{}\n",
               opt_.input, run_.frames(), input_.description(), input_.width_px(), input_.height_px(),
               run_.distance_m() * 100, mvnav::rad_to_deg(run_.turn_rad()), pose.x_m * 100, pose.y_m * 100,
               mvnav::rad_to_deg(pose.yaw_rad), secs > 0 ? static_cast<double>(run_.frames()) / secs : 0.0,
               reencoder_ ? reencoder_->summary(input_.progress().frames_done) : "");
    // Which path the steps took: refined on the pictures, or the decoded vectors as they are.
    if (const auto* p = run_.pipeline(); p != nullptr && p->refined_fields() > 0)
      fmt::print(stderr, "mvnav-odom: {}\n", mvnav::refine_summary(*p));
    const std::string warning = run_.search_limit().warning(opt_.input);
    if (!warning.empty()) fmt::print(stderr, "mvnav-odom: {}\n", warning);
  }

  const Options& opt_;
  mvnav::VOdometryParams thesis_;
  mvnav::tools::FieldInput input_;
  mvnav::tools::Pictures pictures_;
  mvnav::GrayImage luma_;
  mvnav::tools::OutputFile out_;
  mvnav::tools::OutputFile dump_;
  std::optional<mvnav::MvLogWriter> mv_writer_;
  mvnav::io::TrajectoryWriter writer_;
  mvnav::OdometryRun run_;
  std::optional<mvnav::av::IntervalOdometry> reencoder_;
  mvnav::tools::ProgressLine progress_;
};

}  // namespace

int main(int argc, char** argv) {
  mvnav::av::set_ffmpeg_log_quiet(true);
  CLI::App app{"mvnav-odom: visual odometry from the motion vectors of a recorded video.\n"
               "INPUT is a video (any file or URL FFmpeg opens whose codec exports motion vectors:\n"
               "h264, mpeg4, mpeg1/2video, h263) or a motion-vector log written by --dump-mvs.\n"
               "Per-frame CSV (or TUM) on stdout or -o; a summary on stderr.",
               "mvnav-odom"};
  app.set_version_flag("--version", MVNAV_VERSION_STRING);
  mvnav::tools::add_config_flag(app, "setup file (TOML: key = value per flag, e.g. height-cm = 31)");
  Options opt;
  app.add_option("INPUT", opt.input, "video file, URL or motion-vector log (.csv)")->required();
  app.add_option("-o,--output", opt.output, "per-frame trajectory file ('-' = stdout)")->capture_default_str();
  app.add_option("--format", opt.format,
                 "csv: frame,time_s,type,motion,valid_blocks,step_cm,step_deg,distance_cm,angle_deg,x_cm,y_cm,yaw_deg;"
                 " tum: 'time_s x_m y_m z_m qx qy qz qw'")
      ->check(CLI::IsMember({"csv", "tum"}))
      ->capture_default_str();
  app.add_option("--dump-mvs", opt.dump_mvs,
                 "also write every frame's motion vectors to this CSV log ('-' = stdout); format: mv_log.hpp "
                 "(version 2, with texture centroids, for --method planar)");
  app.add_option("--refine-iterations", opt.refine_iterations,
                 "Lucas-Kanade steps measuring each block's motion on the decoded pictures (0 = the vectors "
                 "alone, normalised to one frame from the picture types, as for a motion-vector log)")
      ->check(CLI::Range(0, 10))
      ->capture_default_str();
  app.add_option("--max-baseline", opt.max_baseline,
                 "motion under 8 px a frame on the image is measured against the picture up to this many "
                 "frames back (for about 8 px of motion), each frame keeping its own step: rounding and noise "
                 "then count once per baseline, not per frame (planar method, video input; 0 or 1 = every "
                 "frame against the previous one)")
      ->check(CLI::Range(0, 15))
      ->capture_default_str();
  app.add_option("--threads", opt.threads, "decoder slice threads (1 = single-threaded)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_option("--calibrate-distance-cm", opt.calibrate_distance_cm,
                 "true distance of this run, cm: print the fw/bw bias that would have made it exact");
  app.add_option("--calibrate-angle-deg", opt.calibrate_angle_deg,
                 "true turn of this run, degrees (counter-clockwise +): print the turn bias that makes it exact");
  mvnav::tools::add_camera_flags(app, opt.camera);
  mvnav::tools::add_odometry_flags(app, opt.odometry);
  mvnav::tools::add_reference_interval_flags(app, opt.interval);
  mvnav::tools::add_picture_flags(app, opt.pictures);
  return mvnav::tools::run_tool(app, argc, argv, [&] {
    if (opt.output == "-" && opt.dump_mvs == "-")
      throw mvnav::ConfigError("--dump-mvs - and the trajectory both on stdout: give one of them a file");
    return OdomRun(opt).run();
  });
}
