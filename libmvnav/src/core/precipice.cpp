#include "mvnav/precipice.hpp"

#include "filters.hpp"
#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace mvnav {

namespace {

constexpr int kMbSize = 16;
constexpr std::size_t kBands = kPrecipiceBands;
constexpr std::size_t kPatches = kPatchesPerBand;
constexpr std::size_t kWatch = static_cast<std::size_t>(Band::kWatching);
constexpr std::size_t kWarn = static_cast<std::size_t>(Band::kWarning);
constexpr std::size_t kPanicBand = static_cast<std::size_t>(Band::kPanic);


/// Mean of the middle half of the values (sorted in place; all of them when fewer than 4).
/// As robust as the median against the odd wild vector, but it does not stick to the
/// quarter-pel levels of short vectors, where a lower floor can land on the same level.
[[nodiscard]] double interquartile_mean(std::vector<double>& v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  const std::size_t lo = n >= 4 ? n / 4 : 0, hi = n >= 4 ? n - n / 4 : n;
  double sum = 0.0;
  for (std::size_t i = lo; i < hi; ++i) sum += v[i];
  return sum / static_cast<double>(hi - lo);
}

/// kPlanar's reference from one frame: the PANIC band's second-highest patch value. The near
/// floor is the last the edge reaches, and an edge only shortens vectors, so the upper values
/// are the floor's own. The band's mean sinks as soon as an edge met at an angle covers one
/// or two of its patches (and with it the frame's own planar fit, a blend of both floors
/// while the vectors differ by less than the fit's inlier threshold, e.g. at 5 cm/s).
[[nodiscard]] double near_reference(const BandEvidence& panic_band) {
  std::array<double, kPatchesPerBand> v = panic_band.patch_step_m;
  std::sort(v.begin(), v.end());
  return v[kPatchesPerBand - 2];
}

/// The median of a band's patch values (zeros included).
[[nodiscard]] double median_patch(const BandEvidence& band) {
  std::array<double, kPatchesPerBand> v = band.patch_step_m;
  std::sort(v.begin(), v.end());
  return v[kPatchesPerBand / 2];
}

/// Quantises the patch values of `out` against the reference (<= 0 or NaN: from this frame's
/// PANIC band) and each band's baseline; sets patch_valid, valid_patches, valid.
void classify_patches(std::array<BandEvidence, kBands>& out, const PrecipiceParams& params, double reference_step_m,
                      const std::array<double, kBands>& baseline, bool planar) {
  double ref = reference_step_m;
  if (!(ref > 0.0)) ref = planar ? near_reference(out[kPanicBand]) : out[kPanicBand].mean_step_m;
  for (std::size_t b = 0; b < kBands; ++b) {
    auto& band = out[b];
    band.baseline_ratio = baseline[b];
    const double expected = ref * baseline[b];
    const double lo = params.patch_ratio * expected;
    const double hi = params.patch_upper_ratio * expected;
    band.valid_patches = 0;
    for (std::size_t p = 0; p < kPatches; ++p) {
      const double x = band.patch_step_m[p];
      band.patch_valid[p] = band.patch_vectors[p] > 0 && x > 0.0 && x >= lo && (x <= hi || !(expected > 0.0));
      if (band.patch_valid[p]) ++band.valid_patches;
    }
    band.valid = 2 * (kPatchesPerBand - band.valid_patches) <= kPatchesPerBand;
  }
}

/// kPlanar: each patch's value becomes the mean of its last n values (frames in which it had
/// vectors), n = floor(smooth_floor_m / step) in [1, 4]: at low speed quarter-pel rounding
/// alone spreads a far patch's value by about what a small step takes off; the rounding
/// changes from frame to frame, the floor over 2 cm does not. Bands' means follow.
void smooth_patches(PrecipiceState& s, std::array<BandEvidence, kBands>& ev, double step_m, const PrecipiceParams& params) {
  constexpr int kRing = static_cast<int>(std::tuple_size_v<decltype(s.rings.patch_ring)::value_type>);
  const int n = std::clamp(static_cast<int>(params.smooth_floor_m / std::max(step_m, 1e-6)), 1, kRing);
  const auto head = static_cast<std::size_t>(s.rings.patch_ring_head);
  for (std::size_t b = 0; b < kBands; ++b)
    for (std::size_t p = 0; p < kPatches; ++p) {
      s.rings.patch_ring[b * kPatches + p][head] = ev[b].patch_step_m[p];
      s.rings.patch_ring_n[b * kPatches + p][head] = ev[b].patch_vectors[p];
    }
  s.rings.patch_ring_head = (s.rings.patch_ring_head + 1) % kRing;
  s.rings.patch_ring_count = std::min(kRing, s.rings.patch_ring_count + 1);
  const int use = std::min(n, s.rings.patch_ring_count);
  for (std::size_t b = 0; b < kBands; ++b) {
    double band_sum = 0.0;
    for (std::size_t p = 0; p < kPatches; ++p) {
      double sum = 0.0;
      int frames = 0, vectors = 0;
      for (int i = 1; i <= use; ++i) {
        const auto k = static_cast<std::size_t>((s.rings.patch_ring_head - i + kRing) % kRing);
        const int nv = s.rings.patch_ring_n[b * kPatches + p][k];
        if (nv <= 0) continue;
        sum += s.rings.patch_ring[b * kPatches + p][k];
        ++frames;
        vectors += nv;
      }
      // A patch without vectors now stays empty: paper or a void must not be averaged away.
      if (ev[b].patch_vectors[p] > 0 && frames > 0) {
        ev[b].patch_step_m[p] = sum / frames;
        ev[b].patch_vectors[p] = vectors;
      }
      band_sum += ev[b].patch_step_m[p];
    }
    ev[b].mean_step_m = band_sum / static_cast<double>(kPatches);
  }
}

/// Least-squares line through (0, y0), (1, y1), ... (Eq 6.1-6.2).
[[nodiscard]] TrendLine fit_line(const double* ys, int n) noexcept {
  TrendLine line;
  line.count = n;
  if (n <= 0) return line;
  double sx = 0.0, sxx = 0.0, sy = 0.0, sxy = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = i;
    sx += x;
    sxx += x * x;
    sy += ys[i];
    sxy += x * ys[i];
  }
  const double l = n;
  const double det = l * sxx - sx * sx;  // A11 A22 - A12 A21
  if (n >= 2 && det > 0.0) line.slope_m_per_frame = (l * sxy - sx * sy) / det;
  line.intercept_m = (sy - line.slope_m_per_frame * sx) / l;
  return line;
}

