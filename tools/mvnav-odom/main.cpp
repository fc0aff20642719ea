// mvnav-odom: visual odometry of a recorded video or motion-vector log.
#include "camera_options.hpp"
#include "cli_common.hpp"
#include "field_input.hpp"
#include "odometry_options.hpp"
#include "pictures.hpp"
#include "reencode.hpp"
#include "setup_file.hpp"
#include "trajectory_writer.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/interval_encoder.hpp"
#include "mvnav/error.hpp"
#include "mvnav/mv_log.hpp"
#include "mvnav/long_baseline.hpp"
#include "mvnav/pipeline.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/reference_interval.hpp"
#include "mvnav/texture_centroid.hpp"
#include "mvnav/vector_refine.hpp"
#include "mvnav/version.hpp"
#include "mvnav/vodometry.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <utility>

namespace {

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
    const double measured_cm = distance_m * 100.0;
    const double truth = *opt.calibrate_distance_cm;
    if (std::abs(measured_cm) < 1e-9 || truth * measured_cm <= 0)
      throw mvnav::ConfigError(fmt::format("--calibrate-distance-cm {}: the run measured {:.3f} cm, cannot calibrate "
                                           "a bias from it (needs the same sign and a non-zero distance)",
                                           truth, measured_cm));
    const bool fw = truth > 0;
    const double bias = mvnav::calibrate_bias(measured_cm, truth) * (fw ? p.fw_bias : p.bw_bias);
    fmt::print(stderr, "calibration: measured {:.2f} cm, true {:.2f} cm -> {} = {:.4f} (setup file: {} = {:.4f})\n",
               measured_cm, truth, fw ? "--fw-bias" : "--bw-bias", bias, fw ? "fw-bias" : "bw-bias", bias);
  }
  if (opt.calibrate_angle_deg) {
    const double measured_deg = mvnav::rad_to_deg(turn_rad);
    const double truth = *opt.calibrate_angle_deg;
    if (std::abs(measured_deg) < 1e-9 || truth * measured_deg <= 0)
      throw mvnav::ConfigError(fmt::format("--calibrate-angle-deg {}: the run measured {:.3f} deg, cannot calibrate "
                                           "a bias from it (needs the same sign and a non-zero angle)",
                                           truth, measured_deg));
    const double bias = mvnav::calibrate_bias(measured_deg, truth) * p.turn_bias;
    fmt::print(stderr, "calibration: measured {:.2f} deg, true {:.2f} deg -> --turn-bias = {:.4f} (setup file: "
               "turn-bias = {:.4f})\n",
               measured_deg, truth, bias, bias);
  }
}

/// How the refined vectors were used, for the summary.
std::string refine_summary(const mvnav::RefineStats& rs, std::int64_t long_steps) {
  std::string dist;
  for (int d = 1; d <= mvnav::RefineStats::kMaxDistance; ++d)
    if (const int n = rs.by_distance[static_cast<std::size_t>(d)]; n > 0 && rs.used > 0)
      dist += fmt::format("{}{} {:.1f} %", dist.empty() ? "" : ", ", d, 100.0 * n / rs.used);
  return fmt::format(
      "vectors: {} decoded, {} used ({} measured on the pictures, {:.1f} %, {} of them from the previous frame's "
      "motion, {} found by search), {} future not used{}{}{}; reference distance in frames: {}",
      rs.vectors_in, rs.used, rs.refined, rs.used > 0 ? 100.0 * rs.refined / rs.used : 0.0, rs.predicted, rs.rescued,
      rs.future_dropped,
      rs.searched > 0 || rs.unmeasured_dropped > 0
          ? fmt::format(", {} frames measured again from a whole-picture search, {} unmatched vectors left out",
                        rs.searched, rs.unmeasured_dropped)
          : "",
      long_steps > 0 ? fmt::format(", {} slow steps measured over several frames", long_steps) : "",
      rs.no_reference > 0 ? fmt::format(", {} without their reference picture", rs.no_reference) : "",
      dist.empty() ? "none" : dist);
}

