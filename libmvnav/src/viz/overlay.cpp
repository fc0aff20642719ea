#include "mvnav/viz/overlay.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

namespace mvnav::viz {

namespace {

constexpr int kPanelLines = 4;
constexpr int kLegendLines = 2;

int round_up_even(int x) noexcept { return x + (x & 1); }

double deg(double rad) noexcept { return rad * 180.0 / std::numbers::pi; }

Rgb vote_colour(MotionClass m, const OverlayPalette& p) noexcept {
  switch (m) {
    case MotionClass::kForward: return p.forward;
    case MotionClass::kBackward: return p.backward;
    case MotionClass::kLeft: return p.left;
    case MotionClass::kRight: return p.right;
    case MotionClass::kStop: break;
  }
  return p.unused;
}

int arrow_thickness(int scale) noexcept { return std::max(1, (scale + 1) / 2); }

/// A short legend swatch (an arrow pointing right) followed by a label; returns the next x.
int legend_item(RgbImage& img, int x, int y, int ts, Rgb c, const std::string& label, bool dot, const OverlayPalette& p) {
  const int h = text_height_px(ts);
  const int sw = 4 * font::kAdvance * ts / 2;  // swatch width: two character cells
  const double cy = y + h / 2.0;
  if (dot) {
    fill_rect(img, x + sw / 2 - ts, static_cast<int>(cy) - ts, 2 * ts, 2 * ts, c);
  } else {
    draw_arrow(img, x + 1, cy, x + sw - 2, cy, c, 3.0 * ts, std::max(1, ts / 2 + ts % 2));
  }
  (void)p;
  return draw_text(img, x + sw + ts * 2, y, label, p.text, ts) + 3 * font::kAdvance * ts / 2;
}

}  // namespace

void OverlayStyle::validate() const {
  if (scale < 0 || scale > 16) throw ConfigError(fmt::format("overlay scale {}: expected 0 (auto) or 1..16", scale));
  if (text_scale < 0 || text_scale > 8)
    throw ConfigError(fmt::format("overlay text_scale {}: expected 0 (auto) or 1..8", text_scale));
  if (!(arrow_gain > 0.0) || !std::isfinite(arrow_gain) || arrow_gain > 100.0)
    throw ConfigError(fmt::format("overlay arrow_gain {}: expected a number in (0, 100]", arrow_gain));
  if (max_margin_px < 0 || max_margin_px > 1000)
    throw ConfigError(fmt::format("overlay max_margin_px {}: expected 0..1000", max_margin_px));
  if (extra_panel_lines < 0 || extra_panel_lines > 16)
    throw ConfigError(fmt::format("overlay extra_panel_lines {}: expected 0..16", extra_panel_lines));
}

OverlayLayout overlay_layout(const CameraGeometry& geometry, const OverlayStyle& style) {
  style.validate();
  const int w = geometry.width_px, h = geometry.height_px;
  if (w <= 0 || h <= 0) throw ConfigError(fmt::format("overlay: frame size {}x{} is not positive", w, h));
  OverlayLayout l;
  l.frame_width_px = w;
  l.frame_height_px = h;
  l.scale = style.scale > 0 ? style.scale : std::clamp((640 + w - 1) / w, 1, 4);
  const int canvas_w = round_up_even(w * l.scale);
  l.text_scale = style.text_scale > 0 ? style.text_scale : (canvas_w >= 560 ? 2 : 1);
  int margin_src = 0;
  if (style.virtual_square && geometry.horizon_v_px < 0.0)
    margin_src = std::min(style.max_margin_px, static_cast<int>(std::ceil(-geometry.horizon_v_px)) + 6);
  const int line_h = text_height_px(l.text_scale);
  const int pad = 2 * l.text_scale;
  l.width_px = canvas_w;
  l.frame_x_px = 0;
  l.frame_y_px = margin_src * l.scale;
  int y = l.frame_y_px + h * l.scale;
  if (style.status_bars) {
    l.bars_y_px = y;
    l.bars_height_px = line_h + 2 * pad;
    y += l.bars_height_px;
  }
  l.panel_y_px = y;
  const int lines = kPanelLines + (style.legend ? kLegendLines : 0);
  l.extra_y_px = y + pad + lines * line_h;
  l.extra_lines = style.extra_panel_lines;
  l.height_px = round_up_even(y + (lines + style.extra_panel_lines) * line_h + 2 * pad);
  return l;
}

ArrowKind arrow_kind(const BlockVector& v, const VectorVote* record, MotionClass winner) noexcept {
  if (v.is_zero()) return ArrowKind::kZero;
  if (record == nullptr || record->use != VectorUse::kVoted) return ArrowKind::kUnused;
  if (record->kept) return ArrowKind::kKept;
  if (record->vote == winner) return ArrowKind::kGated;
  return ArrowKind::kLoser;
}

Rgb arrow_colour(ArrowKind kind, MotionClass vote, const OverlayPalette& palette) noexcept {
  switch (kind) {
    case ArrowKind::kKept: return vote_colour(vote, palette);
    case ArrowKind::kGated: return palette.gated;
    case ArrowKind::kLoser: return mix(vote_colour(vote, palette), palette.panel, palette.loser_dim);
    case ArrowKind::kUnused: return palette.unused;
    case ArrowKind::kZero: return palette.zero;
  }
  return palette.unused;
}

OdometryOverlay::OdometryOverlay(const CameraGeometry& geometry, const OverlayStyle& style, double eval_top_fraction)
    : geometry_(geometry), style_(style), layout_(overlay_layout(geometry, style)) {
  eval_top_v_px_ = std::clamp(eval_top_fraction, 0.0, 1.0) * geometry.height_px;
}

RgbImage OdometryOverlay::render(const GrayImage& luma, const MotionField& field, const Classification* classification,
                                 const OdometryOverlayText& text) const {
  RgbImage out;
  render(luma, field, classification, text, out);
  return out;
}

void OdometryOverlay::render(const GrayImage& luma, const MotionField& field, const Classification* classification,
                             const OdometryOverlayText& text, RgbImage& out) const {
  const auto vectors = field.vectors();
  const bool records = classification != nullptr && classification->vectors.size() == vectors.size();
  const MotionClass winner = records ? classification->winner : MotionClass::kStop;
  std::string votes;
  if (records)
    votes = fmt::format("  votes F{} B{} L{} R{}", classification->votes_for(MotionClass::kForward),
                        classification->votes_for(MotionClass::kBackward), classification->votes_for(MotionClass::kLeft),
                        classification->votes_for(MotionClass::kRight));
  render_marks(
      luma, field,
      [&](std::size_t i) {
        const VectorVote* rec = records ? &classification->vectors[i] : nullptr;
        return Mark{arrow_kind(vectors[i], rec, winner), rec != nullptr ? rec->vote : MotionClass::kStop};
      },
      votes, false, text, out);
}

void OdometryOverlay::render_planar(const GrayImage& luma, const MotionField& field,
                                    std::span<const PlanarVectorUse> uses, MotionClass dominant,
                                    const OdometryOverlayText& text, RgbImage& out) const {
  const auto vectors = field.vectors();
  const bool marked = uses.size() == vectors.size();
  int inliers = 0, outliers = 0;
  if (marked)
    for (const PlanarVectorUse u : uses) {
      inliers += u == PlanarVectorUse::kInlier ? 1 : 0;
      outliers += u == PlanarVectorUse::kOutlier ? 1 : 0;
    }
  const std::string counts = marked ? fmt::format("  inl {} out {}", inliers, outliers) : std::string();
  render_marks(
      luma, field,
      [&](std::size_t i) {
        const PlanarVectorUse u = marked ? uses[i] : PlanarVectorUse::kUnused;
        const ArrowKind kind = vectors[i].is_zero()              ? ArrowKind::kZero
                               : u == PlanarVectorUse::kInlier  ? ArrowKind::kKept
                               : u == PlanarVectorUse::kOutlier ? ArrowKind::kGated
                                                                : ArrowKind::kUnused;
        return Mark{kind, dominant};
      },
      counts, true, text, out);
}

void OdometryOverlay::render_marks(const GrayImage& luma, const MotionField& field,
                                   const std::function<Mark(std::size_t)>& mark_of, const std::string& votes,
                                   bool planar_legend, const OdometryOverlayText& text, RgbImage& out) const {
  const OverlayLayout& l = layout_;
  const OverlayPalette& pal = style_.palette;
  const int s = l.scale;
  const int ts = l.text_scale;
  const int fw = l.frame_width_px * s, fh = l.frame_height_px * s;
  if (!luma.pixels.empty() && (luma.width_px != l.frame_width_px || luma.height_px != l.frame_height_px))
    throw ConfigError(fmt::format("overlay: the picture is {}x{}, the camera geometry {}x{}", luma.width_px,
                                  luma.height_px, l.frame_width_px, l.frame_height_px));
  out.resize(l.width_px, l.height_px);
  fill_rect(out, 0, 0, l.width_px, l.panel_y_px, pal.margin);
  fill_rect(out, 0, l.panel_y_px, l.width_px, l.height_px - l.panel_y_px, pal.panel);
  if (!luma.pixels.empty()) blit_gray_scaled(out, luma, l.frame_x_px, l.frame_y_px, s);

  // Macroblock grid, blended so the frame stays visible.
  if (style_.grid) {
    for (int u = MacroblockGrid::kMbSize; u < l.frame_width_px; u += MacroblockGrid::kMbSize)
      blend_rect(out, l.frame_x_px + u * s, l.frame_y_px, 1, fh, pal.grid, pal.grid_alpha);
    for (int v = MacroblockGrid::kMbSize; v < l.frame_height_px; v += MacroblockGrid::kMbSize)
      blend_rect(out, l.frame_x_px, l.frame_y_px + v * s, fw, 1, pal.grid, pal.grid_alpha);
  }

  // Virtual square (Fig 5.2), vanishing point (Eq 4.11) and the evaluated area's top row.
  if (style_.virtual_square) {
    const double vf = geometry_.vanishing_y_px;
    const double cu = geometry_.center_u_px, cv = geometry_.center_v_px;
    const double x0 = l.canvas_x(cu - vf), x1 = l.canvas_x(cu + vf);
    const double y0 = l.canvas_y(cv - vf), y1 = l.canvas_y(cv + vf);
    const double bottom = l.panel_y_px - 1.0;  // never into the panel
    const int t = arrow_thickness(s);
    auto seg = [&](double ax, double ay, double bx, double by) {
      ay = std::min(ay, bottom);
      by = std::min(by, bottom);
      if (ay < 0.0 && by < 0.0) return;
      draw_line(out, ax, std::max(ay, 0.0), bx, std::max(by, 0.0), pal.square, t);
    };
    if (y0 >= 0.0) seg(x0, y0, x1, y0);
    if (y1 <= bottom) seg(x0, y1, x1, y1);
    seg(x0, y0, x0, y1);
    seg(x1, y0, x1, y1);
    const double vpx = l.canvas_x(cu), vpy = l.canvas_y(cv - vf);
    if (vpy >= 0.0) {
      draw_cross(out, static_cast<int>(vpx), static_cast<int>(vpy), 3 * s, pal.square, t);
      draw_text(out, static_cast<int>(vpx) + 4 * s, std::max(0, static_cast<int>(vpy) - text_height_px(ts)), "VP",
                pal.square, ts);
    } else {
      // Off the canvas: an arrow at the top pointing to it.
      draw_arrow(out, vpx, 10.0 * s, vpx, 1.0, pal.square, 3.0 * s, t);
      draw_text(out, static_cast<int>(vpx) + 3 * s, 0, fmt::format("VP {:.0f} px up", -(cv - vf)), pal.square, ts);
    }
    const int ya = static_cast<int>(l.canvas_y(eval_top_v_px_));
    if (ya >= l.frame_y_px && ya < l.frame_y_px + fh)
      for (int x = l.frame_x_px; x < l.frame_x_px + fw; x += 6 * s) fill_rect(out, x, ya, 3 * s, 1, pal.area);
  }

  // Vectors: the unused and losing ones first, the gated ones over them, the kept on top.
  const auto vectors = field.vectors();
  const int t = arrow_thickness(s);
  const double head = 3.0 * s;
  for (int pass = 0; pass < 3; ++pass) {
    for (std::size_t i = 0; i < vectors.size(); ++i) {
      const BlockVector& v = vectors[i];
      const Mark mark = mark_of(i);
      const ArrowKind kind = mark.kind;
      const int want = kind == ArrowKind::kKept ? 2 : kind == ArrowKind::kGated ? 1 : 0;
      if (want != pass) continue;
      const Rgb c = arrow_colour(kind, mark.vote, pal);
      const double x0 = l.canvas_x(v.dst_x), y0 = l.canvas_y(v.dst_y);
      if (kind == ArrowKind::kZero) {
        fill_rect(out, static_cast<int>(x0) - t / 2, static_cast<int>(y0) - t / 2, t + 1, t + 1, c);
        continue;
      }
      const Eigen::Vector2d m = v.motion_px() * style_.arrow_gain;
      draw_arrow(out, x0, y0, x0 + m.x() * s, y0 + m.y() * s, c, head, t);
    }
  }
  // Arrows may reach past the frame: restore the panel (and the bar strip).
  fill_rect(out, 0, l.frame_y_px + fh, l.width_px, l.height_px - (l.frame_y_px + fh), pal.panel);

  // Text panel.
  const int pad = 2 * ts;
  const int lh = text_height_px(ts);
  int y = l.panel_y_px + pad;
  const int x = pad;
  std::string motion = to_string(text.motion);
  if (text.status != StepStatus::kOk) motion += fmt::format(" ({})", to_string(text.status));
  std::string kept;
  if (text.status == StepStatus::kOk) kept = fmt::format(", {} kept", text.valid_blocks);
  draw_text(out, x, y,
            fmt::format("frame {} {}  {:.2f} s  {}{}", text.frame_index, to_char(text.type), text.time_s, motion, kept),
            pal.text, ts);
  y += lh;
  draw_text(out, x, y, fmt::format("step  {:+7.2f} cm {:+7.2f} deg{}", text.step_m * 100.0, deg(text.step_rad), votes),
            pal.text, ts);
  y += lh;
  draw_text(out, x, y, fmt::format("total {:+7.2f} cm {:+7.2f} deg", text.distance_m * 100.0, deg(text.turn_rad)),
            pal.text, ts);
  y += lh;
  draw_text(out, x, y,
            fmt::format("pose  x {:+.1f} cm  y {:+.1f} cm  yaw {:+.1f} deg", text.x_m * 100.0, text.y_m * 100.0,
                        deg(text.yaw_rad)),
            pal.text, ts);
  y += lh;
  if (style_.legend) {
    int lx = x;
    lx = legend_item(out, lx, y, ts, pal.forward, "FWD", false, pal);
    lx = legend_item(out, lx, y, ts, pal.backward, "BWD", false, pal);
    lx = legend_item(out, lx, y, ts, pal.left, "LEFT", false, pal);
    lx = legend_item(out, lx, y, ts, pal.right, "RIGHT", false, pal);
    if (!planar_legend) legend_item(out, lx, y, ts, mix(pal.forward, pal.panel, pal.loser_dim), "lost vote", false, pal);
    y += lh;
    lx = x;
    lx = legend_item(out, lx, y, ts, pal.gated, planar_legend ? "outlier" : "gated out", false, pal);
    lx = legend_item(out, lx, y, ts, pal.unused, "unused", false, pal);
    lx = legend_item(out, lx, y, ts, pal.zero, "zero", true, pal);
    legend_item(out, lx, y, ts, pal.square, "square", false, pal);
  }
}

void draw_cliff_overlay(RgbImage& out, const OverlayLayout& l, std::span<const PatchRect> patches,
                        std::span<const std::uint8_t> patch_valid, const std::array<BandState, 3>& bands) noexcept {
  draw_cliff_overlay(out, l, patches, patch_valid, bands, CliffPalette{});
}

void draw_cliff_overlay(RgbImage& out, const OverlayLayout& l, std::span<const PatchRect> patches,
                        std::span<const std::uint8_t> patch_valid, const std::array<BandState, 3>& bands,
                        const CliffPalette& pal) noexcept {
  const Rgb kValid = pal.valid, kInvalid = pal.invalid, kAmber = pal.amber, kGrey = pal.grey, kText = pal.text,
            kDark = pal.dark;
  const int s = l.scale;
  for (std::size_t i = 0; i < patches.size(); ++i) {
    const PatchRect& p = patches[i];
    const bool ok = i < patch_valid.size() && patch_valid[i] != 0;
    const Rgb c = ok ? kValid : kInvalid;
    const int x = static_cast<int>(l.canvas_x(p.x_px)), y = static_cast<int>(l.canvas_y(p.y_px));
    blend_rect(out, x, y, p.w_px * s, p.h_px * s, c, pal.patch_alpha);
    draw_rect(out, x, y, p.w_px * s, p.h_px * s, c, std::max(1, s / 2));
  }
  if (l.bars_height_px <= 0) return;
  static constexpr const char* kNames[3] = {"WATCHING", "WARNING", "PANIC"};
  const int gap = 2 * l.text_scale;
  const int bw = (l.width_px - 4 * gap) / 3;
  for (int b = 0; b < 3; ++b) {
    const BandState st = bands[static_cast<std::size_t>(b)];
    const Rgb c = st == BandState::kFlagged ? kInvalid : st == BandState::kInvalid ? kAmber : kGrey;
    const int x = gap + b * (bw + gap);
    fill_rect(out, x, l.bars_y_px + gap, bw, l.bars_height_px - 2 * gap, c);
    const std::string_view name = kNames[b];
    const int tx = x + (bw - text_width_px(name, l.text_scale)) / 2;
    draw_text(out, tx, l.bars_y_px + gap, name, st == BandState::kValid ? kText : kDark, l.text_scale);
  }
}

}  // namespace mvnav::viz
