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

void print_calibration(const Options& opt, const mvnav::VOdometry& vo) {
  const auto& p = vo.estimator().params();
  if (opt.calibrate_distance_cm) {
    const double measured_cm = vo.distance_m() * 100.0;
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
    const double measured_deg = mvnav::rad_to_deg(vo.turn_rad());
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

int run(const Options& opt) {
  const mvnav::VOdometryParams params = opt.odometry.to_params();
  opt.camera.validate();  // flag errors before any output is written
  const bool reencode = opt.interval.reencodes();
  const int fixed_interval = opt.interval.fixed_interval();  // flag errors before any output
  mvnav::ReferenceIntervalParams interval_params{.max_interval = opt.interval.max_interval};
  if (opt.interval.automatic()) interval_params.validate();
  mvnav::tools::FieldInput input(opt.input, opt.threads);
  if (reencode && !input.is_video())
    throw mvnav::ConfigError(fmt::format("{} needs a video input: '{}' is a motion-vector log (it has no pictures "
                                         "to re-encode)",
                                         opt.interval.reference_interval != "1"
                                             ? "--reference-interval " + opt.interval.reference_interval
                                             : std::string("--me-range-px"),
                                         opt.input));
  mvnav::tools::Pictures pictures(opt.pictures, opt.input, input.is_video());
  mvnav::GrayImage luma;
  mvnav::StepDebug debug;
  mvnav::tools::OutputFile out(opt.output);
  mvnav::tools::OutputFile dump(opt.dump_mvs);
  std::optional<mvnav::MvLogWriter> mv_writer;
  // The planar method writes a version 2 log: its fields carry texture centroids.
  if (dump.active()) mv_writer.emplace(dump.stream(), opt.odometry.method == "planar");
  mvnav::tools::TrajectoryWriter writer(out.stream(), opt.format == "tum" ? mvnav::tools::TrajectoryFormat::kTum
                                                                          : mvnav::tools::TrajectoryFormat::kCsv);
  std::optional<mvnav::VOdometry> vo;
  // The camera as mounted, and the ideal camera its vectors are analysed in (rectify.hpp).
  std::optional<mvnav::CameraSetup> setup;
  std::optional<mvnav::FieldRectifier> rectifier;
  std::optional<mvnav::LookupTable> ideal_lut;
  const bool planar = opt.odometry.method == "planar";
  mvnav::PlanarParams planar_params;
  // The planar fit uses more of the image by default (0.4); an explicit --eval-top-fraction wins.
  if (params.eval_top_fraction != mvnav::VOdometryParams{}.eval_top_fraction)
    planar_params.eval_top_fraction = params.eval_top_fraction;
  planar_params.drop_leaving_blocks = params.drop_leaving_blocks;
  // The search range of the vectors analysed: the input's (flag, else by codec) for a file;
  // the re-encoder's when it is fixed; unknown (no at-limit check) when auto may raise it.
  double file_range_px = 0.0;
  if (!reencode)
    file_range_px = opt.interval.search_range_px > 0 ? opt.interval.search_range_px
                                                     : mvnav::tools::known_search_range_px(input.codec_name());
  else if (!opt.interval.automatic())
    file_range_px = opt.interval.me_range_px;
  planar_params.search_range_px = file_range_px;
  planar_params.validate();
  mvnav::tools::SearchLimitMonitor limit_monitor(file_range_px);
  std::optional<mvnav::PlanarOdometry> po;
  std::optional<mvnav::av::IntervalEncoder> reencoder;
  if (reencode) {
    mvnav::av::IntervalEncoderOptions ro;
    ro.automatic = opt.interval.automatic();
    ro.fixed_interval = fixed_interval;
    ro.controller = interval_params;
    ro.me_range_px = opt.interval.me_range_px;
    ro.eval_top_fraction = planar ? planar_params.eval_top_fraction : params.eval_top_fraction;
    ro.width_px = input.width_px() & ~1;
    ro.height_px = input.height_px() & ~1;
    ro.frame_rate_hz = input.frame_rate_hz();
    reencoder.emplace(ro);
  }
  mvnav::tools::ProgressLine progress(mvnav::tools::stderr_is_terminal());
  const auto t0 = std::chrono::steady_clock::now();
  std::int64_t frames = 0;
  std::int64_t long_steps = 0;  // steps measured over a longer baseline (LongBaseline)

  mvnav::RefineParams refine_params;
  refine_params.iterations = opt.refine_iterations;
  mvnav::MotionNormaliser normaliser(refine_params);
  std::optional<mvnav::PlanarEstimator> uses_meter;  // --method planar with pictures: per-vector inliers
  std::vector<mvnav::PlanarVectorUse> planar_uses;
  std::optional<mvnav::PlanarEstimator> step_meter;  // --method thesis with a re-encoder: the step size
  // A step measured by probe() and not yet applied (planar: the step; thesis: the planar fit
  // that sizes it).
  std::optional<mvnav::PlanarStep> pending_step;
  std::optional<mvnav::PlanarStep> pending_meter;
  auto check_size = [&](const mvnav::MotionField& field) {
    if (!setup) {
      setup = opt.camera.to_setup(field.width_px(), field.height_px());
      rectifier.emplace(*setup);
      ideal_lut.emplace(rectifier->ideal_setup());
      planar_params.exact_positions = !rectifier->is_identity();
      if (planar)
        po.emplace(*setup, planar_params);
      else
        vo.emplace(*setup, params);
    } else if (field.width_px() != setup->width_px || field.height_px() != setup->height_px) {
      throw mvnav::FormatError(fmt::format("'{}': frame {} is {}x{}, earlier frames were {}x{}", opt.input,
                                           field.frame_index(), field.width_px(), field.height_px(), setup->width_px,
                                           setup->height_px));
    }
  };
  // The planar fit of a re-encoded step before it is used, so that a failed long step can be
  // re-measured frame by frame instead.
  auto probe = [&](const mvnav::MotionField& field) -> const mvnav::PlanarStep& {
    check_size(field);
    if (planar) return *(pending_step = po->measure(field));
    if (!step_meter) step_meter.emplace(planar_params);
    return *(pending_meter = step_meter->estimate(rectifier->apply(field), *ideal_lut));
  };
  // Analyses one field (the input's, or a re-encoded one with `picture` its luma); returns the
  // planar fit of the step for the reference-interval controller (model_motion_px NaN:
  // unknown).
  // `raw`: the field as decoded when `field` is its normalised copy (vector_refine.hpp); the
  // log and the search-range checks read the vectors as the encoder wrote them.
  // `span`: the frames `field`'s vectors span (a log's B-frame pattern); planar steps are
  // divided along their arc (step_fraction), exactly for a constant (v, w).
  auto analyse = [&](const mvnav::MotionField& field, const mvnav::GrayImage& picture,
                     const mvnav::MotionField* raw_field = nullptr, int span = 1) -> mvnav::PlanarStep {
    const mvnav::MotionField& raw = raw_field != nullptr ? *raw_field : field;
    ++frames;
    check_size(field);
    if (mv_writer) mv_writer->write(raw);
    const bool intra = field.type() == mvnav::PictureType::kI;
    mvnav::PlanarStep fit;  // model_motion_px NaN: unknown
    if (planar) {
      const mvnav::PlanarStep& st =
          po->apply(pending_step ? *pending_step : mvnav::step_fraction(po->measure(field), span));
      pending_step.reset();
      writer.write(raw, {mvnav::to_string(st.dominant), st.inliers, st.forward_m, st.yaw_rad, po->distance_m(),
                           po->turn_rad(), po->pose()});
      if (opt.pictures.any()) {
        // The fit's per-vector inliers, for the overlay: the same estimate again (deterministic),
        // only when a picture is drawn.
        if (pictures.wants_frames()) {
          if (!uses_meter) uses_meter.emplace(planar_params);
          // A rectified field's vectors are not the picture's: no per-vector colours then.
          if (rectifier->is_identity())
            (void)uses_meter->estimate(field, po->lut(), planar_uses);
          else
            planar_uses.clear();
        } else {
          planar_uses.clear();
        }
        pictures.add({&field, &picture, nullptr,
                      mvnav::tools::overlay_text(field, mvnav::StepStatus::kOk, st.dominant, st.inliers, st.forward_m,
                                                 st.yaw_rad, po->distance_m(), po->turn_rad(), po->pose()),
                      &planar_uses, st.dominant},
                     ideal_lut->setup(), planar_params.eval_top_fraction, input.frame_rate_hz());
      }
      // A P field without vectors: every block intra-coded (FFmpeg exports skipped blocks as
      // zero vectors), typically a motion too large to match: unknown, never "still".
      double raw_median = std::numeric_limits<double>::quiet_NaN();
      if (st.status != mvnav::PlanarStatus::kIntraFrame && st.used > 0) raw_median = st.median_motion_px;
      // The interval follows the fitted step's image motion (~0 for a still robot even where
      // noise makes random quarter-pel vectors); the search-range check the raw vectors.
      fit = st;
      if (!intra && st.status != mvnav::PlanarStatus::kIntraFrame)
        limit_monitor.add(raw_median, st.status == mvnav::PlanarStatus::kAtSearchLimit ||
                                      mvnav::search_limit_share(raw, file_range_px, planar_params.eval_top_fraction) >
                                          planar_params.at_limit_share);
    } else {
      const mvnav::OdometryStep& step = vo->update(field, pictures.wants_frames() ? &debug : nullptr);
      writer.write(raw, {mvnav::to_string(step.motion), step.valid_blocks, step.forward_m, step.yaw_rad,
                           vo->distance_m(), vo->turn_rad(), vo->pose()});
      if (opt.pictures.any())
        pictures.add({&field, &picture, &debug.classification,
                      mvnav::tools::overlay_text(field, step.status, step.motion, step.valid_blocks, step.forward_m,
                                                 step.yaw_rad, vo->distance_m(), vo->turn_rad(), vo->pose())},
                     ideal_lut->setup(), params.eval_top_fraction, input.frame_rate_hz());
      if (!intra) {
        const double raw_median = mvnav::median_motion_px(raw);  // NaN without vectors: all intra, unknown
        limit_monitor.add(raw_median, mvnav::search_limit_share(raw, file_range_px, params.eval_top_fraction) >
                                          planar_params.at_limit_share);
        // The interval follows the planar fit's image motion of the step, whatever the method:
        // the raw median of a slow robot's vectors is 0 (most round to zero) and would hold
        // the interval as if the robot were still.
        if (reencode) {
          if (!step_meter) step_meter.emplace(planar_params);
          fit = pending_meter ? *pending_meter : step_meter->estimate(rectifier->apply(field), *ideal_lut);
        }
      }
    }
    pending_meter.reset();
    return fit;
  };

  if (!reencode) {
    mvnav::MotionField raw;
    mvnav::MotionField field;
    // The planar fit reads each vector at its block's texture centroid (texture_centroid.hpp),
    // from the decoded picture the vectors belong to.
    const bool centroids = planar && planar_params.use_texture_centroids;
    bool camera_set = false;
    const double top_fraction = planar ? planar_params.eval_top_fraction : params.eval_top_fraction;
    std::optional<mvnav::LongBaseline> long_baseline;
    if (planar && opt.max_baseline >= 2) {
      mvnav::LongBaselineParams lp;
      lp.max_frames = opt.max_baseline;
      long_baseline.emplace(lp);
    }
    mvnav::MotionField long_field;
    while (input.next(raw, input.is_video() ? &luma : nullptr)) {
      // --refine-iterations 0: the vectors alone, exactly as a log of them is analysed.
      const bool picture = input.is_video() && opt.refine_iterations > 0 && luma.width_px == raw.width_px() &&
                           luma.height_px == raw.height_px();
      const int top_px = static_cast<int>(top_fraction * raw.height_px());
      // Every vector as one displayed frame of motion, refined on the pictures (vector_refine.hpp).
      // The second seed of each block: the flow the last planar step predicts (dense).
      std::optional<mvnav::Pose2> last;
      if (po && po->last_step().status == mvnav::PlanarStatus::kOk) {
        const mvnav::PlanarStep& ls = po->last_step();
        last = mvnav::Pose2{ls.forward_m, ls.lateral_m, ls.yaw_rad};
      }
      if (!camera_set && picture) {
        normaliser.set_camera(opt.camera.to_setup(raw.width_px(), raw.height_px()));
        camera_set = true;
      }
      // Slow by the last step: the long measurement below carries the step, this field only
      // chooses, seeds and checks it, from every other block.
      const bool slow = long_baseline && picture && po && long_baseline->baseline(po->last_step()) >= 2;
      const mvnav::RefineStats& rs =
          normaliser.process(raw, picture ? &luma : nullptr, field, top_px, last ? &*last : nullptr, slow ? 2 : 1);
      if (centroids && picture) mvnav::compute_texture_centroids(luma.view(), field, top_px);
      if (long_baseline && picture && planar) {
        // Slow: this frame against one a few frames back, its step through the known poses.
        check_size(field);
        const mvnav::PlanarStep one = po->measure(field);
        pending_step = one;
        if (const int d = long_baseline->baseline(one);
            d >= 2 && normaliser.measure_back(d, long_baseline->predicted(d, one), long_field, top_px)) {
          if (centroids) mvnav::compute_texture_centroids(luma.view(), long_field, top_px);
          mvnav::PlanarStep st;
          if (long_baseline->step(d, po->measure(long_field), one, st)) pending_step = st, ++long_steps;
        }
      }
      if (!picture && planar)  // no pictures: the fit of the whole span, then one frame's share of it
        (void)analyse(raw, luma, &raw, std::max(1, rs.typical_distance()));
      else
        (void)analyse(field, luma, &raw);
      if (long_baseline && po) long_baseline->record(po->pose(), po->last_step().model_motion_px);
      const auto p = input.progress();
      progress.update(p.frames_done, p.frames_total ? *p.frames_total : -1);
    }
  } else {
    // One camera frame of look-ahead, so that the last one is always encoded (no motion at
    // the end is lost to a long interval).
    mvnav::MotionField field;
    mvnav::MotionField next_field;
    mvnav::MotionField encoded;
    mvnav::GrayImage next_luma;
    bool have = input.next(field, &luma);
    std::int64_t index = 0;
    while (have) {
      const double time_s = field.time_s();
      have = input.next(next_field, &next_luma);
      if (luma.width_px != (input.width_px() & ~1) || luma.height_px != (input.height_px() & ~1)) {
        // Odd sizes: crop to the even size the encoder takes.
        mvnav::GrayImage cropped(input.width_px() & ~1, input.height_px() & ~1);
        for (int y = 0; y < cropped.height_px; ++y)
          for (int x = 0; x < cropped.width_px; ++x) cropped.at(x, y) = luma.at(x, y);
        luma = std::move(cropped);
      }
      if (!reencoder->due(index, !have)) {
        reencoder->hold(index, time_s, luma);
      } else {
        reencoder->encode(index, time_s, luma, encoded);
        if (reencoder->should_remeasure(probe(encoded), encoded)) {
          // A long step that failed (mostly intra blocks, or a wrong match): its frames one by one.
          pending_step.reset();
          pending_meter.reset();
          const auto& steps = reencoder->remeasure();
          mvnav::PlanarStep last;
          for (const auto& s : steps) last = analyse(s.field, s.picture);
          if (!steps.empty()) reencoder->feedback(last, steps.back().field);
        } else {
          reencoder->feedback(analyse(encoded, luma), encoded);
        }
      }
      std::swap(field, next_field);
      std::swap(luma, next_luma);
      ++index;
      const auto p = input.progress();
      progress.update(p.frames_done, p.frames_total ? *p.frames_total : -1);
    }
  }
  progress.finish();
  if (!setup) throw mvnav::FormatError(fmt::format("'{}' holds no frames", opt.input));
  pictures.finish();
  out.commit();
  dump.commit();
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const mvnav::Pose2 pose = po ? po->pose() : vo->pose();
  const double distance_m = po ? po->distance_m() : vo->distance_m();
  const double turn_rad = po ? po->turn_rad() : vo->turn_rad();
  std::string interval_text;
  if (reencoder) {
    interval_text = fmt::format(", re-encoded with mpeg4 ({} of {} camera frames), mean reference interval {:.2f} "
                                "frames ({})",
                                reencoder->frames_encoded(), input.progress().frames_done, reencoder->mean_interval(),
                                opt.interval.automatic() ? "auto" : "fixed");
    if (reencoder->remeasured_steps() > 0)
      interval_text += fmt::format(", {} step{} re-measured frame by frame", reencoder->remeasured_steps(),
                                   reencoder->remeasured_steps() == 1 ? "" : "s");
    if (reencoder->me_range_px() > 0)
      interval_text += fmt::format(", search range {} px (raised {} times)", reencoder->me_range_px(),
                                   reencoder->range_raises());
  }
  fmt::print(stderr,
             "{}: {} frames ({} {}x{}), distance {:.2f} cm, angle {:.2f} deg, end pose x {:.2f} cm y {:.2f} cm "
             "yaw {:.2f} deg, {:.0f} frames/s{}\n",
             opt.input, frames, input.description(), input.width_px(), input.height_px(), distance_m * 100,
             mvnav::rad_to_deg(turn_rad), pose.x_m * 100, pose.y_m * 100, mvnav::rad_to_deg(pose.yaw_rad),
             secs > 0 ? static_cast<double>(frames) / secs : 0.0, interval_text);
  if (!reencoder && normaliser.fields() > 0) {
    // Which path the steps took: refined on the pictures, or the decoded vectors as they are.
    const mvnav::RefineStats& rs = normaliser.totals();
    std::string dist;
    for (int d = 1; d <= mvnav::RefineStats::kMaxDistance; ++d)
      if (const int n = rs.by_distance[static_cast<std::size_t>(d)]; n > 0 && rs.used > 0)
        dist += fmt::format("{}{} {:.1f} %", dist.empty() ? "" : ", ", d, 100.0 * n / rs.used);
    fmt::print(stderr, "mvnav-odom: vectors: {} decoded, {} used ({} measured on the pictures, {:.1f} %, {} of them "
               "from the previous frame's motion, {} found by search), {} future not used{}{}{}; reference distance in "
               "frames: {}\n",
               rs.vectors_in, rs.used, rs.refined, rs.used > 0 ? 100.0 * rs.refined / rs.used : 0.0, rs.predicted,
               rs.rescued, rs.future_dropped,
               rs.searched > 0 || rs.unmeasured_dropped > 0
                   ? fmt::format(", {} frames measured again from a whole-picture search, {} unmatched vectors left out",
                                 rs.searched, rs.unmeasured_dropped)
                   : "",
               long_steps > 0 ? fmt::format(", {} slow steps measured over several frames", long_steps) : "",
               rs.no_reference > 0 ? fmt::format(", {} without their reference picture", rs.no_reference) : "",
               dist.empty() ? "none" : dist);
  }
  const std::string warning = limit_monitor.warning(opt.input);
  if (!warning.empty()) fmt::print(stderr, "mvnav-odom: {}\n", warning);
  if (planar && (opt.calibrate_distance_cm || opt.calibrate_angle_deg))
    throw mvnav::ConfigError("--calibrate-* applies to --method thesis (the planar method takes no biases)");
  if (vo) print_calibration(opt, *vo);
  return mvnav::tools::kExitOk;
}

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
    return run(opt);
  });
}