/// Flag errors before any input is opened or output written.
void validate_flags(const Options& opt) {
  opt.camera.validate();
  (void)opt.interval.fixed_interval();
  if (opt.interval.automatic()) mvnav::ReferenceIntervalParams{.max_interval = opt.interval.max_interval}.validate();
}

/// One run: the input, the analysis (the library's OdometryPipeline, or the re-encoder path
/// of --reference-interval / --me-range-px) and the outputs.
class OdomRun {
 public:
  explicit OdomRun(const Options& opt);
  int run();

 private:
  /// Whether the input is a video; refuses a log for the re-encoder path (before any output).
  [[nodiscard]] bool checked_input() const;
  void make_planar_params();
  void make_reencoder();
  /// The camera from the first frame's size; later frames must keep it.
  void check_size(const mvnav::MotionField& field);
  void run_pipeline();
  void run_reencoded();
  /// The re-encoder path's planar fit of a step before it is used (a failed long step is
  /// re-measured frame by frame instead).
  const mvnav::PlanarStep& probe(const mvnav::MotionField& field);
  /// The re-encoder path's step of one field (one frame of motion per vector).
  mvnav::PlanarStep analyse_encoded(const mvnav::MotionField& field, const mvnav::GrayImage& picture);
  /// Rows, pictures, the vector log and the search-limit check of one frame; returns the
  /// planar fit of the step for the reference-interval controller (NaN model motion: unknown).
  mvnav::PlanarStep emit(const mvnav::PipelineFrame& f, const mvnav::MotionField& field,
                         const mvnav::MotionField& raw, const mvnav::GrayImage& picture);
  void print_summary(double secs) const;

  const Options& opt_;
  mvnav::VOdometryParams params_;
  bool planar_;
  bool reencode_;
  mvnav::tools::FieldInput input_;
  mvnav::tools::Pictures pictures_;
  mvnav::GrayImage luma_;
  mvnav::tools::OutputFile out_;
  mvnav::tools::OutputFile dump_;
  std::optional<mvnav::MvLogWriter> mv_writer_;
  mvnav::tools::TrajectoryWriter writer_;
  mvnav::PlanarParams planar_params_;
  double file_range_px_ = 0.0;
  std::optional<mvnav::tools::SearchLimitMonitor> limit_monitor_;
  // The camera as mounted, and the ideal camera its vectors are analysed in (rectify.hpp).
  std::optional<mvnav::CameraSetup> setup_;
  std::optional<mvnav::FieldRectifier> rectifier_;
  std::optional<mvnav::LookupTable> ideal_lut_;
  std::optional<mvnav::OdometryPipeline> pipeline_;
  // The re-encoder path.
  std::optional<mvnav::av::IntervalEncoder> reencoder_;
  std::optional<mvnav::PlanarOdometry> po_;
  std::optional<mvnav::VOdometry> vo_;
  std::optional<mvnav::PlanarEstimator> step_meter_;  // --method thesis: the planar fit sizing the step
  std::optional<mvnav::PlanarStep> pending_step_;     // measured by probe(), not yet applied
  std::optional<mvnav::PlanarStep> pending_meter_;
  mvnav::StepDebug debug_;
  std::optional<mvnav::PlanarEstimator> uses_meter_;  // per-vector inliers for the pictures
  std::vector<mvnav::PlanarVectorUse> planar_uses_;
  mvnav::tools::ProgressLine progress_;
  std::int64_t frames_ = 0;
  mvnav::Pose2 pose_{};
  double distance_m_ = 0.0;
  double turn_rad_ = 0.0;
};

