#include "mvnav/odometry_run.hpp"

#include "mvnav/error.hpp"
#include "mvnav/reference_interval.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <utility>

namespace mvnav {

OdometryRow odometry_row(const PipelineFrame& frame, OdometryMethod method) noexcept {
  OdometryRow r;
  r.frame = frame.frame_index;
  r.time_s = frame.time_s;
  r.type = frame.type;
  if (method == OdometryMethod::kPlanar) {
    r.motion = frame.planar.dominant;
    r.valid_blocks = frame.planar.inliers;
    r.step_m = frame.planar.forward_m;
    r.step_rad = frame.planar.yaw_rad;
  } else {
    r.motion = frame.step.motion;
    r.valid_blocks = frame.step.valid_blocks;
    r.step_m = frame.step.forward_m;
    r.step_rad = frame.step.yaw_rad;
  }
  r.distance_m = frame.distance_m;
  r.angle_rad = frame.turn_rad;
  r.pose = frame.pose;
  return r;
}

OdometryRun::OdometryRun(CameraForSize camera, const OdometryRunParams& params, std::string source)
    : camera_(std::move(camera)), params_(params), source_(std::move(source)), limit_(params.search_range_px) {
  params_.pipeline.validate();
}

double OdometryRun::eval_top_fraction() const noexcept {
  return planar() ? params_.pipeline.planar.eval_top_fraction : params_.pipeline.thesis.eval_top_fraction;
}

const CameraSetup& OdometryRun::camera_for(const MotionField& field) {
  if (setup_) {
    if (field.width_px() != setup_->width_px || field.height_px() != setup_->height_px)
      throw FormatError(fmt::format("'{}': frame {} is {}x{}, earlier frames were {}x{}", source_,
                                    field.frame_index(), field.width_px(), field.height_px(), setup_->width_px,
                                    setup_->height_px));
    return *setup_;
  }
  setup_ = camera_(field.width_px(), field.height_px());
  rectifier_.emplace(*setup_);
  ideal_lut_.emplace(rectifier_->ideal_setup());
  return *setup_;
}

const OdometryRunFrame& OdometryRun::push(const MotionField& raw, const GrayImage* picture) {
  (void)camera_for(raw);
  if (!pipeline_) pipeline_.emplace(*setup_, params_.pipeline);
  const PipelineFrame& f = pipeline_->push(raw, picture);
  return record(f, *f.field, raw);
}

const OdometryRunFrame& OdometryRun::record(const PipelineFrame& frame, const MotionField& field,
                                            const MotionField& raw) {
  ++frames_;
  pose_ = frame.pose, distance_m_ = frame.distance_m, turn_rad_ = frame.turn_rad;
  out_ = OdometryRunFrame{};
  out_.frame = &frame;
  out_.row = odometry_row(frame, params_.pipeline.method);
  out_.field = &field;
  out_.raw = &raw;
  if (planar()) {
    // The fit's per-vector inliers: the same estimate again (deterministic), on the picture's
    // own vectors only.
    uses_.clear();
    if (params_.planar_uses && rectifier_->is_identity()) {
      if (!uses_meter_) uses_meter_.emplace(params_.pipeline.planar);
      (void)uses_meter_->estimate(field, *ideal_lut_, uses_);
    }
    out_.planar_uses = &uses_;
  } else {
    out_.status = frame.step.status;
    if (frame.debug != nullptr) out_.classification = &frame.debug->classification;
  }
  check_search_limit(frame, field, raw);
  return out_;
}

void OdometryRun::check_search_limit(const PipelineFrame& frame, const MotionField& field, const MotionField& raw) {
  if (field.type() == PictureType::kI) return;
  const PlanarParams& pp = params_.pipeline.planar;
  if (!planar()) {
    const double raw_median = median_motion_px(raw);  // NaN without vectors: all intra, unknown
    limit_.add(raw_median, search_limit_share(raw, limit_.range_px(), params_.pipeline.thesis.eval_top_fraction) >
                               pp.at_limit_share);
    return;
  }
  // A P field without vectors: every block intra-coded (FFmpeg exports skipped blocks as
  // zero vectors), typically a motion too large to match: unknown, never "still".
  const PlanarStep& st = frame.planar;
  if (st.status == PlanarStatus::kIntraFrame) return;
  const double raw_median = st.used > 0 ? st.median_motion_px : std::numeric_limits<double>::quiet_NaN();
  limit_.add(raw_median, st.status == PlanarStatus::kAtSearchLimit ||
                             search_limit_share(raw, limit_.range_px(), pp.eval_top_fraction) > pp.at_limit_share);
}

std::string refine_summary(const OdometryPipeline& pipeline) {
  const RefineStats& rs = pipeline.refine_totals();
  const std::int64_t long_steps = pipeline.long_steps();
  std::string dist;
  for (int d = 1; d <= RefineStats::kMaxDistance; ++d)
    if (const int n = rs.by_distance[static_cast<std::size_t>(d)]; n > 0 && rs.used > 0)
      dist += fmt::format("{}{} {:.1f} %", dist.empty() ? "" : ", ", d, 100.0 * n / rs.used);
  return fmt::format(
      "vectors: {} decoded, {} used ({} measured on the pictures, {:.1f} %, {} of them from the previous frame's "
      "motion, {} found by search), {} future not used{}{}{}{}; reference distance in frames: {}",
      rs.vectors_in, rs.used, rs.refined, rs.used > 0 ? 100.0 * rs.refined / rs.used : 0.0, rs.predicted, rs.rescued,
      rs.future_dropped,
      rs.searched > 0 || rs.unmeasured_dropped > 0
          ? fmt::format(", {} frames measured again from a whole-picture search, {} unmatched vectors left out",
                        rs.searched, rs.unmeasured_dropped)
          : "",
      long_steps > 0 ? fmt::format(", {} slow steps measured over several frames", long_steps) : "",
      pipeline.anchor_steps() > 0
          ? fmt::format(", {} I/P steps measured against the last I/P picture", pipeline.anchor_steps())
          : "",
      rs.no_reference > 0 ? fmt::format(", {} without their reference picture", rs.no_reference) : "",
      dist.empty() ? "none" : dist);
}

std::optional<double> corrected_bias(double measured, double truth, double bias_in_use) {
  if (std::abs(measured) < 1e-9 || truth * measured <= 0) return std::nullopt;
  return calibrate_bias(measured, truth) * bias_in_use;
}

void report_bias_calibration(const OdometryRun& run, std::optional<double> true_distance_cm,
                             std::optional<double> true_angle_deg, const std::function<void(const std::string&)>& print) {
  if (run.planar() && (true_distance_cm || true_angle_deg))
    throw ConfigError("--calibrate-* applies to --method thesis (the planar method takes no biases)");
  const VOdometryParams& p = run.params().pipeline.thesis;
  if (true_distance_cm) {
    const double measured_cm = run.distance_m() * 100.0, truth = *true_distance_cm;
    const bool fw = truth > 0;
    const auto bias = corrected_bias(measured_cm, truth, fw ? p.fw_bias : p.bw_bias);
    if (!bias)
      throw ConfigError(fmt::format("--calibrate-distance-cm {}: the run measured {:.3f} cm, cannot calibrate a bias "
                                    "from it (needs the same sign and a non-zero distance)",
                                    truth, measured_cm));
    print(fmt::format("calibration: measured {:.2f} cm, true {:.2f} cm -> {} = {:.4f} (setup file: {} = {:.4f})",
                      measured_cm, truth, fw ? "--fw-bias" : "--bw-bias", *bias, fw ? "fw-bias" : "bw-bias", *bias));
  }
  if (true_angle_deg) {
    const double measured_deg = rad_to_deg(run.turn_rad()), truth = *true_angle_deg;
    const auto bias = corrected_bias(measured_deg, truth, p.turn_bias);
    if (!bias)
      throw ConfigError(fmt::format("--calibrate-angle-deg {}: the run measured {:.3f} deg, cannot calibrate a bias "
                                    "from it (needs the same sign and a non-zero angle)",
                                    truth, measured_deg));
    print(fmt::format("calibration: measured {:.2f} deg, true {:.2f} deg -> --turn-bias = {:.4f} (setup file: "
                      "turn-bias = {:.4f})",
                      measured_deg, truth, *bias, *bias));
  }
}

}  // namespace mvnav
