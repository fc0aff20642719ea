#pragma once
/// @file precipice.hpp  Precipice (floor edge) detection from encoder motion vectors: the
/// thesis method (§5 "Approach to Precipice Detection", Fig 5.8; Chapter VI Eq 6.1-6.2;
/// Chapter VIII "Alternative Method"), ALGORITHMS.md §5, plus a stair-step extension.
///
/// Per frame, on the field the odometry classified (precipice_step()):
///  1. Layout (PrecipiceLayout): the lower 8 macroblock rows at 320x240 are cut into three
///     bands of 5 patches, WATCHING (top, 4x3 MBs), WARNING (middle, 4x3), PANIC (bottom, 4x2),
///     scaled with the frame size.
///  2. Patch value: the mean or median, over the patch's non-zero past-reference vectors, of
///     the floor step each vector implies through the flat-floor lookup table (Eq 5.1),
///     Y(v_ref) - Y(v_cur), m per frame. A patch without such vectors reads 0.
///  3. Quantise: a patch is valid (1) when it has vectors and its value is at least
///     patch_ratio x the reference step; a band is invalid when more than half of its
///     patches are 0 (invalid).
///  4. State machine: WATCHING when its band has been invalid for persistence_frames (3)
///     consecutive frames; WARNING likewise, but only raised while WATCHING is flagged;
///     PANIC, checked every frame, when WARNING is flagged and fewer than half of the PANIC
///     band's patches are valid. A flagged band clears after recovery_frames (3) consecutive
///     valid frames. PANIC does not need WATCHING to still be flagged (the trench case).
///     PANIC is raised only while the robot moves (or is commanded) FORWARD.
///
/// Methods (PrecipiceParams::method):
///  - kThesis: the reference step is the PANIC band's average value of the same frame and
///    patch_ratio is 0.5 (the thesis' "half of the average value of the bottom row"). It
///    sees texture ending (white paper, a dark void: patches without vectors) but not a
///    lower floor with texture: a floor H below the camera's floor, seen at height h, reads
///    h/(h+H) of the true step through the flat-floor table (0.63 for an 18 cm stair step at
///    h = 31 cm), far above one half, and once the edge reaches the PANIC band the reference
///    itself drops.
///  - kHeldReference (default): the same bands and state machine with three changes that
///    let it see a textured lower floor (a stair step) and keep seeing it:
///    1. a tighter patch_ratio, 0.85: a lower floor H down reads h/(h+H) of the step, below
///       0.85 for H > 5.5 cm at h = 31 cm, so 10 cm (0.76) and 18 cm (0.63) are seen;
///    2. a *held* reference: the median of the PANIC band's averages of the last 5 frames in
///       which the WARNING and PANIC bands were valid, used while WATCHING or WARNING is
///       flagged or the WARNING band was invalid in the previous frame. Otherwise the
///       reference would sink with the PANIC band once the edge reaches it, and the view
///       beyond a passed edge (all lower floor) would read "all clear";
///    3. per-band baselines (min_baseline_ratio) for the encoder's short-vector bias at low
///       speed, and an upper bound (patch_upper_ratio) against the random long vectors a
///       textureless surface gives under sensor noise.
///    4. a held reference is dropped (re-anchored to this frame's PANIC band) when the PANIC
///       band reads more than speedup_ratio x the held value and the WARNING and PANIC bands
///       are valid against this frame's own PANIC band: the robot has sped up (an edge only
///       shortens or removes the near bands' vectors). Without it, a hold taken during a
///       start from rest (one noisy WARNING frame suffices) lags the rising speed until every
///       patch reads above patch_upper_ratio x the held value: a false PANIC.
///    A robot that slows down while the reference is held reads as danger (fail-safe).
///    Chosen because it met the bench's target (bench_precipice.cpp; numbers in
///    tests/bench/results/precipice_full.txt) where the thesis rule misses the step and the
///    stairwell's textured lower floor, and the slope trigger adds nothing at 10 fps.
///  - kPlanar: kHeldReference driven by a rigid odometry step (OdometryStep::rigid, the
///    planar method's (v, w), to_odometry_step()), for any path with a forward component:
///    1. each vector's value is 1 - (predicted - observed floor displacement) . d_c / |d_c|^2,
///       times the step's forward_m, with the prediction q_prev = R(yaw) q_cur + t at its
///       floor point and d_c the predicted motion of the camera's foot point. A floor H
///       lower, seen from height h through the flat-floor table, shows exactly the predicted
///       motion minus (1 - h/(h+H)) d_c whatever (v, w) is, so a patch reads h/(h+H) x
///       forward_m there and forward_m on a flat floor, on straight runs, arcs and S-curves
///       alike (on an arc of radius 1 m the outer patches move 20 % more than the inner
///       ones, which the per-row LUT value of kHeldReference reads as an edge on one side,
///       and the thesis classifier calls the frame LEFT/RIGHT and judges nothing);
///    2. a frame is judged when the step's forward_m >= min_forward_step_m, whatever its
///       class: turns in place and reversing are reported but are no fall risk ahead;
///    3. while the reference is held, the prediction is the held motion (the median of the
///       trusted frames' steps), not the frame's own: once the edge fills most of the view
///       the frame's own fit follows the lower floor, or the still paper's zero vectors. The
///       reference of a frame is the PANIC band's second-highest patch (an edge only shortens
///       vectors), patch values are smoothed over smooth_floor_m of floor, baselines learn only
///       while every far patch is valid, no frame judged against a held reference is trusted,
///       WARNING may rise without WATCHING after 2 x persistence_frames, and a hold is dropped
///       for a path change (path_change_speed_ratio) or a speed-up;
///    4. loss of data after motion is danger, a stop is not: when a robot believed to move
///       forward stops showing forward motion (too few vectors, or a step below
///       min_forward_step_m), that is a stop only if the robot could have braked so fast
///       (the last forward speed fell by at most max_decel_m_s2 x the time since) *and* no
///       WATCHING/WARNING flag was raised (a view emptying from the far bands toward the
///       near ones: paper, a dark void, glare). Otherwise it is PANIC (kViewLost), held
///       until forward motion is measured again. A decelerating robot shrinks every band
///       together and passes through small steps first, so it reads as a stop.
///  - kSlope (Chapter VIII alternative): the thesis rule, plus a band is also invalid when
///    the least-squares slope (Eq 6.1-6.2) of its last trend_frames values *relative to the
///    reference step* (band average / reference, per frame) is below
///    -slope_threshold_per_frame. The relative value makes the trigger blind to the robot's
///    own speed changes, which move every band alike (a plain slope of the band values
///    fires on every deceleration).
///
/// Fail-safe: while the robot is (commanded) forward, a frame the detector cannot judge is
/// danger (PANIC with the reason): too few vectors in the bands, a stale frame (the caller
/// passes its age), a gap in frame indices or time, too many frames in a row without
/// vectors (I-frames), or a commanded-forward robot whose field says another motion. A
/// gap is also danger while it lasts: precipice_overdue() gives the PANIC a caller emits
/// when no frame has come for too long, without waiting for the next one.
///
/// Conventions: SI units; pixels and vectors as in motion_field.hpp. The core never prints,
/// opens files or reads clocks: frame age, frame period and "now" come from the caller.
#include "mvnav/camera.hpp"
#include "mvnav/export.hpp"
#include "mvnav/geometry.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/pose2.hpp"
#include "mvnav/rectify.hpp"
#include "mvnav/vodometry.hpp"

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string_view>
#include <vector>

