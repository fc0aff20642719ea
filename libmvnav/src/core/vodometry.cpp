#include "mvnav/vodometry.hpp"

#include "filters.hpp"
#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <limits>

namespace mvnav {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMbSize = 16;

[[nodiscard]] std::size_t idx(MotionClass m) noexcept { return static_cast<std::size_t>(m); }

/// Where a ray from (x0, y0) along (dx, dy), dy > 0, leaves the square [-V, V]^2: the hit x
/// on the top side, or nullopt when it leaves through the left or right side first.
/// A start already beyond a side the ray points out of hits that side at once (s = 0);
/// ties go to the top.
[[nodiscard]] std::optional<double> top_hit_x(double x0, double y0, double dx, double dy, double v) noexcept {
  const double s_top = std::max(0.0, v - y0) / dy;
  double s_side = kInf;
  if (dx < 0.0) s_side = std::max(0.0, x0 + v) / -dx;
  if (dx > 0.0) s_side = std::max(0.0, v - x0) / dx;
  if (s_top <= s_side) return x0 + s_top * dx;
  return std::nullopt;
}

/// Hit y on the left (dx < 0) or right (dx > 0) side of a ray whose base was moved to the
/// image x axis (Fig 5.4/5.5).
[[nodiscard]] double side_hit_y(double x0, double dx, double dy, double v) noexcept {
  const double s = dx < 0.0 ? std::max(0.0, x0 + v) / -dx : std::max(0.0, v - x0) / dx;
  return s * dy;
}

[[nodiscard]] bool reference_leaves_frame(const BlockVector& bv, int width_px, int height_px,
                                          double tolerance_px) noexcept {
  const Eigen::Vector2d ref = bv.reference_px();
  const double hw = bv.w / 2.0;
  const double hh = bv.h / 2.0;
  const double t = tolerance_px;
  return ref.x() - hw < -t || ref.x() + hw > width_px + t || ref.y() - hh < -t || ref.y() + hh > height_px + t;
}


/// The filter per MB row, then over the row results (weighted by each row's mean vector
/// length with RowWeighting::kDisplacement and the mean filter). nullopt when there are no values.
[[nodiscard]] std::optional<double> filter_rows(detail::StepScratch& scratch, RobustFilter filter,
                                                RowWeighting weighting) {
  auto& items = scratch.row_values;
  if (items.empty()) return std::nullopt;
  auto by_row = [](const detail::StepScratch::RowValue& a, const detail::StepScratch::RowValue& b) {
    return a.row < b.row;
  };
  if (!std::is_sorted(items.begin(), items.end(), by_row)) std::stable_sort(items.begin(), items.end(), by_row);
  scratch.rows.clear();
  scratch.row_px.clear();
  for (std::size_t i = 0; i < items.size();) {
    scratch.group.clear();
    const int row = items[i].row;
    double px_sum = 0.0;
    for (; i < items.size() && items[i].row == row; ++i) {
      scratch.group.push_back(items[i].value);
      px_sum += items[i].px;
    }
    scratch.row_px.push_back(px_sum / static_cast<double>(scratch.group.size()));
    scratch.rows.push_back(detail::filter_in_place(scratch.group, filter));
  }
  if (filter == RobustFilter::kMean && weighting == RowWeighting::kDisplacement) {
    double num = 0.0;
    double den = 0.0;
    for (std::size_t r = 0; r < scratch.rows.size(); ++r) {
      num += scratch.row_px[r] * scratch.rows[r];
      den += scratch.row_px[r];
    }
    if (den > 0.0) return num / den;
  }
  return detail::filter_in_place(scratch.rows, filter);
}

[[nodiscard]] int mb_row_of(const BlockVector& bv) noexcept { return std::max(0, bv.dst_y / kMbSize); }

template <typename PerVector>
std::optional<double> estimate_kept(const MotionField& field, Classification& c, detail::StepScratch& scratch,
                                    const VOdometryParams& params, double sigma_floor, int weight_axis,
                                    PerVector&& per_vector) {
  const double value_gate_sigma = params.value_gate_sigma;
  scratch.row_values.clear();
  const auto vs = field.vectors();
  const std::size_t n = std::min(vs.size(), c.vectors.size());
  for (std::size_t i = 0; i < n; ++i) {
    VectorVote& rec = c.vectors[i];
    if (!rec.kept) continue;
    const std::optional<double> value = per_vector(vs[i]);
    rec.value = value.value_or(kNaN);
    if (value) scratch.row_values.push_back({mb_row_of(vs[i]), *value, std::abs(vs[i].motion_px()[weight_axis])});
  }
  if (value_gate_sigma > 0.0 && scratch.row_values.size() >= 3) {
    // Robust value gate (VOdometryParams::value_gate_sigma): median and MAD of the values.
    auto& tmp = scratch.group;
    tmp.clear();
    for (const auto& rv : scratch.row_values) tmp.push_back(rv.value);
    const double med = detail::filter_in_place(tmp, RobustFilter::kMedian);
    for (double& x : tmp) x = std::abs(x - med);
    const double mad = detail::filter_in_place(tmp, RobustFilter::kMedian);
    const double sigma = std::max({1.4826 * mad, 0.05 * std::abs(med), sigma_floor});
    const double limit = value_gate_sigma * sigma;
    for (std::size_t i = 0; i < n; ++i) {
      VectorVote& rec = c.vectors[i];
      if (rec.kept && std::isfinite(rec.value) && std::abs(rec.value - med) > limit) {
        rec.kept = false;
        --c.kept;
      }
    }
    std::erase_if(scratch.row_values,
                  [&](const detail::StepScratch::RowValue& rv) { return std::abs(rv.value - med) > limit; });
  }
  return filter_rows(scratch, params.filter, params.row_weighting);
}

std::optional<double> translation_into(const MotionField& field, Classification& c, const LookupTable& lut,
                                       const VOdometryParams& params, detail::StepScratch& scratch) {
  if (c.motion != MotionClass::kForward && c.motion != MotionClass::kBackward) return std::nullopt;
  constexpr double kSigmaFloorM = 0.002;  // value gate: never tighter than +-3 * 2 mm
  const auto result = estimate_kept(field, c, scratch, params, kSigmaFloorM, /*weight_axis=*/1, [&lut](const BlockVector& bv) -> std::optional<double> {
    const double v_cur = bv.dst_y;
    const double v_ref = v_cur + bv.motion_px().y();
    const auto y_cur = lut.distance_m(v_cur);
    const auto y_ref = lut.distance_m(v_ref);
    if (!y_cur || !y_ref) return std::nullopt;
    return *y_ref - *y_cur;  // Eq 5.1 difference: forward positive
  });
  if (!result) return std::nullopt;
  return *result * (c.motion == MotionClass::kForward ? params.fw_bias : params.bw_bias);
}

std::optional<double> rotation_into(const MotionField& field, Classification& c, const LookupTable& lut,
                                    const VOdometryParams& params, detail::StepScratch& scratch) {
  if (c.motion != MotionClass::kLeft && c.motion != MotionClass::kRight) return std::nullopt;
  constexpr double kSigmaFloorRad = 0.1 * std::numbers::pi / 180.0;  // never tighter than +-3 * 0.1 deg
  const auto result = estimate_kept(field, c, scratch, params, kSigmaFloorRad, /*weight_axis=*/0, [&lut](const BlockVector& bv) -> std::optional<double> {
    const auto p_cur = lut.floor_point_robot(bv.center_px());
    const auto p_prev = lut.floor_point_robot(bv.reference_px());
    if (!p_cur || !p_prev) return std::nullopt;
    // Angle swept about the rotation centre, previous -> current frame (CCW positive).
    const double cross = p_cur->x() * p_prev->y() - p_cur->y() * p_prev->x();
    return std::atan2(cross, p_cur->dot(*p_prev));
  });
  if (!result) return std::nullopt;
  return *result * params.turn_bias;
}

void reset_classification(Classification& c, std::size_t n) {
  c.motion = MotionClass::kStop;
  c.winner = MotionClass::kStop;
  c.votes = {};
  c.winner_votes = 0;
  c.kept = 0;
  c.gate_center_px = 0.0;
  c.vectors.assign(n, VectorVote{});
}

OdometryStep estimate_into(const MotionField& field, const LookupTable& lut, const VOdometryParams& params,
                           Classification& c, detail::StepScratch& scratch) {
  OdometryStep step;
  step.motion = MotionClass::kStop;
  if (field.type() == PictureType::kI || (field.empty() && field.type() == PictureType::kUnknown)) {
    reset_classification(c, field.size());
    step.status = StepStatus::kIntraFrame;
    return step;
  }
  if (field.empty()) {
    reset_classification(c, 0);
    step.status = StepStatus::kNoVectors;
    return step;
  }
  if (field.width_px() != lut.width_px() || field.height_px() != lut.height_px())
    throw ConfigError(fmt::format("visual odometry: the field's frame size {}x{} differs from the camera setup's "
                                  "frame size {}x{}",
                                  field.width_px(), field.height_px(), lut.width_px(), lut.height_px()));
  classify_motion(field, lut.geometry(), params, c);
  step.status = StepStatus::kTooFewValid;
  if (c.motion == MotionClass::kStop) return step;
  const int kept = reject_outliers(c, params);
  step.valid_blocks = kept;
  if (kept < params.min_valid_blocks) return step;
  const bool translation = c.motion == MotionClass::kForward || c.motion == MotionClass::kBackward;
  const auto value = translation ? translation_into(field, c, lut, params, scratch)
                                 : rotation_into(field, c, lut, params, scratch);
  step.valid_blocks = c.kept;  // after the value gate
  if (!value || c.kept < params.min_valid_blocks) return step;
  step.status = StepStatus::kOk;
  step.motion = c.motion;
  (translation ? step.forward_m : step.yaw_rad) = *value;
  return step;
}

}  // namespace