[[nodiscard]] CliffState state_of(bool watching, bool warning, bool panic) noexcept {
  if (panic) return CliffState::kPanic;
  if (warning) return CliffState::kWarning;
  if (watching) return CliffState::kWatching;
  return CliffState::kClear;
}

/// Median of the trusted reference ring (0 when empty).
[[nodiscard]] double held_reference(const PrecipiceState& s) {
  if (s.rings.trusted_count <= 0) return 0.0;
  std::vector<double> v(s.rings.trusted_reference_m.begin(), s.rings.trusted_reference_m.begin() + s.rings.trusted_count);
  std::sort(v.begin(), v.end());
  const auto n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// Component-wise median of the trusted steps (kPlanar's held motion; zero when empty).
[[nodiscard]] Pose2 held_step(const PrecipiceState& s) {
  if (s.rings.trusted_count <= 0) return {};
  const auto med = [&](auto get) {
    std::vector<double> v;
    for (int i = 0; i < s.rings.trusted_count; ++i) v.push_back(get(s.rings.trusted_step[static_cast<std::size_t>(i)]));
    std::sort(v.begin(), v.end());
    const auto n = v.size();
    return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  };
  return {med([](const Pose2& p) { return p.x_m; }), med([](const Pose2& p) { return p.y_m; }),
          med([](const Pose2& p) { return p.yaw_rad; })};
}

void push_trusted(PrecipiceState& s, double value, const Pose2& step = {}) noexcept {
  const int cap = static_cast<int>(s.rings.trusted_reference_m.size());
  s.rings.trusted_step[static_cast<std::size_t>(s.rings.trusted_head)] = step;
  s.rings.trusted_reference_m[static_cast<std::size_t>(s.rings.trusted_head)] = value;
  s.rings.trusted_head = (s.rings.trusted_head + 1) % cap;
  s.rings.trusted_count = std::min(cap, s.rings.trusted_count + 1);
}

/// The band's baseline relative value: median of its trusted ring, clamped to [lo, 1].
[[nodiscard]] double band_baseline(const PrecipiceState& s, std::size_t b, double lo) {
  const int n = s.rings.baseline_count[b];
  if (n <= 0) return 1.0;
  std::vector<double> v(s.rings.baseline_ring[b].begin(), s.rings.baseline_ring[b].begin() + n);
  std::sort(v.begin(), v.end());
  const auto k = v.size();
  const double med = k % 2 == 1 ? v[k / 2] : 0.5 * (v[k / 2 - 1] + v[k / 2]);
  return std::clamp(med, lo, 1.0);
}

void push_baseline(PrecipiceState& s, std::size_t b, double value) noexcept {
  const int cap = static_cast<int>(s.rings.baseline_ring[b].size());
  s.rings.baseline_ring[b][static_cast<std::size_t>(s.rings.baseline_head[b])] = value;
  s.rings.baseline_head[b] = (s.rings.baseline_head[b] + 1) % cap;
  s.rings.baseline_count[b] = std::min(cap, s.rings.baseline_count[b] + 1);
}

void forget_motion(PrecipiceState& s) noexcept {
  s.rings.patch_ring_count = 0;
  s.rings.baseline_count = {};
  s.rings.baseline_head = {};
  s.rings.trusted_count = 0;
  s.rings.trusted_head = 0;
  s.rings.history_count = 0;
  s.rings.history_head = 0;
}

/// The largest time between two fields that is not a gap, s (infinity: unchecked).
double max_gap_s(const PrecipiceParams& params, const PrecipiceContext& context) noexcept {
  double gap = params.max_frame_interval_s;
  if (std::isfinite(context.frame_period_s) && context.frame_period_s > 0.0)
    gap = std::min(gap, params.max_frame_gap_frames * context.frame_period_s);
  return gap;
}

}  // namespace

std::string_view to_string(CliffState state) noexcept {
  switch (state) {
    case CliffState::kClear: return "CLEAR";
    case CliffState::kWatching: return "WATCHING";
    case CliffState::kWarning: return "WARNING";
    case CliffState::kPanic: return "PANIC";
  }
  return "?";
}

std::string_view to_string(DangerReason reason) noexcept {
  switch (reason) {
    case DangerReason::kNone: return "none";
    case DangerReason::kEdge: return "edge";
    case DangerReason::kTooFewVectors: return "too few vectors";
    case DangerReason::kStaleFrame: return "stale frame";
    case DangerReason::kFrameGap: return "frame gap";
    case DangerReason::kNoData: return "no data";
    case DangerReason::kMotionMismatch: return "motion mismatch";
    case DangerReason::kViewLost: return "view lost";
  }
  return "?";
}

std::string_view to_string(PrecipiceMethod method) noexcept {
  switch (method) {
    case PrecipiceMethod::kThesis: return "thesis";
    case PrecipiceMethod::kHeldReference: return "held-reference";
    case PrecipiceMethod::kSlope: return "slope";
    case PrecipiceMethod::kPlanar: return "planar";
  }
  return "?";
}

