#pragma once
/// @file procedural.hpp  Procedural floor surfaces, deterministic from a seed.
///
/// Every textured kind is baked once into a periodic MipTexture (so rendering costs the
/// same as for a photograph, and the mip pyramid gives exact box-filtered minification).
/// Periods are about 2 m: far larger than any frame-to-frame motion, so the repetition
/// cannot fool a motion search.
#include "mvnav/export.hpp"
#include "mvnav/sim/surface.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <string_view>

namespace mvnav::sim {

/// The procedural floors of the thesis' experiments (Chapter VII) plus plain paper.
enum class SurfaceKind : std::uint8_t {
  kCarpet,  ///< fine carpet-like multi-octave noise (the well-textured floor)
  kTiles,   ///< 30 cm tiles with dark grout lines, slight per-tile shade, little texture
  kGlossy,  ///< low-contrast smooth floor (polished / glossy)
  kPaper,   ///< plain white paper: no texture at all
};

/// "carpet", "tiles", "glossy", "paper".
[[nodiscard]] MVNAV_API std::string_view to_string(SurfaceKind kind) noexcept;
/// Inverse of to_string(); nullopt for an unknown name.
[[nodiscard]] MVNAV_API std::optional<SurfaceKind> surface_kind_from_string(std::string_view name) noexcept;
/// surface_kind_from_string() for a name a person typed: throws ConfigError "<label>
/// '<name>': expected carpet, tiles, glossy or paper" for an unknown one.
[[nodiscard]] MVNAV_API SurfaceKind parse_surface_kind(std::string_view name, std::string_view label);

/// Carpet: sum of periodic value-noise octaves from 1 to 128 texels, finest strongest.
struct MVNAV_API CarpetParams {
  int size_px = 2048;       ///< texture size (power of two, 64..8192); period = size * texel
  double texel_m = 0.001;   ///< texel size, m (finest fibre detail)
  float mean = 0.45f;       ///< mean reflectance
  float contrast = 0.13f;   ///< reflectance standard deviation at texel level
  /// Throws ConfigError naming the field.
  void validate() const;
};

/// Tiles: square tiles of tile_m with grout lines of grout_m centred on the joints.
struct MVNAV_API TileParams {
  int size_px = 2048;          ///< texture size (power of two, 64..8192)
  double tile_m = 0.30;        ///< tile edge length, m
  int tiles_per_period = 6;    ///< tiles along each side of one texture period (texel = tile*n/size)
  double grout_m = 0.004;      ///< grout line width, m
  float tile_mean = 0.72f;     ///< mean tile reflectance
  float tile_shade = 0.03f;    ///< standard deviation of the per-tile shade
  float tile_texture = 0.012f; ///< standard deviation of the fine texture on a tile
  float grout = 0.30f;         ///< grout reflectance
  void validate() const;
};

/// Glossy: smooth, low-contrast mottling (octaves 4..256 texels) with a faint fine grain.
struct MVNAV_API GlossyParams {
  int size_px = 2048;
  double texel_m = 0.001;
  float mean = 0.55f;
  float contrast = 0.025f;  ///< reflectance standard deviation
  void validate() const;
};

/// Plain white paper.
struct MVNAV_API PaperParams {
  float reflectance = 0.92f;
  void validate() const;
};

[[nodiscard]] MVNAV_API std::shared_ptr<const Surface> make_carpet_surface(const CarpetParams& params, std::uint64_t seed);
[[nodiscard]] MVNAV_API std::shared_ptr<const Surface> make_tile_surface(const TileParams& params, std::uint64_t seed);
[[nodiscard]] MVNAV_API std::shared_ptr<const Surface> make_glossy_surface(const GlossyParams& params, std::uint64_t seed);
[[nodiscard]] MVNAV_API std::shared_ptr<const Surface> make_paper_surface(const PaperParams& params = {});
/// A procedural surface of `kind` with default parameters; `size_px` (0 = default) sets the
/// baked texture size (smaller is faster to build, e.g. for tests; the texel stays the same).
[[nodiscard]] MVNAV_API std::shared_ptr<const Surface> make_procedural_surface(SurfaceKind kind, std::uint64_t seed,
                                                                     int size_px = 0);

}  // namespace mvnav::sim