namespace mvnav {

/// Number of bands (WATCHING, WARNING, PANIC) and patches per band (Fig 5.8).
inline constexpr int kPrecipiceBands = 3;
inline constexpr int kPatchesPerBand = 5;

/// Index of a band in PrecipiceReport::bands and PrecipiceLayout::bands.
enum class Band : std::uint8_t { kWatching = 0, kWarning = 1, kPanic = 2 };

/// The detector's overall state: the highest flag raised.
enum class CliffState : std::uint8_t { kClear, kWatching, kWarning, kPanic };

/// "CLEAR", "WATCHING", "WARNING", "PANIC".
[[nodiscard]] MVNAV_API std::string_view to_string(CliffState state) noexcept;

/// Why the state is what it is.
enum class DangerReason : std::uint8_t {
  kNone,            ///< no flag raised
  kEdge,            ///< band evidence (the state machine) raised WATCHING/WARNING/PANIC
  kTooFewVectors,   ///< forward, but the bands hold fewer than min_vectors non-zero vectors
  kStaleFrame,      ///< forward, but the frame is older than max_frame_age_s
  kFrameGap,        ///< forward, but frames were skipped (index or time gap) or none came for too long
  kNoData,          ///< forward, but more than max_blind_frames frames in a row carried no vectors
  kMotionMismatch,  ///< commanded forward, but the field's motion has been BACKWARD/LEFT/RIGHT
                    ///< for more than max_mismatch_frames frames
  kViewLost,        ///< kPlanar: believed forward, and the measured forward motion ended faster
                    ///< than the robot can brake or while the far view was emptying
};

/// "none", "edge", "too few vectors", "stale frame", "frame gap", "no data", "motion mismatch",
/// "view lost".
[[nodiscard]] MVNAV_API std::string_view to_string(DangerReason reason) noexcept;

/// How the reference step is taken and bands are judged (see the file comment).
enum class PrecipiceMethod : std::uint8_t {
  kThesis,         ///< reference = this frame's PANIC band average
  kHeldReference,  ///< reference held while the edge is near (default; sees stair steps)
  kSlope,          ///< thesis rule plus the least-squares slope trigger (Chapter VIII)
  kPlanar,         ///< held reference against a rigid (v, w) step's prediction (any path)
};

/// "thesis", "held-reference", "slope", "planar".
[[nodiscard]] MVNAV_API std::string_view to_string(PrecipiceMethod method) noexcept;

/// Parameters of the precipice detector. Defaults: the kHeldReference method (patch_ratio
/// 0.85, median, baselines, upper bound), the one that passes the simulated experiments
/// (tests/bench/bench_precipice.cpp: every approach, stair step included, PANICs with the
/// camera >= 15 cm from the edge; no false PANIC on edge-free runs).
/// PrecipiceParams::thesis() gives the thesis' own settings (kThesis, mean, ratio 0.5, no
/// upper bound, no baselines), PrecipiceParams::slope() the thesis rule plus the slope trigger.
/// Use designated initialisers: `PrecipiceParams{.filter = RobustFilter::kMean}`.
struct MVNAV_API PrecipiceParams {
  PrecipiceMethod method = PrecipiceMethod::kHeldReference;
  /// Patch value filter over the patch's vectors (thesis: "mean/median").
  RobustFilter filter = RobustFilter::kMedian;
  /// A patch is valid when its value >= patch_ratio x reference step (x the band's baseline
  /// ratio with kHeldReference), (0, 1]. Thesis: 0.5.
  double patch_ratio = 0.85;
  /// ... and when its value <= patch_upper_ratio x the same, (>= 1; infinity disables).
  /// A textureless surface under sensor noise gives random vectors, often far too long;
  /// they are no floor evidence. Thesis: infinity (no upper bound).
  double patch_upper_ratio = 1.6;
  /// kHeldReference: a held reference is re-anchored to this frame's PANIC band average
  /// when that average exceeds speedup_ratio x the held value and the WARNING and PANIC
  /// bands are valid against it (the robot accelerated; an edge never lengthens the near
  /// bands' vectors). (>= 1; infinity disables.)
  double speedup_ratio = 1.15;
  /// kHeldReference: the WATCHING and WARNING bands are judged against
  /// reference x baseline, the median of the band's relative value (band average /
  /// reference) over its last 16 trusted frames, clamped to [min_baseline_ratio, 1]. On a
  /// flat floor the encoder reads the farther bands short at low speed (short vectors are
  /// pulled toward the predictor); the baseline takes that out. A frame is
  /// trusted for a band when its relative value is >= min_baseline_ratio and either the
  /// band has fewer than 3 trusted frames (warm-up) or no flag is raised, both far bands
  /// are valid and the value lies within 0.06 of the current baseline (so the gradual drop
  /// of an approaching edge is not learned). A robot that starts with an edge already in
  /// view learns at most a drop to min_baseline_ratio. (0, 1]; 1 disables the baseline.
  double min_baseline_ratio = 0.75;
  /// Consecutive invalid frames that raise WATCHING / WARNING (>= 1). Thesis: 3.
  int persistence_frames = 3;
  /// Consecutive valid frames that clear a raised WATCHING / WARNING (>= 1). Thesis: 3.
  int recovery_frames = 3;
  /// Values in each band's least-squares line (Eq 6.1-6.2), [2, 64]. Thesis: 10.
  int trend_frames = 10;
  /// kSlope: a band is invalid when the slope of its relative value (band average /
  /// reference step) over the last trend_frames frames is below -slope_threshold_per_frame
  /// (> 0), once trend_frames values are there.
  double slope_threshold_per_frame = 0.05;
  /// Fewer non-zero vectors than this in the three bands, while forward: danger (>= 0).
  int min_vectors = 20;
  /// Frames allowed to be missing between two fields (index jump - 1), while forward (>= 0).
  int max_skipped_frames = 1;
  /// Largest time between two fields, s, while forward (> 0; infinity disables).
  double max_frame_interval_s = 0.35;
  /// Largest time between two fields in frame periods (PrecipiceContext::frame_period_s),
  /// while forward (>= 1). Unlike max_frame_interval_s it scales with the frame rate: at
  /// 10 fps, 3 periods = 0.3 s, two frames missing and the third late.
  int max_frame_gap_frames = 3;
  /// Oldest frame age the caller may pass in PrecipiceContext, s (> 0; infinity disables).
  double max_frame_age_s = 0.3;
  /// Consecutive frames without vectors (I-frames) that repeat the previous judgement
  /// before they count as danger, while forward (>= 0). The thesis repeats the previous
  /// motion over an I-frame.
  int max_blind_frames = 1;
  /// Without commanded_forward: frames a FORWARD belief outlives odometry STOP frames (too
  /// few vectors), which then are danger (kTooFewVectors); a robot cannot stop at once, and
  /// a floor ending in a textureless surface empties the field before PANIC (>= 0).
  int forward_hold_frames = 3;
  /// Commanded forward: consecutive frames the odometry may classify BACKWARD/LEFT/RIGHT
  /// (the bands are still judged) before that is danger (kMotionMismatch) (>= 0). Single
  /// misclassified frames are common at 5 cm/s on low-texture floors.
  int max_mismatch_frames = 2;

