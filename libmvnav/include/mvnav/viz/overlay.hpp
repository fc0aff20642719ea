#pragma once
/// @file overlay.hpp  The camera-view pictures of the thesis' applications (Fig 6.3, 6.5) as
/// RGB images: the frame with the macroblock grid, every motion vector as an arrow coloured
/// by its vote and by whether the outlier gate kept it, the vanishing point and the virtual
/// square (Eq 4.11, Fig 5.2), and a text panel with the frame's motion class, step and
/// accumulated distance/angle plus a legend. A hook draws the precipice detector's 3 x 5
/// patches and its WATCHING/WARNING/PANIC bars from plain arrays.
///
/// Layout (OverlayLayout): the frame is scaled by an integer factor; above it a margin of
/// grey shows the part of the virtual square and the vanishing point that lie above the
/// image (the thesis rig's vanishing point is 35 px above the top row); below it an optional
/// strip of status bars and the text panel. The canvas size depends only on the frame size,
/// the geometry and the style, so every frame of a video has the same size (both even, as
/// YUV 4:2:0 encoders need).
///
/// Pure: no I/O. Not thread-safe for one output image.
#include "mvnav/export.hpp"
#include "mvnav/geometry.hpp"
#include "mvnav/image.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/viz/canvas.hpp"
#include "mvnav/vodometry.hpp"

#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <string>

namespace mvnav::viz {

/// Colours of the overlay. The vector colours are saturated, so they never occur in the
/// grey frame or the (blended, grey) grid.
struct MVNAV_API OverlayPalette {
  Rgb forward{40, 220, 60};     ///< voted FORWARD and kept
  Rgb backward{255, 140, 0};    ///< voted BACKWARD and kept
  Rgb left{30, 140, 255};       ///< voted LEFT and kept
  Rgb right{230, 50, 230};      ///< voted RIGHT and kept
  Rgb gated{255, 30, 30};       ///< voted for the winner, rejected by the outlier gate
  Rgb unused{160, 160, 40};     ///< not voting: outside the area, future reference, leaves the frame
  Rgb zero{255, 255, 255};      ///< zero vector (a dot)
  Rgb square{0, 230, 230};      ///< the virtual square and the vanishing point
  Rgb area{250, 250, 120};      ///< top of the evaluated area
  Rgb grid{255, 255, 255};      ///< macroblock grid (blended at grid_alpha)
  Rgb text{240, 240, 240};
  Rgb panel{24, 24, 28};        ///< text panel background
  Rgb margin{64, 64, 64};       ///< margin above the frame, and the frame when there is no picture
  /// Voters for a class that lost the vote: their class colour mixed this much with the panel.
  double loser_dim = 0.55;
  double grid_alpha = 0.22;
};

/// Drawing options.
struct MVNAV_API OverlayStyle {
  int scale = 0;        ///< frame upscale factor (>= 1); 0 = auto: ceil(640 / width), at most 4
  int text_scale = 0;   ///< font scale (>= 1); 0 = auto: 2 when the canvas is >= 560 px wide, else 1
  bool grid = true;     ///< macroblock grid
  bool virtual_square = true;  ///< virtual square, vanishing point and the evaluated area's top
  double arrow_gain = 1.0;     ///< arrows drawn this many times the vector's length (> 0)
  int max_margin_px = 48;      ///< at most this many frame pixels of margin above the frame
  bool status_bars = false;    ///< reserve the strip of the precipice detector's three bars
  bool legend = true;          ///< legend lines in the panel
  /// Text lines reserved below the odometry panel (and its legend) for a caller's own
  /// lines, e.g. the cliff overlay's state and legend (0..16). OverlayLayout::extra_y_px
  /// is their top.
  int extra_panel_lines = 0;
  OverlayPalette palette{};
  /// Throws ConfigError naming the field when a value is out of range.
  void validate() const;
};

/// Where things go on the canvas.
struct OverlayLayout {
  int scale = 1;          ///< frame px -> canvas px
  int text_scale = 1;
  int width_px = 0;       ///< canvas size (even)
  int height_px = 0;
  int frame_x_px = 0;     ///< canvas position of the frame's top-left corner
  int frame_y_px = 0;
  int frame_width_px = 0;   ///< frame size, frame px
  int frame_height_px = 0;
  int bars_y_px = 0;      ///< top of the status-bar strip (height bars_height_px; 0 when none)
  int bars_height_px = 0;
  int panel_y_px = 0;     ///< top of the text panel (it runs to the bottom)
  int extra_y_px = 0;     ///< top of the OverlayStyle::extra_panel_lines lines (their count in extra_lines)
  int extra_lines = 0;
  /// Canvas position of frame point (u, v), frame px (sub-pixel; the corner convention of
  /// motion_field.hpp is kept: frame pixel (i, j) covers canvas [x0 + i s, x0 + (i+1) s)).
  [[nodiscard]] double canvas_x(double u_px) const noexcept { return frame_x_px + u_px * scale; }
  [[nodiscard]] double canvas_y(double v_px) const noexcept { return frame_y_px + v_px * scale; }
};

/// The layout for frames of this geometry's size. Throws ConfigError for a bad style.
[[nodiscard]] MVNAV_API OverlayLayout overlay_layout(const CameraGeometry& geometry, const OverlayStyle& style = {});

/// The text of one frame's panel.
struct OdometryOverlayText {
  std::int64_t frame_index = 0;
  double time_s = 0.0;
  PictureType type = PictureType::kUnknown;
  StepStatus status = StepStatus::kNoVectors;
  MotionClass motion = MotionClass::kStop;
  int valid_blocks = 0;       ///< kept voters
  double step_m = 0.0;        ///< this frame's signed forward step
  double step_rad = 0.0;      ///< this frame's signed turn, CCW positive
  double distance_m = 0.0;    ///< accumulated
  double turn_rad = 0.0;      ///< accumulated
  double x_m = 0.0;           ///< pose of the rotation centre
  double y_m = 0.0;
  double yaw_rad = 0.0;
};

/// How one vector is drawn.
enum class ArrowKind : std::uint8_t { kKept, kGated, kLoser, kUnused, kZero };
/// Classifies one vector record: kZero for a zero vector; kUnused when it did not vote (or
/// no record); kKept when kept; kGated when it voted for the winner but was rejected;
/// kLoser when it voted for another class.
[[nodiscard]] MVNAV_API ArrowKind arrow_kind(const BlockVector& v, const VectorVote* record, MotionClass winner) noexcept;
/// The colour a vector is drawn with (see OverlayPalette).
[[nodiscard]] MVNAV_API Rgb arrow_colour(ArrowKind kind, MotionClass vote, const OverlayPalette& palette) noexcept;

/// Paints odometry overlays of one stream (one camera geometry).
class MVNAV_API OdometryOverlay {
 public:
  /// @param geometry           the camera the fields come from (frame size, centre, v_y)
  /// @param eval_top_fraction  VOdometryParams::eval_top_fraction, drawn as a line
  /// Throws ConfigError for a bad style.
  explicit OdometryOverlay(const CameraGeometry& geometry, const OverlayStyle& style = {},
                           double eval_top_fraction = 0.5);