const char* to_string(MotionClass motion) noexcept {
  switch (motion) {
    case MotionClass::kStop: return "STOP";
    case MotionClass::kForward: return "FORWARD";
    case MotionClass::kBackward: return "BACKWARD";
    case MotionClass::kLeft: return "LEFT";
    case MotionClass::kRight: return "RIGHT";
  }
  return "?";
}

const char* to_string(StepStatus status) noexcept {
  switch (status) {
    case StepStatus::kOk: return "ok";
    case StepStatus::kNoVectors: return "no vectors";
    case StepStatus::kTooFewValid: return "too few valid";
    case StepStatus::kIntraFrame: return "intra frame";
  }
  return "?";
}

void VOdometryParams::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw ConfigError(fmt::format("visual odometry: {} must be a positive finite number, got {}", name, v));
  };
  positive(fw_bias, "fw_bias");
  positive(bw_bias, "bw_bias");
  positive(turn_bias, "turn_bias");
  positive(threshold_px, "threshold_px");
  if (!(value_gate_sigma >= 0.0) || !std::isfinite(value_gate_sigma))
    throw ConfigError(fmt::format("visual odometry: value_gate_sigma must be >= 0 (0 = off), got {}", value_gate_sigma));
  if (!(leaving_tolerance_px >= 0.0) || !std::isfinite(leaving_tolerance_px))
    throw ConfigError(
        fmt::format("visual odometry: leaving_tolerance_px must be a finite number >= 0, got {}", leaving_tolerance_px));
  if (min_valid_blocks < 1)
    throw ConfigError(fmt::format("visual odometry: min_valid_blocks must be at least 1, got {}", min_valid_blocks));
  if (!(eval_top_fraction >= 0.0 && eval_top_fraction < 1.0))
    throw ConfigError(
        fmt::format("visual odometry: eval_top_fraction must be in [0, 1) of the frame height, got {}", eval_top_fraction));
  if (filter != RobustFilter::kMean && filter != RobustFilter::kMedian)
    throw ConfigError(fmt::format("visual odometry: filter must be mean or median, got value {}",
                                  static_cast<int>(filter)));
  if (row_weighting != RowWeighting::kEqual && row_weighting != RowWeighting::kDisplacement)
    throw ConfigError(fmt::format("visual odometry: row_weighting must be equal or displacement, got value {}",
                                  static_cast<int>(row_weighting)));
}