  /// kPlanar: a frame is judged when the rigid step's forward_m is at least this, m per
  /// frame (> 0). 1 mm is the planar method's own stop threshold (PlanarParams).
  double min_forward_step_m = 0.001;
  /// kPlanar: the hardest deceleration a stop may show, m/s^2 (> 0). A forward speed that
  /// falls to nothing faster than this is not braking but lost data (kViewLost). Above the
  /// Pioneer's normal braking (300 mm/s^2 by default, 200-500 mm/s^2 in the bench), below
  /// an abrupt loss: at 10 fps 1 m/s^2 lets a 10 cm/s step end in one frame.
  double max_decel_m_s2 = 1.0;
  /// kPlanar: a held reference is also dropped when every band is valid against the
  /// frame's own step and that step's forward_m is at least this share of the held one: the
  /// path changed (an S-curve), not the floor, (0, 1]. Above what a lower floor filling the
  /// view reads (the frame's own fit is a blend), below the step's own noise (docs/decisions.md).
  double path_change_speed_ratio = 0.93;
  /// kPlanar: a patch's value is the mean of its values over the last frames in which the
  /// floor moved at most this far (1 to 4 frames: 4 at 5 mm per frame, 1 from 20 mm), m (>= 0;
  /// 0: no smoothing). Quarter-pel rounding of short vectors varies from frame to frame.
  double smooth_floor_m = 0.02;
  /// kPlanar: a raised WATCHING / WARNING clears only after recovery_frames valid frames
  /// that together cover at least this much floor, m (>= 0; 0: frames alone), but after no
  /// more than 2 x recovery_frames. A slow robot meets an edge over many frames, and a few
  /// valid ones must not end the watch; a stopping robot must not keep a flag until it rests
  /// (a flag raised at rest is PANIC "view lost"). planar(): 0.03.
  double recovery_floor_m = 0.0;