PrecipiceParams PrecipiceParams::thesis() {
  PrecipiceParams p;
  p.method = PrecipiceMethod::kThesis;
  p.filter = RobustFilter::kMean;
  p.patch_ratio = 0.5;
  p.persistence_frames = 3;
  p.recovery_frames = 3;
  p.trend_frames = 10;
  p.patch_upper_ratio = std::numeric_limits<double>::infinity();
  p.min_baseline_ratio = 1.0;
  return p;
}

PrecipiceParams PrecipiceParams::planar() {
  PrecipiceParams p;
  p.method = PrecipiceMethod::kPlanar;
  p.recovery_floor_m = 0.03;  // a slow approach must not clear its watch in a few frames (docs/decisions.md)
  return p;
}

PrecipiceParams PrecipiceParams::slope() {
  PrecipiceParams p = thesis();
  p.method = PrecipiceMethod::kSlope;
  return p;
}

void PrecipiceParams::validate() const {
  auto fail = [](const char* field, const std::string& expected, const std::string& got) {
    throw ConfigError(fmt::format("precipice parameter {}: expected {}, got {}", field, expected, got));
  };
  if (method != PrecipiceMethod::kThesis && method != PrecipiceMethod::kHeldReference &&
      method != PrecipiceMethod::kSlope && method != PrecipiceMethod::kPlanar)
    fail("method", "thesis, held-reference, slope or planar", std::to_string(static_cast<int>(method)));
  if (filter != RobustFilter::kMean && filter != RobustFilter::kMedian)
    fail("filter", "mean or median", std::to_string(static_cast<int>(filter)));
  if (!(patch_ratio > 0.0 && patch_ratio <= 1.0)) fail("patch_ratio", "a value in (0, 1]", fmt::format("{}", patch_ratio));
  if (!(patch_upper_ratio >= 1.0))
    fail("patch_upper_ratio", "a value >= 1 (infinity disables)", fmt::format("{}", patch_upper_ratio));
  if (!(speedup_ratio >= 1.0))
    fail("speedup_ratio", "a value >= 1 (infinity disables)", fmt::format("{}", speedup_ratio));
  if (!(min_baseline_ratio > 0.0 && min_baseline_ratio <= 1.0))
    fail("min_baseline_ratio", "a value in (0, 1]", fmt::format("{}", min_baseline_ratio));
  if (persistence_frames < 1) fail("persistence_frames", ">= 1", std::to_string(persistence_frames));
  if (recovery_frames < 1) fail("recovery_frames", ">= 1", std::to_string(recovery_frames));
  if (trend_frames < 2 || trend_frames > 64) fail("trend_frames", "2..64", std::to_string(trend_frames));
  if (!(slope_threshold_per_frame > 0.0) || !std::isfinite(slope_threshold_per_frame))
    fail("slope_threshold_per_frame", "a finite value > 0", fmt::format("{}", slope_threshold_per_frame));
  if (min_vectors < 0) fail("min_vectors", ">= 0", std::to_string(min_vectors));
  if (max_skipped_frames < 0) fail("max_skipped_frames", ">= 0", std::to_string(max_skipped_frames));
  if (!(max_frame_interval_s > 0.0))
    fail("max_frame_interval_s", "> 0 s (infinity disables)", fmt::format("{}", max_frame_interval_s));
  if (max_frame_gap_frames < 1) fail("max_frame_gap_frames", ">= 1", std::to_string(max_frame_gap_frames));
  if (!(max_frame_age_s > 0.0)) fail("max_frame_age_s", "> 0 s (infinity disables)", fmt::format("{}", max_frame_age_s));
  if (max_blind_frames < 0) fail("max_blind_frames", ">= 0", std::to_string(max_blind_frames));
  if (forward_hold_frames < 0) fail("forward_hold_frames", ">= 0", std::to_string(forward_hold_frames));
  if (max_mismatch_frames < 0) fail("max_mismatch_frames", ">= 0", std::to_string(max_mismatch_frames));
  if (!(min_forward_step_m > 0.0) || !std::isfinite(min_forward_step_m))
    fail("min_forward_step_m", "a finite value > 0 m", fmt::format("{}", min_forward_step_m));
  if (!(max_decel_m_s2 > 0.0)) fail("max_decel_m_s2", "a value > 0 m/s^2", fmt::format("{}", max_decel_m_s2));
  if (!(recovery_floor_m >= 0.0) || !std::isfinite(recovery_floor_m))
    fail("recovery_floor_m", "a finite value >= 0 m", fmt::format("{}", recovery_floor_m));
  if (!(smooth_floor_m >= 0.0) || !std::isfinite(smooth_floor_m))
    fail("smooth_floor_m", "a finite value >= 0 m", fmt::format("{}", smooth_floor_m));
  if (!(path_change_speed_ratio > 0.0 && path_change_speed_ratio <= 1.0))
    fail("path_change_speed_ratio", "a value in (0, 1]", fmt::format("{}", path_change_speed_ratio));
}

PrecipiceLayout PrecipiceLayout::for_frame(int width_px, int height_px) {
  if (width_px <= 0 || height_px <= 0)
    throw ConfigError(fmt::format("precipice layout: frame size {}x{} px is not positive", width_px, height_px));
  PrecipiceLayout l;
  l.width_px = width_px;
  l.height_px = height_px;
  l.mb_cols = (width_px + kMbSize - 1) / kMbSize;
  l.mb_rows = (height_px + kMbSize - 1) / kMbSize;
  const int n = std::min(l.mb_rows, static_cast<int>(std::lround(8.0 * height_px / 240.0)));
  if (l.mb_cols < kPatchesPerBand || n < kPrecipiceBands)
    throw ConfigError(fmt::format("precipice layout: frame {}x{} px is too small (needs >= {} macroblock columns and "
                                  ">= {} active macroblock rows)",
                                  width_px, height_px, kPatchesPerBand, kPrecipiceBands));
  const int outer = (3 * n) / 8 > 0 ? (3 * n) / 8 : 1;
  const std::array<int, kBands> rows{outer, outer, n - 2 * outer};
  int row = l.mb_rows - n;
  for (std::size_t b = 0; b < kBands; ++b) {
    for (std::size_t p = 0; p < kPatches; ++p) {
      const int pi = static_cast<int>(p);
      l.bands[b][p] = MbRect{pi * l.mb_cols / kPatchesPerBand, (pi + 1) * l.mb_cols / kPatchesPerBand, row,
                             row + rows[b]};
    }
    row += rows[b];
  }
  return l;
}

