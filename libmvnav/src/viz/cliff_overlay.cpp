#include "mvnav/viz/cliff_overlay.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace mvnav::viz {

namespace {

constexpr int kCliffLines = 4;  // state, reference, two legend lines

OverlayStyle cliff_style(OverlayStyle s) {
  s.status_bars = true;
  s.extra_panel_lines += kCliffLines;
  return s;
}

/// A swatch (filled square of one text cell) and a label; returns the next x.
int swatch(RgbImage& img, int x, int y, int ts, Rgb c, std::string_view label, Rgb text) {
  const int h = text_height_px(ts);
  const int sz = font::kGlyphHeight * ts;
  fill_rect(img, x, y + (h - sz) / 2, 2 * sz, sz, c);
  return draw_text(img, x + 2 * sz + 2 * ts, y, label, text, ts) + 2 * font::kAdvance * ts;
}

Rgb state_colour(const PrecipiceReport& r, const CliffPalette& p) noexcept {
  switch (r.state) {
    case CliffState::kPanic: return p.invalid;
    case CliffState::kWarning: return p.amber;
    case CliffState::kWatching: return Rgb{240, 220, 60};
    case CliffState::kClear: break;
  }
  return p.valid;
}

}  // namespace

std::array<PatchRect, kPrecipiceBands * kPatchesPerBand> patch_rects(const PrecipiceLayout& layout) noexcept {
  std::array<PatchRect, kPrecipiceBands * kPatchesPerBand> out{};
  constexpr int mb = MacroblockGrid::kMbSize;
  for (int b = 0; b < kPrecipiceBands; ++b)
    for (int p = 0; p < kPatchesPerBand; ++p) {
      const MbRect& r = layout.bands[static_cast<std::size_t>(b)][static_cast<std::size_t>(p)];
      out[static_cast<std::size_t>(b * kPatchesPerBand + p)] =
          PatchRect{r.col_begin * mb, r.row_begin * mb, (r.col_end - r.col_begin) * mb, (r.row_end - r.row_begin) * mb};
    }
  return out;
}

std::array<std::uint8_t, kPrecipiceBands * kPatchesPerBand> patch_validity(const PrecipiceReport& report) noexcept {
  std::array<std::uint8_t, kPrecipiceBands * kPatchesPerBand> out{};
  for (std::size_t b = 0; b < kPrecipiceBands; ++b)
    for (std::size_t p = 0; p < kPatchesPerBand; ++p)
      out[b * kPatchesPerBand + p] = report.bands[b].patch_valid[p] ? 1 : 0;
  return out;
}

std::array<BandState, kPrecipiceBands> band_states(const PrecipiceReport& report) noexcept {
  const std::array<bool, kPrecipiceBands> flags{report.watching, report.warning, report.panic};
  std::array<BandState, kPrecipiceBands> out{};
  for (std::size_t b = 0; b < kPrecipiceBands; ++b)
    out[b] = flags[b] ? BandState::kFlagged : !report.bands[b].valid ? BandState::kInvalid : BandState::kValid;
  return out;
}

std::string state_text(const PrecipiceReport& report) {
  std::string s(to_string(report.state));
  if (report.state != CliffState::kClear) s += fmt::format(" - {}", to_string(report.reason));
  return s;
}

CliffOverlay::CliffOverlay(const CameraGeometry& geometry, const PrecipiceLayout& precipice, const OverlayStyle& style,
                           double eval_top_fraction, const CliffPalette& palette)
    : odometry_(geometry, cliff_style(style), eval_top_fraction), palette_(palette), rects_(patch_rects(precipice)) {
  if (precipice.width_px != geometry.width_px || precipice.height_px != geometry.height_px)
    throw ConfigError(fmt::format("cliff overlay: the precipice layout is for {}x{}, the camera geometry {}x{}",
                                  precipice.width_px, precipice.height_px, geometry.width_px, geometry.height_px));
  if (!(palette.patch_alpha >= 0.0 && palette.patch_alpha <= 1.0))
    throw ConfigError(fmt::format("cliff overlay patch_alpha {}: expected 0..1", palette.patch_alpha));
  // Patch values ("-12.3") at font scale 1 inside the smallest patch, with a margin.
  const OverlayLayout& l = odometry_.layout();
  int min_w = 1 << 30, min_h = 1 << 30;
  for (const PatchRect& r : rects_) {
    min_w = std::min(min_w, r.w_px * l.scale);
    min_h = std::min(min_h, r.h_px * l.scale);
  }
  // The largest font scale up to the panel's at which they fit.
  for (int ts = l.text_scale; ts >= 1 && !values_; --ts) {
    values_ = min_w >= text_width_px("-12.3", ts) + 6 * ts && min_h >= 2 * text_height_px(ts) + 4;
    if (values_) value_scale_ = ts;
  }
}

void CliffOverlay::render(const GrayImage& luma, const MotionField& field, const Classification* classification,
                          const OdometryOverlayText& text, const PrecipiceReport& report, RgbImage& out) const {
  odometry_.render(luma, field, classification, text, out);
  const OverlayLayout& l = odometry_.layout();
  const auto valid = patch_validity(report);
  draw_cliff_overlay(out, l, rects_, valid, band_states(report), palette_);
  if (values_) {
    const Rgb box{16, 16, 16};
    for (std::size_t b = 0; b < kPrecipiceBands; ++b)
      for (std::size_t p = 0; p < kPatchesPerBand; ++p) {
        const PatchRect& r = rects_[b * kPatchesPerBand + p];
        const int x = static_cast<int>(l.canvas_x(r.x_px)) + value_scale_ + std::max(1, l.scale / 2) + 1;
        const int y = static_cast<int>(l.canvas_y(r.y_px)) + value_scale_ + std::max(1, l.scale / 2) + 1;
        const BandEvidence& ev = report.bands[b];
        const std::string v =
            ev.patch_vectors[p] > 0 ? fmt::format("{:.1f}", ev.patch_step_m[p] * 1000.0) : std::string("-");
        draw_text_boxed(out, x, y, v, valid[b * kPatchesPerBand + p] ? palette_.valid : palette_.invalid, box, value_scale_,
                        value_scale_);
      }
  }
  // State line and legend in the extra panel lines.
  const int ts = l.text_scale;
  const int lh = text_height_px(ts);
  const int x = 2 * ts;
  int y = l.extra_y_px;
  const Rgb txt{240, 240, 240};
  const int tx = draw_text(out, x, y, "cliff ", txt, ts);
  draw_text(out, tx, y, state_text(report), state_colour(report, palette_), ts);
  y += lh;
  draw_text(out, x, y,
            fmt::format("ref {:.1f} mm/fr{}, {} band vectors", report.reference_step_m * 1000.0,
                        report.reference_held ? " (held)" : "", report.band_vectors),
            txt, ts);
  y += lh;
  int lx = x;
  lx = swatch(out, lx, y, ts, palette_.valid, "patch ok", txt);
  lx = swatch(out, lx, y, ts, palette_.invalid, "patch low/none", txt);
  if (values_) draw_text(out, lx, y, "values mm/frame", txt, ts);
  y += lh;
  lx = draw_text(out, x, y, "bars:", txt, ts) + font::kAdvance * ts;
  lx = swatch(out, lx, y, ts, palette_.grey, "ok", txt);
  lx = swatch(out, lx, y, ts, palette_.amber, "invalid", txt);
  swatch(out, lx, y, ts, palette_.invalid, "flagged", txt);
}

}  // namespace mvnav::viz