void VOdometryParams::validate_for(const CameraGeometry& geometry) const {
  validate();
  // The thesis' classifier reads motion toward a vanishing point ahead of the camera.
  if (!(geometry.bottom_distance_m > 0.0))
    throw ConfigError(fmt::format(
        "visual odometry (thesis method): the bottom image row looks behind the camera (tilt {:.2f} deg <= half "
        "the vertical view angle); the thesis classifier needs a camera looking ahead: use the planar method",
        geometry.tilt_rad * 180.0 / std::numbers::pi));
  const double v_top = eval_top_fraction * geometry.height_px;
  const int mb_rows = (geometry.height_px + kMbSize - 1) / kMbSize;
  const int mb_cols = (geometry.width_px + kMbSize - 1) / kMbSize;
  int rows = 0;
  int first_centre = -1;
  for (int r = 0; r < mb_rows; ++r) {
    const int centre = r * kMbSize + kMbSize / 2;
    if (centre < v_top) continue;
    if (first_centre < 0) first_centre = centre;
    ++rows;
  }
  if (rows == 0)
    throw ConfigError(fmt::format("visual odometry: eval_top_fraction {} leaves no macroblock row of a {}x{} frame "
                                  "in the evaluated area",
                                  eval_top_fraction, geometry.width_px, geometry.height_px));
  if (rows * mb_cols < min_valid_blocks)
    throw ConfigError(fmt::format(
        "visual odometry: the evaluated area (eval_top_fraction {}) of a {}x{} frame holds {} macroblocks "
        "({} rows x {} columns), fewer than min_valid_blocks = {}: the frame is too small",
        eval_top_fraction, geometry.width_px, geometry.height_px, rows * mb_cols, rows, mb_cols, min_valid_blocks));
  if (!(first_centre > geometry.horizon_v_px + 1.0))
    throw ConfigError(fmt::format("visual odometry: eval_top_fraction {} puts the evaluated area (from row {}) at "
                                  "or above the horizon (row {:.1f})",
                                  eval_top_fraction, first_centre, geometry.horizon_v_px));
}