OdomRun::OdomRun(const Options& opt)
    : opt_(opt),
      params_(opt.odometry.to_params()),
      planar_(opt.odometry.method == "planar"),
      reencode_(opt.interval.reencodes()),
      input_((validate_flags(opt), opt.input), opt.threads),
      pictures_(opt.pictures, opt.input, checked_input()),
      out_(opt.output),
      dump_(opt.dump_mvs),
      writer_(out_.stream(), opt.format == "tum" ? mvnav::tools::TrajectoryFormat::kTum
                                                 : mvnav::tools::TrajectoryFormat::kCsv),
      progress_(mvnav::tools::stderr_is_terminal()) {
  // The planar method writes a version 2 log: its fields carry texture centroids.
  if (dump_.active()) mv_writer_.emplace(dump_.stream(), planar_);
  make_planar_params();
  if (reencode_) make_reencoder();
}

bool OdomRun::checked_input() const {
  if (reencode_ && !input_.is_video())
    throw mvnav::ConfigError(fmt::format("{} needs a video input: '{}' is a motion-vector log (it has no pictures "
                                         "to re-encode)",
                                         opt_.interval.reference_interval != "1"
                                             ? "--reference-interval " + opt_.interval.reference_interval
                                             : std::string("--me-range-px"),
                                         opt_.input));
  // A lens file for another frame size is refused before any output is started.
  if (input_.width_px() > 0 && input_.height_px() > 0) (void)opt_.camera.to_setup(input_.width_px(), input_.height_px());
  return input_.is_video();
}

void OdomRun::make_planar_params() {
  // The planar fit uses more of the image by default (0.4); an explicit --eval-top-fraction wins.
  if (params_.eval_top_fraction != mvnav::VOdometryParams{}.eval_top_fraction)
    planar_params_.eval_top_fraction = params_.eval_top_fraction;
  planar_params_.drop_leaving_blocks = params_.drop_leaving_blocks;
  // The search range of the vectors analysed: the input's (flag, else by codec) for a file;
  // the re-encoder's when it is fixed; unknown (no at-limit check) when auto may raise it.
  if (!reencode_)
    file_range_px_ = opt_.interval.search_range_px > 0 ? opt_.interval.search_range_px
                                                       : mvnav::tools::known_search_range_px(input_.codec_name());
  else if (!opt_.interval.automatic())
    file_range_px_ = opt_.interval.me_range_px;
  planar_params_.search_range_px = file_range_px_;
  planar_params_.validate();
  limit_monitor_.emplace(file_range_px_);
}

void OdomRun::make_reencoder() {
  mvnav::ReferenceIntervalParams interval_params{.max_interval = opt_.interval.max_interval};
  mvnav::av::IntervalEncoderOptions ro;
  ro.automatic = opt_.interval.automatic();
  ro.fixed_interval = opt_.interval.fixed_interval();
  ro.controller = interval_params;
  ro.me_range_px = opt_.interval.me_range_px;
  ro.eval_top_fraction = planar_ ? planar_params_.eval_top_fraction : params_.eval_top_fraction;
  ro.width_px = input_.width_px() & ~1;
  ro.height_px = input_.height_px() & ~1;
  ro.frame_rate_hz = input_.frame_rate_hz();
  reencoder_.emplace(ro);
}

void OdomRun::check_size(const mvnav::MotionField& field) {
  if (setup_) {
    if (field.width_px() != setup_->width_px || field.height_px() != setup_->height_px)
      throw mvnav::FormatError(fmt::format("'{}': frame {} is {}x{}, earlier frames were {}x{}", opt_.input,
                                           field.frame_index(), field.width_px(), field.height_px(), setup_->width_px,
                                           setup_->height_px));
    return;
  }
  setup_ = opt_.camera.to_setup(field.width_px(), field.height_px());
  rectifier_.emplace(*setup_);
  ideal_lut_.emplace(rectifier_->ideal_setup());
  if (!reencode_) {
    mvnav::OdometryPipelineParams pp;
    pp.method = planar_ ? mvnav::OdometryMethod::kPlanar : mvnav::OdometryMethod::kThesis;
    pp.planar = planar_params_;
    pp.thesis = params_;
    pp.refine.iterations = opt_.refine_iterations;
    pp.max_baseline_frames = opt_.max_baseline;
    pp.thesis_debug = pictures_.wants_frames();
    pipeline_.emplace(*setup_, pp);
    return;
  }
  planar_params_.exact_positions = !rectifier_->is_identity();
  if (planar_)
    po_.emplace(*setup_, planar_params_);
  else
    vo_.emplace(*setup_, params_);
}