  [[nodiscard]] const OverlayLayout& layout() const noexcept { return layout_; }
  [[nodiscard]] const OverlayStyle& style() const noexcept { return style_; }

  /// Paints one frame into `out` (resized to the layout; storage reused).
  /// @param luma            the decoded frame (its size must be the geometry's), or an
  ///                        empty image for "no picture" (a flat background)
  /// @param field           the frame's vectors
  /// @param classification  the frame's per-vector records (StepDebug::classification),
  ///                        or nullptr: every vector is drawn as unused. Records are matched
  ///                        to vectors by index; a size mismatch draws them unused too.
  /// Throws ConfigError when a non-empty luma's size differs from the geometry's.
  void render(const GrayImage& luma, const MotionField& field, const Classification* classification,
              const OdometryOverlayText& text, RgbImage& out) const;
  [[nodiscard]] RgbImage render(const GrayImage& luma, const MotionField& field,
                                const Classification* classification, const OdometryOverlayText& text) const;
  /// Paints one frame of the planar method: its inliers in the colour of the step's dominant
  /// motion, its outliers in the gated colour ("outlier" in the legend), the rest unused.
  /// @param uses  PlanarEstimator::estimate()'s per-vector output; another size (e.g. empty)
  ///              draws every vector unused. The panel counts inliers and outliers.
  void render_planar(const GrayImage& luma, const MotionField& field, std::span<const PlanarVectorUse> uses,
                     MotionClass dominant, const OdometryOverlayText& text, RgbImage& out) const;

 private:
  struct Mark {
    ArrowKind kind;
    MotionClass vote;
  };
  void render_marks(const GrayImage& luma, const MotionField& field, const std::function<Mark(std::size_t)>& mark_of,
                    const std::string& votes, bool planar_legend, const OdometryOverlayText& text,
                    RgbImage& out) const;
  CameraGeometry geometry_;
  OverlayStyle style_;
  OverlayLayout layout_;
  double eval_top_v_px_ = 0.0;
};

/// One precipice patch, frame px: [x, x+w) x [y, y+h).
struct PatchRect {
  int x_px = 0;
  int y_px = 0;
  int w_px = 0;
  int h_px = 0;
};

/// Colours of the cliff overlay (draw_cliff_overlay).
struct CliffPalette {
  Rgb valid{40, 220, 60};     ///< valid patch (shade and outline)
  Rgb invalid{255, 40, 40};   ///< invalid patch; flagged band's bar
  Rgb amber{255, 170, 0};     ///< bar of a band invalid this frame, not (yet) flagged
  Rgb grey{90, 90, 90};       ///< bar of a valid band
  Rgb text{240, 240, 240};    ///< bar label on grey
  Rgb dark{16, 16, 16};       ///< bar label on amber / red
  double patch_alpha = 0.3;   ///< opacity of the patch shading, [0, 1]
};

/// State of one band's status bar.
enum class BandState : std::uint8_t {
  kValid,    ///< band valid this frame
  kInvalid,  ///< band invalid this frame, not (yet) flagged
  kFlagged,  ///< band flagged (WATCHING / WARNING / PANIC raised)
};

/// The precipice detector's picture (thesis Fig 6.5), over an overlay already rendered
/// with `layout`: each patch outlined and shaded (valid: green, invalid: red, alpha 0.3),
/// and, when the layout has a status strip, three bars WATCHING / WARNING / PANIC (grey
/// valid, amber invalid, red flagged). A hook for mvnav-cliff: plain arrays, no detector type.
/// @param patch_valid  one entry per patch, non-zero = valid; missing entries count invalid
MVNAV_API void draw_cliff_overlay(RgbImage& out, const OverlayLayout& layout, std::span<const PatchRect> patches,
                        std::span<const std::uint8_t> patch_valid, const std::array<BandState, 3>& bands) noexcept;
/// Same with the colours of `palette` (the overload above uses CliffPalette{}).
MVNAV_API void draw_cliff_overlay(RgbImage& out, const OverlayLayout& layout, std::span<const PatchRect> patches,
                        std::span<const std::uint8_t> patch_valid, const std::array<BandState, 3>& bands,
                        const CliffPalette& palette) noexcept;

}  // namespace mvnav::viz