Classification classify_motion(const MotionField& field, const CameraGeometry& geometry,
                               const VOdometryParams& params) {
  Classification out;
  classify_motion(field, geometry, params, out);
  return out;
}

void classify_motion(const MotionField& field, const CameraGeometry& geometry, const VOdometryParams& params,
                     Classification& out) {
  const auto vs = field.vectors();
  reset_classification(out, vs.size());
  const double v = geometry.vanishing_y_px;
  const double cx = geometry.center_u_px;
  const double cy = geometry.center_v_px;
  const double v_top = params.eval_top_fraction * field.height_px();
  for (std::size_t i = 0; i < vs.size(); ++i) {
    const BlockVector& bv = vs[i];
    VectorVote& rec = out.vectors[i];
    rec.value = kNaN;
    if (bv.source > 0) {
      rec.use = VectorUse::kFutureRef;
      continue;
    }
    if (bv.dst_y < v_top) {
      rec.use = VectorUse::kOutsideArea;
      continue;
    }
    if (bv.is_zero()) {
      rec.use = VectorUse::kZero;
      continue;
    }
    if (params.drop_leaving_blocks && reference_leaves_frame(bv, field.width_px(), field.height_px(), params.leaving_tolerance_px)) {
      rec.use = VectorUse::kLeavesFrame;
      continue;
    }
    // Thesis image plane: centre origin, y up; the MPEG vector points centre -> reference.
    const double x = bv.dst_x - cx;
    const double y = cy - bv.dst_y;
    const Eigen::Vector2d m_px = bv.motion_px();
    const double mx = m_px.x();
    const double my = -m_px.y();
    rec.use = VectorUse::kVoted;
    std::optional<double> hit;
    if (my > 0.0 && (hit = top_hit_x(x, y, mx, my, v))) {
      rec.vote = MotionClass::kForward;
      rec.gate_px = *hit;
    } else if (my < 0.0 && (hit = top_hit_x(x, y, -mx, -my, v))) {
      rec.vote = MotionClass::kBackward;  // the flipped ray reaches the top side
      rec.gate_px = *hit;
    } else {
      // Leaves through a side (or, pointing down, through the bottom): the sign of m_x decides.
      // m_x != 0 here: a vertical ray always reaches the top side first.
      rec.vote = mx < 0.0 ? MotionClass::kLeft : MotionClass::kRight;
      rec.gate_px = side_hit_y(x, mx, my, v);
    }
    ++out.votes[idx(rec.vote)];
  }
  for (const MotionClass m : {MotionClass::kForward, MotionClass::kBackward, MotionClass::kLeft, MotionClass::kRight}) {
    if (out.votes[idx(m)] > out.winner_votes) {
      out.winner_votes = out.votes[idx(m)];
      out.winner = m;
    }
  }
  out.motion = out.winner_votes >= params.min_valid_blocks ? out.winner : MotionClass::kStop;
}