bool PrecipiceLayout::locate(int col, int row, int& band, int& patch) const noexcept {
  for (std::size_t b = 0; b < kBands; ++b) {
    const auto& first = bands[b][0];
    if (row < first.row_begin || row >= first.row_end) continue;
    for (std::size_t p = 0; p < kPatches; ++p)
      if (bands[b][p].contains(col, row)) {
        band = static_cast<int>(b);
        patch = static_cast<int>(p);
        return true;
      }
  }
  return false;
}

std::array<BandEvidence, kPrecipiceBands> evaluate_bands(const MotionField& field, const LookupTable& lut,
                                                         const PrecipiceParams& params, double reference_step_m,
                                                         const std::array<double, kPrecipiceBands>& baseline,
                                                         const std::optional<Pose2>& predicted) {
  if (!field.empty() && (field.width_px() != lut.width_px() || field.height_px() != lut.height_px()))
    throw ConfigError(fmt::format("precipice: field is {}x{} px but the camera setup is {}x{} px", field.width_px(),
                                  field.height_px(), lut.width_px(), lut.height_px()));
  const PrecipiceLayout layout = PrecipiceLayout::for_frame(lut.width_px(), lut.height_px());
  std::array<std::vector<double>, kBands * kPatches> values;
  // kPlanar: q_prev = R(yaw) q_cur + t predicts where each floor point was (planar.hpp).
  const double cy = predicted ? std::cos(predicted->yaw_rad) : 1.0;
  const double sy = predicted ? std::sin(predicted->yaw_rad) : 0.0;
  const auto predict = [&](const Eigen::Vector2d& q) {
    return Eigen::Vector2d(cy * q.x() - sy * q.y() + predicted->x_m - q.x(), sy * q.x() + cy * q.y() + predicted->y_m - q.y());
  };
  // A floor H lower, seen from height h through the flat-floor table, shows the predicted
  // motion minus (1 - h/(h+H)) x d_c, the motion of the camera's foot point, for any (v, w);
  // so the share of d_c seen measures the floor's height and the rotation cancels.
  Eigen::Vector2d d_c = Eigen::Vector2d::Zero();
  if (predicted) d_c = predict(Eigen::Vector2d(lut.geometry().offset_m, 0.0));
  const double d_c2 = d_c.squaredNorm();
  for (const BlockVector& bv : field.vectors()) {
    if (bv.direction() != RefDirection::kPast || bv.is_zero()) continue;
    const int col = std::clamp(static_cast<int>(bv.dst_x) / kMbSize, 0, layout.mb_cols - 1);
    const int row = std::clamp(static_cast<int>(bv.dst_y) / kMbSize, 0, layout.mb_rows - 1);
    int band = 0, patch = 0;
    if (!layout.locate(col, row, band, patch)) continue;
    auto& patch_values = values[static_cast<std::size_t>(band) * kPatches + static_cast<std::size_t>(patch)];
    if (predicted) {
      const auto q_cur = lut.floor_point_robot(Eigen::Vector2d(bv.dst_x, bv.dst_y));
      const auto q_prev = lut.floor_point_robot(bv.reference_px());
      if (!q_cur || !q_prev) continue;
      if (!(d_c2 > 1e-12)) continue;  // the camera does not move: no evidence
      const Eigen::Vector2d deficit = predict(*q_cur) - (*q_prev - *q_cur);
      // In the step's forward metres, so that every patch of a flat floor reads forward_m.
      patch_values.push_back((1.0 - deficit.dot(d_c) / d_c2) * predicted->x_m);
    } else {
      const auto y_cur = lut.distance_m(static_cast<double>(bv.dst_y));
      const auto y_ref = lut.distance_m(bv.reference_px().y());
      if (!y_cur || !y_ref) continue;
      patch_values.push_back(*y_ref - *y_cur);
    }
  }
  std::array<BandEvidence, kBands> out{};
  for (std::size_t b = 0; b < kBands; ++b) {
    double sum = 0.0;
    for (std::size_t p = 0; p < kPatches; ++p) {
      auto& v = values[b * kPatches + p];
      out[b].patch_vectors[p] = static_cast<int>(v.size());
      out[b].patch_step_m[p] = v.empty() ? 0.0 : predicted && params.filter == RobustFilter::kMedian
                                                        ? interquartile_mean(v)
                                                        : detail::filter_in_place(v, params.filter);
      sum += out[b].patch_step_m[p];
    }
    out[b].mean_step_m = sum / static_cast<double>(kPatches);
  }
  classify_patches(out, params, reference_step_m, baseline, predicted.has_value());
  return out;
}