  /// The thesis' settings: kThesis, mean filter, patch_ratio 0.5, 3/3 frames, 10 values.
  [[nodiscard]] static PrecipiceParams thesis();
  /// kPlanar with the kHeldReference settings (ratio 0.85, median, baselines, upper bound).
  [[nodiscard]] static PrecipiceParams planar();
  /// The thesis' rule plus the slope trigger of Chapter VIII.
  [[nodiscard]] static PrecipiceParams slope();

  /// Throws ConfigError naming the field when a value is out of range.
  void validate() const;
  friend bool operator==(const PrecipiceParams&, const PrecipiceParams&) = default;
};

/// A rectangle of macroblock cells, half-open: [col_begin, col_end) x [row_begin, row_end).
struct MbRect {
  int col_begin = 0;
  int col_end = 0;
  int row_begin = 0;
  int row_end = 0;
  [[nodiscard]] bool contains(int col, int row) const noexcept {
    return col >= col_begin && col < col_end && row >= row_begin && row < row_end;
  }
  friend bool operator==(const MbRect&, const MbRect&) = default;
};

/// The band/patch layout of one frame size (Fig 5.8), in macroblock cells.
///
/// The active area is the lower n = round(8 H / 240) MB rows (8 at 240 px, 16 at 480 px)
/// ending at the last macroblock row; WATCHING and WARNING get floor(3n/8) rows each and
/// PANIC the rest (3/3/2 at 240 px, 6/6/4 at 480 px). Patch c of 5 covers MB columns
/// [c*C/5, (c+1)*C/5) of the C columns (4 MBs each at 320 px, 8 at 640 px).
struct MVNAV_API PrecipiceLayout {
  int width_px = 0;
  int height_px = 0;
  int mb_cols = 0;
  int mb_rows = 0;
  /// bands[b][p]: patch p (left to right) of band b (Band order: WATCHING, WARNING, PANIC).
  std::array<std::array<MbRect, kPatchesPerBand>, kPrecipiceBands> bands{};