int reject_outliers(Classification& c, const VOdometryParams& params) noexcept {
  c.kept = 0;
  c.gate_center_px = 0.0;
  for (auto& rec : c.vectors) rec.kept = false;
  if (c.motion == MotionClass::kStop) return 0;
  double sum = 0.0;
  int n = 0;
  for (const auto& rec : c.vectors) {
    if (rec.use == VectorUse::kVoted && rec.vote == c.motion) {
      sum += rec.gate_px;
      ++n;
    }
  }
  if (n == 0) return 0;
  c.gate_center_px = sum / n;
  for (auto& rec : c.vectors) {
    if (rec.use == VectorUse::kVoted && rec.vote == c.motion &&
        std::abs(rec.gate_px - c.gate_center_px) <= params.threshold_px) {
      rec.kept = true;
      ++c.kept;
    }
  }
  return c.kept;
}

std::optional<double> estimate_translation(const MotionField& field, Classification& classification,
                                           const LookupTable& lut, const VOdometryParams& params) {
  detail::StepScratch scratch;
  return translation_into(field, classification, lut, params, scratch);
}

std::optional<double> estimate_rotation(const MotionField& field, Classification& classification,
                                        const LookupTable& lut, const VOdometryParams& params) {
  detail::StepScratch scratch;
  return rotation_into(field, classification, lut, params, scratch);
}

OdometryStep estimate_step(const MotionField& field, const LookupTable& lut, const VOdometryParams& params,
                           StepDebug* debug) {
  Classification local;
  detail::StepScratch scratch;
  Classification& c = debug != nullptr ? debug->classification : local;
  return estimate_into(field, lut, params, c, scratch);
}

VOdometryEstimator::VOdometryEstimator(const CameraSetup& setup, const VOdometryParams& params)
    : rectifier_(setup), lut_(rectifier_.ideal_setup()), params_(params) {
  params_.validate_for(lut_.geometry());
}

OdometryStep VOdometryEstimator::estimate(const MotionField& field, StepDebug* debug) {
  const OdometryStep step = estimate_into(rectifier_.apply(field), lut_, params_, classification_, scratch_);
  if (debug != nullptr) debug->classification = classification_;
  return step;
}

VOdometry::VOdometry(const CameraSetup& setup, const VOdometryParams& params) : estimator_(setup, params) {}

const OdometryStep& VOdometry::update(const MotionField& field, StepDebug* debug) {
  return apply(estimator_.estimate(field, debug));
}

const OdometryStep& VOdometry::apply(const OdometryStep& step) noexcept {
  OdometryStep s = step;
  if (s.status == StepStatus::kIntraFrame) {
    // Chapter VI: an I-frame is assumed to carry the previous frame's motion.
    s.motion = last_.motion;
    s.forward_m = last_.forward_m;
    s.yaw_rad = last_.yaw_rad;
    s.valid_blocks = 0;
  } else if (s.status != StepStatus::kOk) {
    s.motion = MotionClass::kStop;
    s.forward_m = 0.0;
    s.yaw_rad = 0.0;
  }
  // Translation along the current heading, then rotation about the centre.
  pose_ = compose(pose_, Pose2{s.forward_m, 0.0, s.yaw_rad});
  distance_m_ += s.forward_m;
  turn_rad_ += s.yaw_rad;
  ++frames_;
  last_ = s;
  return last_;
}

void VOdometry::reset() noexcept {
  last_ = OdometryStep{StepStatus::kTooFewValid, MotionClass::kStop, 0, 0.0, 0.0};
  pose_ = Pose2{};
  distance_m_ = 0.0;
  turn_rad_ = 0.0;
  frames_ = 0;
}

double calibrate_bias(double measured, double truth) {
  if (!std::isfinite(measured) || !std::isfinite(truth))
    throw ConfigError(fmt::format("calibrate_bias: measured ({}) and truth ({}) must be finite", measured, truth));
  if (!(std::abs(measured) > 1e-12))
    throw ConfigError(fmt::format("calibrate_bias: measured must be non-zero, got {}", measured));
  if (!(std::abs(truth) > 1e-12))
    throw ConfigError(fmt::format("calibrate_bias: truth must be non-zero, got {}", truth));
  if ((measured > 0.0) != (truth > 0.0))
    throw ConfigError(
        fmt::format("calibrate_bias: measured ({}) and truth ({}) must have the same sign", measured, truth));
  return truth / measured;
}

}  // namespace mvnav