namespace {

/// What a frame says about forward motion (the belief the detector judges under).
struct ForwardBelief {
  bool has_info = false;     ///< the field carries motion (not an I-frame, not empty)
  bool own_forward = false;  ///< the frame's own step shows forward motion
  bool forward = false;      ///< judged as forward (commanded, measured or believed)
  bool view_lost = false;    ///< kPlanar: believed forward, the measured motion not to be trusted
};

/// kPlanar: the measured forward speed fell faster than the robot can brake (to nothing, or
/// to a fraction: paper filling the view pulls the frame's own fit to zero within a frame).
[[nodiscard]] bool abrupt_slowdown(const PrecipiceState& state, const MotionField& field, const OdometryStep& step,
                                   const PrecipiceParams& params, const PrecipiceContext& context) {
  double period = context.frame_period_s;
  if (!(std::isfinite(period) && period > 0.0)) period = std::max(field.time_s() - state.last_time_s, 1e-3);
  const double v_last = state.last_forward_step_m / period;
  const double v_now = step.status == StepStatus::kOk ? std::max(step.forward_m, 0.0) / period : 0.0;
  const double since_s = std::max(field.time_s() - state.last_forward_time_s, period);
  return v_last - v_now > params.max_decel_m_s2 * since_s;
}

/// Forward belief: commanded, measured forward, or a recent forward belief outliving the
/// measurement (a field that empties while driving forward is suspicious, not a stop).
[[nodiscard]] ForwardBelief forward_belief(const PrecipiceState& state, const MotionField& field,
                                           const OdometryStep& step, const PrecipiceParams& params,
                                           const PrecipiceContext& context) {
  const PrecipiceReport& prev = state.last;
  const bool planar = params.method == PrecipiceMethod::kPlanar;
  ForwardBelief b;
  b.has_info = step.status != StepStatus::kIntraFrame && field.type() != PictureType::kI;
  // kPlanar: any step with a forward component; else the FORWARD class.
  b.own_forward = planar ? b.has_info && step.status == StepStatus::kOk && step.forward_m >= params.min_forward_step_m
                         : step.motion == MotionClass::kForward;
  const bool was_forward = state.started && state.believed_forward;
  if (!b.has_info) {
    b.forward = context.commanded_forward || was_forward;
  } else if (planar) {
    // A stop only if the robot could have braked so fast and the far view was not emptying;
    // once lost, the view is trusted again when it shows forward motion braking can explain.
    const bool abrupt = was_forward && abrupt_slowdown(state, field, step, params, context);
    const bool emptying = prev.watching || prev.warning;
    b.view_lost = was_forward && (abrupt || (state.view_lost && !b.own_forward) || (!b.own_forward && emptying));
    b.forward = context.commanded_forward || b.own_forward || b.view_lost;
  } else {
    b.forward = context.commanded_forward || b.own_forward ||
                (step.motion == MotionClass::kStop && was_forward && state.stop_frames < params.forward_hold_frames);
  }
  return b;
}

/// Fail-safe checks that do not need the field's content: a stale frame or a gap while forward.
[[nodiscard]] DangerReason timing_failure(const PrecipiceState& state, const MotionField& field,
                                          const PrecipiceParams& params, const PrecipiceContext& context) {
  if (std::isfinite(context.frame_age_s) && context.frame_age_s > params.max_frame_age_s) return DangerReason::kStaleFrame;
  if (state.started) {
    const std::int64_t skipped = field.frame_index() - state.last_frame_index - 1;
    const double dt = field.time_s() - state.last_time_s;
    if (skipped > params.max_skipped_frames || skipped < 0 || dt > max_gap_s(params, context))
      return DangerReason::kFrameGap;
  }
  return DangerReason::kNone;
}

/// An I-frame or an empty field: repeat the previous judgement (Chapter VI).
[[nodiscard]] PrecipiceReport repeat_blind(PrecipiceState& state, const PrecipiceParams& params, bool forward,
                                           DangerReason& fail) {
  ++state.blind_frames;
  PrecipiceReport r = state.last;
  r.judged = false;
  r.forward = forward;
  if (!forward) r.panic = false;
  if (forward && fail == DangerReason::kNone && state.blind_frames > params.max_blind_frames) fail = DangerReason::kNoData;
  if (fail == DangerReason::kNone && !r.panic) {
    r.state = state_of(r.watching, r.warning, false);
    r.reason = r.state == CliffState::kClear ? DangerReason::kNone : DangerReason::kEdge;
  }
  return r;
}

/// The bands of one forward frame, measured against the reference it is judged by.
struct Measurement {
  std::array<BandEvidence, kBands> ev{};
  std::array<double, kBands> baseline{1.0, 1.0, 1.0};
  double ref = 0.0;                ///< the reference step the bands are relative to
  bool hold = false;               ///< judged against the held reference
  bool reanchored = false;         ///< a hold dropped for this frame's own motion
  std::optional<Pose2> own_motion; ///< kPlanar: this frame's rigid step, when trusted
  std::optional<Pose2> predicted;  ///< kPlanar: the motion the patches are judged against
};

/// Whether to judge against the held reference rather than this frame's own PANIC band.
[[nodiscard]] bool hold_reference(const PrecipiceState& state, const PrecipiceParams& params,
                                  const ForwardBelief& belief) {
  const PrecipiceReport& prev = state.last;
  const bool planar = params.method == PrecipiceMethod::kPlanar;
  if (!(params.method == PrecipiceMethod::kHeldReference || planar) || state.rings.trusted_count <= 0) return false;
  // kPlanar holds on a WARNING band invalid two frames running, not one: a single noisy frame
  // during a normal stop on glare held a stale, faster reference (docs/decisions.md).
  const bool warn_invalid = planar ? prev.bands[kWarn].invalid_run >= 2 : !prev.bands[kWarn].valid;
  return prev.warning || prev.watching || warn_invalid || (planar && (!belief.own_forward || belief.view_lost));
}

/// Speed-up or path change: an edge only shortens or removes the near bands' vectors, so a
/// PANIC band well above the held reference (the robot accelerating), or kPlanar bands all
/// agreeing with the frame's own motion at nearly the held speed (an S-curve), drop the hold.
void reanchor(Measurement& m, const MotionField& field, const LookupTable& lut, const PrecipiceParams& params) {
  const bool planar = params.method == PrecipiceMethod::kPlanar;
  if (!m.hold || (planar && !m.own_motion)) return;
  const double ref_in = m.ref;
  const bool faster =
      (planar ? near_reference(m.ev[kPanicBand]) : m.ev[kPanicBand].mean_step_m) > params.speedup_ratio * ref_in;
  const bool turned = planar && m.own_motion->x_m >= params.path_change_speed_ratio * m.predicted->x_m;
  if (!faster && !turned) return;
  auto now = evaluate_bands(field, lut, params, std::numeric_limits<double>::quiet_NaN(), m.baseline, m.own_motion);
  int invalid = 0;  // a path change leaves at most one patch invalid, an edge more
  for (const auto& b : now) invalid += kPatchesPerBand - b.valid_patches;
  if (now[kWarn].valid && now[kPanicBand].valid && (faster || invalid <= 1)) {
    m.ev = now;
    m.hold = false;
    m.reanchored = true;
    m.predicted = m.own_motion;
  }
}

/// Evaluates the bands of a forward frame against the held or its own reference.
[[nodiscard]] Measurement measure(PrecipiceState& state, const MotionField& field, const OdometryStep& step,
                                  const LookupTable& lut, const PrecipiceParams& params, const ForwardBelief& belief) {
  const bool planar = params.method == PrecipiceMethod::kPlanar;
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  Measurement m;
  m.hold = hold_reference(state, params, belief);
  m.ref = m.hold ? held_reference(state) : kNaN;
  if (params.method == PrecipiceMethod::kHeldReference || planar)
    for (const std::size_t b : {kWatch, kWarn}) m.baseline[b] = band_baseline(state, b, params.min_baseline_ratio);
  if (planar) {
    if (belief.own_forward && !belief.view_lost) m.own_motion = Pose2{step.forward_m, step.lateral_m, step.yaw_rad};
    if (m.hold) m.predicted = held_step(state);
    else if (m.own_motion) m.predicted = m.own_motion;
    else m.predicted = Pose2{std::max(state.last_forward_step_m, params.min_forward_step_m), 0.0, 0.0};
    if (!(m.predicted->x_m > 0.0)) m.predicted->x_m = params.min_forward_step_m;  // a hold from a thesis step
  }
  m.ev = evaluate_bands(field, lut, params, m.ref, m.baseline, m.predicted);
  reanchor(m, field, lut, params);
  if (planar) {
    smooth_patches(state, m.ev, m.predicted->x_m, params);
    classify_patches(m.ev, params, m.hold ? m.ref : kNaN, m.baseline, true);
  }
  if (!m.hold) m.ref = planar ? near_reference(m.ev[kPanicBand]) : m.ev[kPanicBand].mean_step_m;
  return m;
}

/// Trend history (Eq 6.1-6.2) over the judged frames; kSlope invalidates falling bands.
void update_trends(PrecipiceState& state, std::array<BandEvidence, kBands>& ev, double ref,
                   const PrecipiceParams& params) {
  const int cap = params.trend_frames;
  if (state.rings.history_count > cap) state.rings.history_count = cap;
  for (std::size_t b = 0; b < kBands; ++b) {
    ev[b].relative_step = ref > 0.0 ? ev[b].mean_step_m / ref : 0.0;
    state.rings.history[b][static_cast<std::size_t>(state.rings.history_head % 64)] = ev[b].mean_step_m;
    state.rings.relative_history[b][static_cast<std::size_t>(state.rings.history_head % 64)] = ev[b].relative_step;
  }
  state.rings.history_head = (state.rings.history_head + 1) % 64;
  state.rings.history_count = std::min(cap, state.rings.history_count + 1);
  for (std::size_t b = 0; b < kBands; ++b) {
    std::array<double, 64> ys{};
    std::array<double, 64> rs{};
    for (int i = 0; i < state.rings.history_count; ++i) {
      const auto k = static_cast<std::size_t>(((state.rings.history_head - state.rings.history_count + i) % 64 + 64) % 64);
      ys[static_cast<std::size_t>(i)] = state.rings.history[b][k];
      rs[static_cast<std::size_t>(i)] = state.rings.relative_history[b][k];
    }
    ev[b].trend = fit_line(ys.data(), state.rings.history_count);
    ev[b].relative_slope_per_frame = fit_line(rs.data(), state.rings.history_count).slope_m_per_frame;
    if (params.method == PrecipiceMethod::kSlope && ev[b].trend.count >= cap &&
        ev[b].relative_slope_per_frame < -params.slope_threshold_per_frame)
      ev[b].valid = false;
  }
}

/// State machine (§5): runs, flags and recovery; PANIC every frame while WARNING holds and
/// the PANIC band is mostly invalid.
void advance_flags(const PrecipiceReport& prev, std::array<BandEvidence, kBands>& ev, const PrecipiceParams& params,
                   double step_m) {
  const bool planar = params.method == PrecipiceMethod::kPlanar;
  int recovery = params.recovery_frames;
  if (planar && params.recovery_floor_m > 0.0 && step_m > 0.0)
    recovery = std::max(recovery, static_cast<int>(std::min(std::ceil(params.recovery_floor_m / step_m),
                                                            2.0 * params.recovery_frames)));
  for (std::size_t b = 0; b < kBands; ++b) {
    // kPlanar: a frame with two invalid patches neither ends an invalid run nor counts toward
    // clearing a flag: an edge met at an angle at low speed covers two or three of the five
    // patches and the count flickers between them; noise seldom costs two.
    const bool clear = planar ? ev[b].valid_patches >= kPatchesPerBand - 1 : ev[b].valid;
    ev[b].invalid_run = !ev[b].valid ? prev.bands[b].invalid_run + 1 : clear ? 0 : prev.bands[b].invalid_run;
    ev[b].valid_run = clear ? prev.bands[b].valid_run + 1 : 0;
    ev[b].flagged = prev.bands[b].flagged;
  }
  auto& watch = ev[kWatch];
  auto& warn = ev[kWarn];
  auto& pan = ev[kPanicBand];
  if (!watch.flagged && watch.invalid_run >= params.persistence_frames) watch.flagged = true;
  else if (watch.flagged && watch.valid_run >= recovery) watch.flagged = false;
  // kPlanar also raises WARNING on its own band after twice the persistence: the far band
  // reads a small drop too little at shallow incidence, and a band this close invalid for
  // 6 frames is no noise.
  const bool warn_alone = planar && warn.invalid_run >= 2 * params.persistence_frames;
  if (!warn.flagged && warn.invalid_run >= params.persistence_frames && (watch.flagged || warn_alone))
    warn.flagged = true;
  else if (warn.flagged && warn.valid_run >= recovery) warn.flagged = false;
  pan.flagged = warn.flagged && 2 * pan.valid_patches < kPatchesPerBand;
}

/// Learns the trusted reference and the band baselines from a judged frame.
void learn_references(PrecipiceState& state, const Measurement& m, const Pose2& predicted_step,
                      const PrecipiceParams& params) {
  const bool planar = params.method == PrecipiceMethod::kPlanar;
  const auto& watch = m.ev[kWatch];
  const auto& warn = m.ev[kWarn];
  const auto& pan = m.ev[kPanicBand];
  // Trusted reference: both near bands valid, WARNING not raised. kPlanar trusts no frame
  // judged against a held reference: the edge is in view and the frame's own step already
  // blends the lower floor, and the next frame would re-anchor to it.
  const double trusted_value = planar ? near_reference(pan) : pan.mean_step_m;
  if (warn.valid && pan.valid && !warn.flagged && trusted_value > 0.0 && !(planar && m.hold))
    push_trusted(state, trusted_value, m.own_motion ? *m.own_motion : predicted_step);
  if (!(params.method == PrecipiceMethod::kHeldReference || planar)) return;
  // Baselines learn only on a quiet floor (no flag, both far bands valid) and only from values
  // close to the current baseline, so an edge's gradual drop is not learned. kPlanar asks every
  // patch of both far bands to be valid: an edge met slowly first costs one or two patches.
  const bool quiet = !watch.flagged && !warn.flagged && watch.valid && warn.valid &&
                     (!planar || (watch.valid_patches == kPatchesPerBand && warn.valid_patches == kPatchesPerBand));
  for (const std::size_t b : {kWatch, kWarn}) {
    // kPlanar learns the band's median patch, and may rise by any amount: an edge met at an
    // angle lowers one or two patches a little at a time (the mean followed it down), while a
    // start from rest reads low at first and must not lock the baseline there.
    const double rel = planar ? (m.ref > 0.0 ? median_patch(m.ev[b]) / m.ref : 0.0) : m.ev[b].relative_step;
    const double base = band_baseline(state, b, params.min_baseline_ratio);
    const bool warmup = state.rings.baseline_count[b] < 3;
    const bool near_base = planar ? rel - base >= -0.06 : std::abs(rel - base) <= 0.06;
    if (rel >= params.min_baseline_ratio && (warmup || (quiet && near_base))) push_baseline(state, b, rel);
  }
}

/// Evidence only: the state machine does not advance on a frame it cannot judge.
void carry_state(const PrecipiceReport& prev, std::array<BandEvidence, kBands>& ev) {
  for (std::size_t b = 0; b < kBands; ++b) {
    ev[b].trend = prev.bands[b].trend;
    ev[b].relative_slope_per_frame = prev.bands[b].relative_slope_per_frame;
    ev[b].invalid_run = prev.bands[b].invalid_run;
    ev[b].valid_run = prev.bands[b].valid_run;
    ev[b].flagged = prev.bands[b].flagged;
  }
}

/// Judges a forward frame with content: measures the bands, then advances the state machine
/// unless a fail-safe reason already decides the frame.
void judge_forward(PrecipiceState& state, PrecipiceReport& r, const MotionField& field, const OdometryStep& step,
                   const LookupTable& lut, const PrecipiceParams& params, const PrecipiceContext& context,
                   const ForwardBelief& belief, DangerReason& fail) {
  const PrecipiceReport& prev = state.last;
  const bool planar = params.method == PrecipiceMethod::kPlanar;
  const bool mismatch = context.commanded_forward &&
                        (planar ? step.status == StepStatus::kOk && !belief.own_forward
                                : step.motion != MotionClass::kForward && step.motion != MotionClass::kStop);
  state.mismatch_frames = mismatch ? state.mismatch_frames + 1 : 0;
  if (fail == DangerReason::kNone && belief.view_lost) fail = DangerReason::kViewLost;
  if (fail == DangerReason::kNone && state.mismatch_frames > params.max_mismatch_frames)
    fail = DangerReason::kMotionMismatch;
  Measurement m = measure(state, field, step, lut, params, belief);
  if (m.predicted) r.predicted_step = *m.predicted;
  r.reference_step_m = m.ref;
  r.reference_held = m.hold;
  r.reference_reanchored = m.reanchored;
  r.band_vectors = 0;
  for (const auto& b : m.ev)
    for (const int n : b.patch_vectors) r.band_vectors += n;
  if (fail == DangerReason::kNone && r.band_vectors < params.min_vectors) fail = DangerReason::kTooFewVectors;
  if (fail != DangerReason::kNone) {
    carry_state(prev, m.ev);
    r.bands = m.ev;
    r.panic = false;
    return;
  }
  update_trends(state, m.ev, m.ref, params);
  advance_flags(prev, m.ev, params, m.predicted ? m.predicted->x_m : 0.0);
  r.bands = m.ev;
  r.watching = m.ev[kWatch].flagged;
  r.warning = m.ev[kWarn].flagged;
  r.panic = m.ev[kPanicBand].flagged;
  r.judged = true;
  learn_references(state, m, r.predicted_step, params);
}

/// A frame with content: judged when forward, else reported with PANIC off.
[[nodiscard]] PrecipiceReport judge(PrecipiceState& state, const MotionField& field, const OdometryStep& step,
                                    const LookupTable& lut, const PrecipiceParams& params,
                                    const PrecipiceContext& context, const ForwardBelief& belief, DangerReason& fail) {
  const PrecipiceReport& prev = state.last;
  state.blind_frames = 0;
  PrecipiceReport r;
  r.bands = prev.bands;  // runs and flags carry over
  r.watching = prev.watching;
  r.warning = prev.warning;
  r.forward = belief.forward;
  r.odometry_step_m = step.forward_m;
  if (!belief.forward) state.mismatch_frames = 0;
  if (belief.own_forward) {
    state.stop_frames = 0;
  } else {
    ++state.stop_frames;
    if (!belief.forward && state.stop_frames >= params.recovery_frames) forget_motion(state);
  }
  if (belief.forward) {
    judge_forward(state, r, field, step, lut, params, context, belief, fail);
  } else {
    r.panic = false;  // PANIC only while forward; WATCHING/WARNING stay as they were
    state.rings.patch_ring_count = 0;  // smoothing spans consecutive judged frames only
    r.bands[kPanicBand].flagged = false;
  }
  r.state = state_of(r.watching, r.warning, r.panic);
  r.reason = r.state == CliffState::kClear ? DangerReason::kNone : DangerReason::kEdge;
  return r;
}

}  // namespace