  /// The layout for a frame size. Throws ConfigError when the frame is too small for it
  /// (fewer than 5 MB columns or 3 active MB rows).
  [[nodiscard]] static PrecipiceLayout for_frame(int width_px, int height_px);
  /// Band and patch of the cell, or false when the cell is outside the active area.
  [[nodiscard]] bool locate(int col, int row, int& band, int& patch) const noexcept;
  friend bool operator==(const PrecipiceLayout&, const PrecipiceLayout&) = default;
};

/// Least-squares line g(x) = a + b x through a band's last values (Eq 6.1-6.2); x counts
/// frames, the newest value at x = count - 1.
struct TrendLine {
  int count = 0;                ///< values in the fit (0..trend_frames)
  double intercept_m = 0.0;     ///< a, m per frame
  double slope_m_per_frame = 0.0;  ///< b, m per frame per frame (0 with fewer than 2 values)
  /// g(count): the value predicted for the next frame, m per frame.
  [[nodiscard]] double predicted_next_m() const noexcept { return intercept_m + slope_m_per_frame * count; }
};

/// One band's evidence in one frame.
struct BandEvidence {
  /// Patch values: implied floor step, m per frame (0 when the patch has no vectors). kPlanar:
  /// the share of the predicted floor motion seen, times the prediction's forward step.
  std::array<double, kPatchesPerBand> patch_step_m{};
  /// Non-zero past-reference vectors used per patch.
  std::array<int, kPatchesPerBand> patch_vectors{};
  /// Quantised patch values (1 = valid).
  std::array<bool, kPatchesPerBand> patch_valid{};
  int valid_patches = 0;     ///< number of valid patches
  bool valid = true;         ///< false when more than half of the patches are invalid
  double mean_step_m = 0.0;  ///< average of the patch values (zeros included), m per frame
  TrendLine trend{};         ///< least-squares line over the last trend_frames mean_step_m
  /// mean_step_m / reference step of this frame (0 without a reference).
  double relative_step = 0.0;
  /// The baseline relative value the band was judged against (1 except kHeldReference).
  double baseline_ratio = 1.0;
  /// Least-squares slope of relative_step over the last trend_frames frames, per frame
  /// (0 with fewer than 2 values); the kSlope trigger.
  double relative_slope_per_frame = 0.0;
  int invalid_run = 0;       ///< consecutive judged frames with this band invalid
  int valid_run = 0;         ///< consecutive judged frames with this band valid
  bool flagged = false;      ///< WATCHING / WARNING / PANIC flag of this band
};

/// What the caller knows beyond the field.
struct MVNAV_API PrecipiceContext {
  /// The robot is commanded (believed) to drive forward. Then every frame counts as
  /// forward and its bands are judged whatever the odometry class; a frame with fewer than
  /// min_vectors band vectors (a STOP field) is danger, and so is an odometry class of
  /// BACKWARD/LEFT/RIGHT for more than max_mismatch_frames frames. When false, forward
  /// comes from the odometry class (FORWARD, see forward_hold_frames).
  bool commanded_forward = false;
  /// Age of the frame when it reaches the detector (now - capture time), s; NaN: unknown,
  /// not checked.
  double frame_age_s = std::numeric_limits<double>::quiet_NaN();
  /// The stream's nominal frame period (1 / frame rate), s; NaN: unknown, the
  /// max_frame_gap_frames check is off.
  double frame_period_s = std::numeric_limits<double>::quiet_NaN();
};

/// One frame's result.
struct PrecipiceReport {
  std::int64_t frame_index = 0;  ///< the field's frame index
  double time_s = 0.0;           ///< the field's time
  CliffState state = CliffState::kClear;  ///< highest flag (PANIC also on fail-safe danger)
  bool watching = false;         ///< WATCHING flag
  bool warning = false;          ///< WARNING flag
  bool panic = false;            ///< stop now: state machine PANIC or fail-safe danger
  DangerReason reason = DangerReason::kNone;
  bool forward = false;          ///< the frame counted as forward motion
  bool judged = false;           ///< the bands were evaluated and the state machine stepped
  int band_vectors = 0;          ///< non-zero vectors in the three bands
  double reference_step_m = 0.0; ///< the reference step the patches were quantised against
  bool reference_held = false;   ///< kHeldReference: the reference was held this frame
  /// kHeldReference: a hold was due but dropped for this frame's PANIC band (speed-up,
  /// PrecipiceParams::speedup_ratio); reference_held is then false.
  bool reference_reanchored = false;
  double odometry_step_m = 0.0;  ///< the odometry's forward step of the same field, m
  /// kPlanar: the motion the patches were judged against (the field's own step, or the
  /// held one), T_prev_cur; zero when not judged.
  Pose2 predicted_step{};
  std::array<BandEvidence, kPrecipiceBands> bands{};  ///< Band order

