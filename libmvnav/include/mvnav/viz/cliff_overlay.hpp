#pragma once
/// @file cliff_overlay.hpp  The precipice detector's camera view (thesis Fig 6.5) on top of
/// the odometry overlay (overlay.hpp): the frame with the macroblock grid and the vectors as
/// the odometry classified them, the 3 x 5 patches of the detector shaded by validity with
/// each patch's value (implied floor step, mm per frame) as small text, the three status bars
/// WATCHING / WARNING / PANIC, a line with the detector's state and reason ("PANIC - too few
/// vectors"), the reference step, and a legend of the cliff colours.
///
/// Pure: no I/O. Not thread-safe for one output image.
#include "mvnav/export.hpp"
#include "mvnav/precipice.hpp"
#include "mvnav/viz/overlay.hpp"

#include <array>
#include <string>

namespace mvnav::viz {

/// The 15 patch rectangles of `layout` in frame px, band-major: index b * 5 + p is patch p
/// (left to right) of band b (WATCHING, WARNING, PANIC).
[[nodiscard]] MVNAV_API std::array<PatchRect, kPrecipiceBands * kPatchesPerBand> patch_rects(const PrecipiceLayout& layout) noexcept;

/// The patches' validity in the same order (1 = valid): the report's band evidence as it
/// stands (the frame's own while forward; carried over from the last evaluated frame otherwise).
[[nodiscard]] MVNAV_API std::array<std::uint8_t, kPrecipiceBands * kPatchesPerBand> patch_validity(
    const PrecipiceReport& report) noexcept;

/// The bars' states: kFlagged when the band's flag is raised (WATCHING, WARNING; the PANIC
/// bar when report.panic, fail-safe included), else kInvalid when the band's evidence is
/// invalid (more than half of its patches invalid), else kValid.
[[nodiscard]] MVNAV_API std::array<BandState, kPrecipiceBands> band_states(const PrecipiceReport& report) noexcept;

/// "CLEAR", "WATCHING - edge", "PANIC - too few vectors", ...
[[nodiscard]] MVNAV_API std::string state_text(const PrecipiceReport& report);

/// Paints cliff overlays of one stream (one camera geometry and precipice layout).
class MVNAV_API CliffOverlay {
 public:
  /// `style` is used with status_bars on and four more panel lines (state, reference, legend).
  /// Throws ConfigError for a bad style or palette, or when the precipice layout's frame
  /// size differs from the geometry's.
  CliffOverlay(const CameraGeometry& geometry, const PrecipiceLayout& precipice, const OverlayStyle& style = {},
               double eval_top_fraction = 0.5, const CliffPalette& palette = {});

  [[nodiscard]] const OverlayLayout& layout() const noexcept { return odometry_.layout(); }
  [[nodiscard]] const CliffPalette& palette() const noexcept { return palette_; }
  [[nodiscard]] const OverlayStyle& style() const noexcept { return odometry_.style(); }
  /// True when the patch values are drawn: their text fits inside a patch at this scale
  /// (at the largest font scale up to the panel's that fits, value_text_scale()).
  [[nodiscard]] bool patch_values_drawn() const noexcept { return values_; }
  [[nodiscard]] int value_text_scale() const noexcept { return value_scale_; }

  /// Paints one frame into `out` (see OdometryOverlay::render for luma, field and
  /// classification), then the patches, bars and state of `report` (the same field's).
  void render(const GrayImage& luma, const MotionField& field, const Classification* classification,
              const OdometryOverlayText& text, const PrecipiceReport& report, RgbImage& out) const;

 private:
  OdometryOverlay odometry_;
  CliffPalette palette_;
  std::array<PatchRect, kPrecipiceBands * kPatchesPerBand> rects_{};
  bool values_ = false;
  int value_scale_ = 1;
};

}  // namespace mvnav::viz