mvnav::PlanarStep OdomRun::emit(const mvnav::PipelineFrame& f, const mvnav::MotionField& field,
                                const mvnav::MotionField& raw, const mvnav::GrayImage& picture) {
  ++frames_;
  pose_ = f.pose, distance_m_ = f.distance_m, turn_rad_ = f.turn_rad;
  if (mv_writer_) mv_writer_->write(raw);
  const bool intra = field.type() == mvnav::PictureType::kI;
  const double fps = input_.frame_rate_hz();
  mvnav::PlanarStep fit;  // model_motion_px NaN: unknown
  if (planar_) {
    const mvnav::PlanarStep& st = f.planar;
    writer_.write(raw, {mvnav::to_string(st.dominant), st.inliers, st.forward_m, st.yaw_rad, f.distance_m,
                        f.turn_rad, f.pose});
    if (opt_.pictures.any()) {
      // The fit's per-vector inliers for the overlay: the same estimate again (deterministic),
      // only when a picture is drawn; a rectified field's vectors are not the picture's.
      planar_uses_.clear();
      if (pictures_.wants_frames() && rectifier_->is_identity()) {
        if (!uses_meter_) uses_meter_.emplace(planar_params_);
        (void)uses_meter_->estimate(field, *ideal_lut_, planar_uses_);
      }
      pictures_.add({&field, &picture, nullptr,
                     mvnav::tools::overlay_text(field, mvnav::StepStatus::kOk, st.dominant, st.inliers, st.forward_m,
                                                st.yaw_rad, f.distance_m, f.turn_rad, f.pose),
                     &planar_uses_, st.dominant},
                    ideal_lut_->setup(), planar_params_.eval_top_fraction, fps);
    }
    // A P field without vectors: every block intra-coded (FFmpeg exports skipped blocks as
    // zero vectors), typically a motion too large to match: unknown, never "still".
    double raw_median = std::numeric_limits<double>::quiet_NaN();
    if (st.status != mvnav::PlanarStatus::kIntraFrame && st.used > 0) raw_median = st.median_motion_px;
    // The interval follows the fitted step's image motion (~0 for a still robot even where
    // noise makes random quarter-pel vectors); the search-range check the raw vectors.
    fit = st;
    if (!intra && st.status != mvnav::PlanarStatus::kIntraFrame)
      limit_monitor_->add(raw_median, st.status == mvnav::PlanarStatus::kAtSearchLimit ||
                                          mvnav::search_limit_share(raw, file_range_px_,
                                                                    planar_params_.eval_top_fraction) >
                                              planar_params_.at_limit_share);
  } else {
    const mvnav::OdometryStep& step = f.step;
    writer_.write(raw, {mvnav::to_string(step.motion), step.valid_blocks, step.forward_m, step.yaw_rad, f.distance_m,
                        f.turn_rad, f.pose});
    if (opt_.pictures.any())
      pictures_.add({&field, &picture, f.debug != nullptr ? &f.debug->classification : &debug_.classification,
                     mvnav::tools::overlay_text(field, step.status, step.motion, step.valid_blocks, step.forward_m,
                                                step.yaw_rad, f.distance_m, f.turn_rad, f.pose)},
                    ideal_lut_->setup(), params_.eval_top_fraction, fps);
    if (!intra) {
      const double raw_median = mvnav::median_motion_px(raw);  // NaN without vectors: all intra, unknown
      limit_monitor_->add(raw_median, mvnav::search_limit_share(raw, file_range_px_, params_.eval_top_fraction) >
                                          planar_params_.at_limit_share);
      // The interval follows the planar fit's image motion of the step, whatever the method:
      // the raw median of a slow robot's vectors is 0 (most round to zero) and would hold
      // the interval as if the robot were still.
      if (reencode_) {
        if (!step_meter_) step_meter_.emplace(planar_params_);
        fit = pending_meter_ ? *pending_meter_ : step_meter_->estimate(rectifier_->apply(field), *ideal_lut_);
      }
    }
  }
  pending_meter_.reset();
  return fit;
}