  [[nodiscard]] const BandEvidence& band(Band b) const noexcept { return bands[static_cast<std::size_t>(b)]; }
};

namespace detail {
/// The rings precipice_step() keeps between frames (precipice.cpp reads them; callers keep
/// them as part of PrecipiceState's value).
struct PrecipiceRings {
  /// kHeldReference: the PANIC band averages of the last trusted frames (both WARNING and
  /// PANIC bands valid, WARNING not flagged); the held reference is their median.
  std::array<double, 5> trusted_reference_m{};
  /// kPlanar: the rigid steps of the same trusted frames (the held motion is their median).
  std::array<Pose2, 5> trusted_step{};
  int trusted_count = 0;
  int trusted_head = 0;
  /// kHeldReference: per band, the relative values of its last 16 trusted frames.
  std::array<std::array<double, 16>, kPrecipiceBands> baseline_ring{};
  std::array<int, kPrecipiceBands> baseline_count{};
  std::array<int, kPrecipiceBands> baseline_head{};
  /// Per band: rings of the last trend_frames mean values and relative values (newest at
  /// history_head - 1).
  std::array<std::array<double, 64>, kPrecipiceBands> history{};
  std::array<std::array<double, 64>, kPrecipiceBands> relative_history{};
  int history_count = 0;
  int history_head = 0;
  /// kPlanar: per patch (band-major), its last 4 values and vector counts (smooth_floor_m).
  std::array<std::array<double, 4>, kPrecipiceBands * kPatchesPerBand> patch_ring{};
  std::array<std::array<int, 4>, kPrecipiceBands * kPatchesPerBand> patch_ring_n{};
  int patch_ring_count = 0;
  int patch_ring_head = 0;
};
}  // namespace detail

/// Everything precipice_step() carries between frames. Value type; start from `{}`.
struct PrecipiceState {
  bool started = false;               ///< a frame has been seen
  std::int64_t last_frame_index = 0;  ///< previous field's index
  double last_time_s = 0.0;           ///< previous field's time
  int blind_frames = 0;               ///< consecutive frames without vectors
  int stop_frames = 0;                ///< consecutive non-FORWARD odometry frames
  int mismatch_frames = 0;            ///< consecutive BACKWARD/LEFT/RIGHT frames while commanded forward
  bool believed_forward = false;      ///< the previous frame counted as forward
  PrecipiceReport last{};             ///< the previous report (repeated over an I-frame)
  detail::PrecipiceRings rings{};    ///< the reference, baseline, trend and smoothing rings
  /// kPlanar: the last frame whose own step showed forward motion: its forward step, m, and time, s.
  double last_forward_step_m = 0.0;
  double last_forward_time_s = 0.0;
  /// kPlanar: forward motion is believed without being measured (kViewLost) until it is again.
  bool view_lost = false;
};

/// The per-band evidence of one field, without the state machine: patch values, validity
/// against `reference_step_m` (<= 0 or NaN: the PANIC band's average of this field): patch
/// p of band b is valid when it has vectors and
/// patch_ratio * ref * baseline[b] <= value <= patch_upper_ratio * ref * baseline[b].
/// Pure. `bands[].trend`, runs and flags are left default.
/// @param predicted  with a value: each vector's value is the share of this step's predicted
///   floor motion (T_prev_cur, x forward > 0) it shows along the camera's own motion, times
///   predicted->x_m (kPlanar, see the file comment);
///   without: the flat-floor LUT step Y(v_ref) - Y(v_cur).
/// Throws ConfigError when the field's size differs from the lut's (an empty field is fine).
[[nodiscard]] MVNAV_API std::array<BandEvidence, kPrecipiceBands> evaluate_bands(
    const MotionField& field, const LookupTable& lut, const PrecipiceParams& params,
    double reference_step_m = std::numeric_limits<double>::quiet_NaN(),
    const std::array<double, kPrecipiceBands>& baseline = {1.0, 1.0, 1.0},
    const std::optional<Pose2>& predicted = std::nullopt);

/// One step of the detector (pure apart from `state`): takes the field, the odometry step
/// of the same field (estimate_step() / VOdometryEstimator) and the caller's context, and
/// returns the frame's report, updating `state`.
///  - kPlanar: forward means the rigid step's forward_m >= min_forward_step_m (any class:
///    arcs, S-curves), or a belief that outlives the measurement (kViewLost, see the file
///    comment); turns in place and reversing are not forward.
///  - Not forward (odometry class not FORWARD, not commanded forward): nothing is judged,
///    the WATCHING/WARNING flags stay as they were, PANIC is false, the held reference and
///    trend history are dropped.
///  - An I-frame (step.status kIntraFrame, or picture type I) repeats the previous
///    judgement up to max_blind_frames frames, then is danger (kNoData) while forward. A
///    P-frame without vectors is data: too few vectors.
///  - Forward with a stale frame / frame gap / too few band vectors / commanded forward but
///    another motion: PANIC with that reason; the state machine does not advance.
/// @param lut  tables of the camera that produced the field
/// Preconditions: params.validate() passed. Throws ConfigError when a non-empty field's
/// frame size differs from the lut's.
[[nodiscard]] MVNAV_API PrecipiceReport precipice_step(PrecipiceState& state, const MotionField& field,
                                             const OdometryStep& step, const LookupTable& lut,
                                             const PrecipiceParams& params,
                                             const PrecipiceContext& context = {});

/// The time (on the fields' clock, s) after which no new field is danger: the last field's
/// time plus the smaller of max_frame_interval_s and max_frame_gap_frames x
/// context.frame_period_s. Infinity before the first field or when both are off.
[[nodiscard]] MVNAV_API double precipice_overdue_at_s(const PrecipiceState& state, const PrecipiceParams& params,
                                            const PrecipiceContext& context = {}) noexcept;

/// The fail-safe decision while no field arrives (pure; `state` is not changed): at
/// `now_s` on the fields' clock (e.g. the last field's time plus the time since it
/// arrived), PANIC with reason kFrameGap when now_s > precipice_overdue_at_s() and the
/// robot counts as forward (the last field did, or context.commanded_forward); nullopt
/// otherwise. The report repeats the last one's flags and bands, with the last field's
/// frame_index, time_s = now_s and judged = false. The field that ends the gap is PANIC
/// (kFrameGap) from precipice_step() in turn.
/// Preconditions: params.validate() passed.
[[nodiscard]] MVNAV_API std::optional<PrecipiceReport> precipice_overdue(const PrecipiceState& state, double now_s,
                                                               const PrecipiceParams& params,
                                                               const PrecipiceContext& context = {});

/// Thin stateful wrapper of precipice_step(). Not thread-safe (one per stream).
class MVNAV_API PrecipiceDetector {
 public:
  /// Builds the lookup table; validates setup and params (ConfigError naming the field).
  explicit PrecipiceDetector(const CameraSetup& setup, const PrecipiceParams& params = {});
  /// Uses a copy of an existing (ideal camera's) lookup table; validates params.
  explicit PrecipiceDetector(const LookupTable& lut, const PrecipiceParams& params = {});
  /// A real camera `setup` (fields rectified first, rectify.hpp) with the table of setup.ideal().
  PrecipiceDetector(const CameraSetup& setup, const LookupTable& lut, const PrecipiceParams& params = {});

