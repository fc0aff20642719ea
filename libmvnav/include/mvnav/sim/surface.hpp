#pragma once
/// @file surface.hpp  What the floor looks like: reflectance as a function of the floor
/// position, filtered over a footprint (the renderer's anti-aliasing contract).
///
/// Coordinates are metres in the world (start) frame, on the floor plane. Values are
/// reflectances in [0, 1]; the renderer maps 1 to grey level 255.
#include "mvnav/export.hpp"
#include "mvnav/image.hpp"

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace mvnav::sim {

/// A floor surface. Implementations must be immutable after construction and safe for
/// concurrent readers.
///
/// Filtering contract: `sample(x, y, footprint)` is the mean reflectance over a region of
/// diameter about `footprint_m` around (x, y) — a point sample when the footprint is 0 —
/// so the renderer never aliases detail finer than its sample spacing.
class MVNAV_API Surface {
 public:
  virtual ~Surface() = default;

  /// Reflectance in [0, 1] at (x_m, y_m), averaged over a footprint of diameter footprint_m (>= 0).
  [[nodiscard]] virtual float sample(float x_m, float y_m, float footprint_m) const = 0;

  /// Converts a footprint diameter (m) into the key that sample_many() takes. The renderer
  /// calls this once per sample when it builds its tables (a sample's footprint on the
  /// floor does not change while the robot moves), so a surface can do its expensive
  /// per-footprint work (e.g. a log2 for the mip level) here. Default: the footprint itself.
  [[nodiscard]] virtual float filter_key(float footprint_m) const { return footprint_m; }

  /// Batch sampling: out[k] = sample(x[k], y[k], footprint whose filter_key() is key[k]).
  /// All spans have the same size. The default loops over sample() (valid because the
  /// default key is the footprint); fast surfaces override it.
  virtual void sample_many(std::span<const float> x_m, std::span<const float> y_m, std::span<const float> key,
                           std::span<float> out) const;
};

/// A uniform surface (e.g. plain white paper: no texture at all).
class MVNAV_API ConstantSurface final : public Surface {
 public:
  /// Precondition: 0 <= reflectance <= 1 (throws ConfigError otherwise).
  explicit ConstantSurface(float reflectance);
  [[nodiscard]] float sample(float, float, float) const override { return reflectance_; }
  void sample_many(std::span<const float> x_m, std::span<const float> y_m, std::span<const float> key,
                   std::span<float> out) const override;
  [[nodiscard]] float reflectance() const noexcept { return reflectance_; }

 private:
  float reflectance_;
};

/// An image tiled (repeated) over the floor, with its mip pyramid.
///
/// Texel (i, j) covers world [i, i+1) x [j, j+1) texels (texel_x_m by texel_y_m) from the
/// origin (origin_x_m, origin_y_m): image columns run along world +x and image rows along
/// world +y; the pattern repeats with the period width * texel_x by height * texel_y.
///
/// Storage is power-of-two sized so that wrapping is a bit mask: an image of another size
/// is first resampled (Catmull-Rom, periodic) to the next power of two up, keeping the
/// period exactly, so the texel shrinks accordingly (and to at least 8 texels each way).
/// Level k + 1 is the exact 2x2 box average of level k, down to 8 texels on the shorter
/// side. Texels are stored with 8 bits, as a photograph has them: procedural floors are
/// rounded to 1/255 of reflectance, a fixed pattern under half a grey level that moves
/// with the floor. (The renderer is bound by memory traffic; 8-bit texels render twice as
/// fast as 16-bit ones.)
///
/// Sampling is bilinear within a level and linear between levels (trilinear). The level
/// for a footprint of diameter D matches the spread of a box of width D: a bilinear tap
/// of level k has a standard deviation of texel_k / 2 and a box of width D one of
/// D / sqrt(12), so lod = log2(D / (sqrt(3) texel)).
///
/// sample_many() is vectorised (AVX2, chosen at run time, with a scalar fallback that
/// computes the same values).
class MVNAV_API MipTexture {
 public:
  /// Storage type of one texel (reflectance scaled to the type's full range).
  using Texel = std::uint8_t;
  /// Precondition: width, height in 1..16384, values.size() == width*height (row-major),
  /// texel_m > 0, a finite origin (m, start frame: where texel (0, 0)'s corner lies).
  /// Values are reflectances (clamped to [0, 1]). Throws ConfigError on bad arguments.
  MipTexture(int width_px, int height_px, std::span<const float> values, double texel_m, double origin_x_m = 0.0,
             double origin_y_m = 0.0);

  /// Stored (power-of-two) size, texels.
  [[nodiscard]] int width_px() const noexcept { return width_; }
  [[nodiscard]] int height_px() const noexcept { return height_; }
  /// Stored texel size, m (equal to the input's when its size was a power of two).
  [[nodiscard]] double texel_x_m() const noexcept { return texel_x_m_; }
  [[nodiscard]] double texel_y_m() const noexcept { return texel_y_m_; }
  [[nodiscard]] int level_count() const noexcept { return static_cast<int>(offset_.size()); }
  /// Level of detail for a footprint diameter (m), clamped to [0, level_count - 1].
  [[nodiscard]] float lod(float footprint_m) const noexcept;
  /// Trilinear sample at world (x, y) m and a level of detail from lod() (scalar path).
  [[nodiscard]] float sample_lod(float x_m, float y_m, float lod) const noexcept;
  /// Batch trilinear sampling (the renderer's hot loop); same values as sample_lod().
  void sample_many(std::span<const float> x_m, std::span<const float> y_m, std::span<const float> lod,
                   std::span<float> out) const noexcept;
  /// The same through the scalar path only (for tests of the vector path).
  void sample_many_scalar(std::span<const float> x_m, std::span<const float> y_m, std::span<const float> lod,
                          std::span<float> out) const noexcept;
  /// The texel value of `level` at (i, j) (wrapping), for tests.
  [[nodiscard]] float texel(int level, int i, int j) const noexcept;

 private:
  int width_ = 0;
  int height_ = 0;
  int log2_width_ = 0;
  double texel_x_m_ = 0.0;
  double texel_y_m_ = 0.0;
  float inv_texel_x_ = 0.0f;  ///< 1/m, level 0
  float inv_texel_y_ = 0.0f;
  float origin_u_ = 0.0f;  ///< the origin in level-0 texels, wrapped into one period
  float origin_v_ = 0.0f;
  float inv_lod_texel_ = 0.0f;  ///< 1 / (sqrt(3) * geometric-mean texel), 1/m
  std::vector<int> offset_{};   ///< start of each level in data_
  std::vector<Texel> data_{};  ///< all levels, 8x8 blocks (see surface.cpp), reflectance * max

};

/// A MipTexture as a Surface (the fast path: sample_many() is MipTexture::sample_many()).
class MVNAV_API TextureSurface final : public Surface {
 public:
  explicit TextureSurface(MipTexture texture);
  [[nodiscard]] float sample(float x_m, float y_m, float footprint_m) const override;
  [[nodiscard]] float filter_key(float footprint_m) const override { return texture_.lod(footprint_m); }
  void sample_many(std::span<const float> x_m, std::span<const float> y_m, std::span<const float> key,
                   std::span<float> out) const override;
  [[nodiscard]] const MipTexture& texture() const noexcept { return texture_; }

 private:
  MipTexture texture_;
};

/// How an image repeats over the floor.
enum class Tiling : std::uint8_t {
  kRepeat,  ///< plain repetition: a photograph that is not tileable shows seams
  kMirror,  ///< alternate copies mirrored: no seams (period doubled), at the price of mirror lines
};

/// A grey image (e.g. a photograph read with mvnav::av::read_image_gray) as a floor tiled
/// with texels of `texel_m` metres; grey 255 = reflectance 1. The image's centre lies at the
/// start-frame origin (so a seam or mirror line never runs down the middle of the first
/// frame), its columns along the start heading (+x), its rows along +y.
/// Throws ConfigError for an empty image or a non-positive texel size.
[[nodiscard]] MVNAV_API std::shared_ptr<const Surface> make_image_surface(const GrayImage& image, double texel_m,
                                                                Tiling tiling = Tiling::kMirror);

/// `inner` moved and turned under the robot: start-frame point p samples `inner` at
/// R(yaw_rad) p + (x_m, y_m). The simulator always starts at the origin, so a run from a
/// random start pose moves the floor instead. Footprints are rotation invariant, so filter
/// keys pass through. Safe for concurrent readers, like every Surface.
/// Throws ConfigError for a null `inner` or a non-finite offset.
[[nodiscard]] MVNAV_API std::shared_ptr<const Surface> make_moved_surface(std::shared_ptr<const Surface> inner, double x_m,
                                                                double y_m, double yaw_rad);

}  // namespace mvnav::sim