void OdomRun::run_pipeline() {
  mvnav::MotionField raw;
  while (input_.next(raw, input_.is_video() ? &luma_ : nullptr)) {
    check_size(raw);
    const mvnav::PipelineFrame& f = pipeline_->push(raw, input_.is_video() ? &luma_ : nullptr);
    (void)emit(f, *f.field, raw, luma_);
    const auto p = input_.progress();
    progress_.update(p.frames_done, p.frames_total ? *p.frames_total : -1);
  }
}

const mvnav::PlanarStep& OdomRun::probe(const mvnav::MotionField& field) {
  check_size(field);
  if (planar_) return *(pending_step_ = po_->measure(field));
  if (!step_meter_) step_meter_.emplace(planar_params_);
  return *(pending_meter_ = step_meter_->estimate(rectifier_->apply(field), *ideal_lut_));
}

mvnav::PlanarStep OdomRun::analyse_encoded(const mvnav::MotionField& field, const mvnav::GrayImage& picture) {
  check_size(field);
  mvnav::PipelineFrame f;
  f.field = &field;
  if (planar_) {
    f.planar = po_->apply(pending_step_ ? *pending_step_ : po_->measure(field));
    pending_step_.reset();
    f.pose = po_->pose(), f.distance_m = po_->distance_m(), f.turn_rad = po_->turn_rad();
  } else {
    f.step = vo_->update(field, pictures_.wants_frames() ? &debug_ : nullptr);
    f.pose = vo_->pose(), f.distance_m = vo_->distance_m(), f.turn_rad = vo_->turn_rad();
  }
  return emit(f, field, field, picture);
}

void OdomRun::run_reencoded() {
  // One camera frame of look-ahead, so that the last one is always encoded (no motion at
  // the end is lost to a long interval).
  mvnav::MotionField field;
  mvnav::MotionField next_field;
  mvnav::MotionField encoded;
  mvnav::GrayImage next_luma;
  bool have = input_.next(field, &luma_);
  for (std::int64_t index = 0; have; ++index) {
    const double time_s = field.time_s();
    have = input_.next(next_field, &next_luma);
    if (luma_.width_px != (input_.width_px() & ~1) || luma_.height_px != (input_.height_px() & ~1)) {
      // Odd sizes: crop to the even size the encoder takes.
      mvnav::GrayImage cropped(input_.width_px() & ~1, input_.height_px() & ~1);
      for (int y = 0; y < cropped.height_px; ++y)
        for (int x = 0; x < cropped.width_px; ++x) cropped.at(x, y) = luma_.at(x, y);
      luma_ = std::move(cropped);
    }
    if (!reencoder_->due(index, !have)) {
      reencoder_->hold(index, time_s, luma_);
    } else {
      reencoder_->encode(index, time_s, luma_, encoded);
      if (reencoder_->should_remeasure(probe(encoded), encoded)) {
        // A long step that failed (mostly intra blocks, or a wrong match): its frames one by one.
        pending_step_.reset();
        pending_meter_.reset();
        const auto& steps = reencoder_->remeasure();
        mvnav::PlanarStep last;
        for (const auto& s : steps) last = analyse_encoded(s.field, s.picture);
        if (!steps.empty()) reencoder_->feedback(last, steps.back().field);
      } else {
        reencoder_->feedback(analyse_encoded(encoded, luma_), encoded);
      }
    }
    std::swap(field, next_field);
    std::swap(luma_, next_luma);
    const auto p = input_.progress();
    progress_.update(p.frames_done, p.frames_total ? *p.frames_total : -1);
  }
}