  /// Feeds the next field (display order) with its odometry step; returns the report
  /// (valid until the next update()).
  const PrecipiceReport& update(const MotionField& field, const OdometryStep& step,
                                const PrecipiceContext& context = {});
  /// precipice_overdue() on this detector's state: the PANIC for a field overdue at `now_s`.
  [[nodiscard]] std::optional<PrecipiceReport> overdue(double now_s, const PrecipiceContext& context = {}) const {
    return precipice_overdue(state_, now_s, params_, context);
  }
  /// precipice_overdue_at_s() on this detector's state.
  [[nodiscard]] double overdue_at_s(const PrecipiceContext& context = {}) const noexcept {
    return precipice_overdue_at_s(state_, params_, context);
  }
  /// Forgets everything: flags, runs, history, reference.
  void reset() noexcept;

  [[nodiscard]] const PrecipiceReport& last_report() const noexcept { return report_; }
  [[nodiscard]] const PrecipiceState& state() const noexcept { return state_; }
  [[nodiscard]] const PrecipiceParams& params() const noexcept { return params_; }
  [[nodiscard]] const LookupTable& lut() const noexcept { return lut_; }
  /// The layout for the lut's frame size.
  [[nodiscard]] const PrecipiceLayout& layout() const noexcept { return layout_; }

 private:
  FieldRectifier rectifier_;
  LookupTable lut_;
  PrecipiceParams params_;
  PrecipiceLayout layout_;
  PrecipiceState state_{};
  PrecipiceReport report_{};
};

}  // namespace mvnav