PrecipiceReport precipice_step(PrecipiceState& state, const MotionField& field, const OdometryStep& step,
                               const LookupTable& lut, const PrecipiceParams& params,
                               const PrecipiceContext& context) {
  if (!field.empty() && (field.width_px() != lut.width_px() || field.height_px() != lut.height_px()))
    throw ConfigError(fmt::format("precipice: field is {}x{} px but the camera setup is {}x{} px", field.width_px(),
                                  field.height_px(), lut.width_px(), lut.height_px()));
  const ForwardBelief belief = forward_belief(state, field, step, params, context);
  DangerReason fail = belief.forward ? timing_failure(state, field, params, context) : DangerReason::kNone;
  PrecipiceReport r = belief.has_info ? judge(state, field, step, lut, params, context, belief, fail)
                                      : repeat_blind(state, params, belief.forward, fail);
  if (fail != DangerReason::kNone) {
    r.panic = true;
    r.state = CliffState::kPanic;
    r.reason = fail;
  }
  r.frame_index = field.frame_index();
  r.time_s = field.time_s();
  if (params.method == PrecipiceMethod::kPlanar && belief.has_info) {
    if (belief.own_forward && !belief.view_lost) {
      state.last_forward_step_m = step.forward_m;
      state.last_forward_time_s = field.time_s();
    }
    state.view_lost = belief.view_lost;
  }
  state.started = true;
  state.believed_forward = belief.forward;
  state.last_frame_index = field.frame_index();
  state.last_time_s = field.time_s();
  state.last = r;
  return r;
}