void OdomRun::print_summary(double secs) const {
  std::string interval_text;
  if (reencoder_) {
    interval_text = fmt::format(", re-encoded with mpeg4 ({} of {} camera frames), mean reference interval {:.2f} "
                                "frames ({})",
                                reencoder_->frames_encoded(), input_.progress().frames_done,
                                reencoder_->mean_interval(), opt_.interval.automatic() ? "auto" : "fixed");
    if (reencoder_->remeasured_steps() > 0)
      interval_text += fmt::format(", {} step{} re-measured frame by frame", reencoder_->remeasured_steps(),
                                   reencoder_->remeasured_steps() == 1 ? "" : "s");
    if (reencoder_->me_range_px() > 0)
      interval_text += fmt::format(", search range {} px (raised {} times)", reencoder_->me_range_px(),
                                   reencoder_->range_raises());
  }
  fmt::print(stderr,
             "{}: {} frames ({} {}x{}), distance {:.2f} cm, angle {:.2f} deg, end pose x {:.2f} cm y {:.2f} cm "
             "yaw {:.2f} deg, {:.0f} frames/s{}\n",
             opt_.input, frames_, input_.description(), input_.width_px(), input_.height_px(), distance_m_ * 100,
             mvnav::rad_to_deg(turn_rad_), pose_.x_m * 100, pose_.y_m * 100, mvnav::rad_to_deg(pose_.yaw_rad),
             secs > 0 ? static_cast<double>(frames_) / secs : 0.0, interval_text);
  // Which path the steps took: refined on the pictures, or the decoded vectors as they are.
  if (pipeline_ && pipeline_->refined_fields() > 0)
    fmt::print(stderr, "mvnav-odom: {}\n", refine_summary(pipeline_->refine_totals(), pipeline_->long_steps()));
  const std::string warning = limit_monitor_->warning(opt_.input);
  if (!warning.empty()) fmt::print(stderr, "mvnav-odom: {}\n", warning);
}

int OdomRun::run() {
  const auto t0 = std::chrono::steady_clock::now();
  if (reencode_)
    run_reencoded();
  else
    run_pipeline();
  progress_.finish();
  if (!setup_) throw mvnav::FormatError(fmt::format("'{}' holds no frames", opt_.input));
  pictures_.finish();
  out_.commit();
  dump_.commit();
  print_summary(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  if (planar_ && (opt_.calibrate_distance_cm || opt_.calibrate_angle_deg))
    throw mvnav::ConfigError("--calibrate-* applies to --method thesis (the planar method takes no biases)");
  if (!planar_) print_calibration(opt_, params_, distance_m_, turn_rad_);
  return mvnav::tools::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  constexpr const char* kHelp = R"(mvnav-odom: visual odometry from the motion vectors of a recorded video.
INPUT is a video (any file or URL FFmpeg opens whose codec exports motion vectors:
h264, mpeg4, mpeg1/2video, h263) or a motion-vector log written by --dump-mvs.
Per-frame CSV (or TUM) on stdout or -o; a summary on stderr.)";
  mvnav::tools::ToolApp tool({"mvnav-odom", kHelp, "setup file (TOML: key = value per flag, e.g. height-cm = 31)"});
  CLI::App& app = tool.app();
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
  mvnav::tools::add_picture_flags(app, opt.pictures);
  return tool.run(argc, argv, [&] {
    if (opt.output == "-" && opt.dump_mvs == "-")
      throw mvnav::ConfigError("--dump-mvs - and the trajectory both on stdout: give one of them a file");
    return OdomRun(opt).run();
  });
}
