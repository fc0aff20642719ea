#pragma once
/// @file surface.hpp  What the floor looks like: reflectance as a function of the floor
/// position, filtered over a footprint (the renderer's anti-aliasing contract).
///
/// Coordinates are metres in the world (start) frame, on the floor plane. Values are
/// reflectances in [0, 1]; the renderer maps 1 to grey level 255.
#include "mvnav/image.hpp"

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
class Surface {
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
class ConstantSurface final : public Surface {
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

/// A float image tiled (repeated) over the floor, with its mip pyramid.
///
/// Texel (i, j) covers world [i, i+1) x [j, j+1) times texel_m: image columns run along
/// world +x and image rows along world +y. Sampling is bilinear within a level and linear
/// between levels (trilinear), the level chosen so that one texel matches the footprint:
/// lod = log2(footprint / texel). Levels are box-filtered halvings of the one below with
/// the period kept exact (any image size, not only powers of two).
class MipTexture {
 public:
  /// Precondition: width, height > 0, values.size() == width*height, texel_m > 0.
  /// Values are reflectances (clamped to [0, 1]). Throws ConfigError on bad arguments.
  MipTexture(int width_px, int height_px, std::span<const float> values, double texel_m);

  [[nodiscard]] int width_px() const noexcept { return levels_.front().width; }
  [[nodiscard]] int height_px() const noexcept { return levels_.front().height; }
  [[nodiscard]] double texel_m() const noexcept { return texel_m_; }
  [[nodiscard]] int level_count() const noexcept { return static_cast<int>(levels_.size()); }
  /// Level of detail for a footprint diameter (m), clamped to [0, level_count - 1].
  [[nodiscard]] float lod(float footprint_m) const noexcept;
  /// Trilinear sample at world (x, y) m and a level of detail from lod().
  [[nodiscard]] float sample_lod(float x_m, float y_m, float lod) const noexcept;
  /// Batch trilinear sampling (the renderer's hot loop).
  void sample_many(std::span<const float> x_m, std::span<const float> y_m, std::span<const float> lod,
                   std::span<float> out) const noexcept;
  /// The texel value of `level` at (i, j) (wrapping), for tests.
  [[nodiscard]] float texel(int level, int i, int j) const noexcept;

 private:
  struct Level {
    int width = 0;
    int height = 0;
    int stride = 0;        ///< width + 1: one wrapped column so bilinear taps never wrap
    float inv_texel_x = 0;  ///< 1 / texel width of this level, 1/m
    float inv_texel_y = 0;  ///< 1 / texel height of this level, 1/m
    float inv_width = 0;
    float inv_height = 0;
    std::vector<float> data{};  ///< (height + 1) rows of stride; last row = row 0
  };
  [[nodiscard]] static float bilinear(const Level& l, float x_m, float y_m) noexcept;
  std::vector<Level> levels_{};
  double texel_m_ = 0.0;
  float inv_texel_m_ = 0.0f;
};

/// A MipTexture as a Surface (the fast path: sample_many() is MipTexture::sample_many()).
class TextureSurface final : public Surface {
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

/// A grey image (e.g. a photograph read with mvnav::av::read_image_gray) as a floor tiled
/// with texels of `texel_m` metres; grey 255 = reflectance 1.
/// Throws ConfigError for an empty image or a non-positive texel size.
[[nodiscard]] std::shared_ptr<const Surface> make_image_surface(const GrayImage& image, double texel_m);

}  // namespace mvnav::sim