double precipice_overdue_at_s(const PrecipiceState& state, const PrecipiceParams& params,
                              const PrecipiceContext& context) noexcept {
  if (!state.started) return std::numeric_limits<double>::infinity();
  return state.last_time_s + max_gap_s(params, context);
}

std::optional<PrecipiceReport> precipice_overdue(const PrecipiceState& state, double now_s,
                                                 const PrecipiceParams& params, const PrecipiceContext& context) {
  if (!(now_s > precipice_overdue_at_s(state, params, context))) return std::nullopt;
  if (!state.believed_forward && !context.commanded_forward) return std::nullopt;
  PrecipiceReport r = state.last;
  r.time_s = now_s;
  r.judged = false;
  r.forward = true;
  r.panic = true;
  r.state = CliffState::kPanic;
  r.reason = DangerReason::kFrameGap;
  return r;
}

PrecipiceDetector::PrecipiceDetector(const CameraSetup& setup, const PrecipiceParams& params)
    : PrecipiceDetector(setup, LookupTable(setup.ideal()), params) {}

PrecipiceDetector::PrecipiceDetector(const LookupTable& lut, const PrecipiceParams& params)
    : PrecipiceDetector(lut.setup(), lut, params) {}

PrecipiceDetector::PrecipiceDetector(const CameraSetup& setup, const LookupTable& lut, const PrecipiceParams& params)
    : rectifier_(setup), lut_(lut), params_(params),
      layout_(PrecipiceLayout::for_frame(lut.width_px(), lut.height_px())) {
  params_.validate();
  if (!(setup.ideal() == lut.setup()))
    throw ConfigError("precipice detection: the lookup table is not the one of the camera setup's ideal camera");
  // An edge must be seen ahead before the robot reaches it.
  if (!(lut_.geometry().bottom_distance_m > 0.0))
    throw ConfigError(
        "precipice detection: the bottom image row looks behind the camera (a camera looking straight down sees an "
        "edge only once the robot is over it); mount the camera looking ahead");
}

const PrecipiceReport& PrecipiceDetector::update(const MotionField& field, const OdometryStep& step,
                                                 const PrecipiceContext& context) {
  report_ = precipice_step(state_, rectifier_.apply(field), step, lut_, params_, context);
  return report_;
}

void PrecipiceDetector::reset() noexcept {
  state_ = PrecipiceState{};
  report_ = PrecipiceReport{};
}

}  // namespace mvnav
