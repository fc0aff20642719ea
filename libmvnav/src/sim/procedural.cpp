#include "mvnav/sim/procedural.hpp"

#include "random.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace mvnav::sim {

namespace {

void check_size(int size_px, const char* what) {
  if (size_px < 64 || size_px > 8192 || (size_px & (size_px - 1)) != 0)
    throw ConfigError(fmt::format("{}: texture size must be a power of two in 64..8192, got {}", what, size_px));
}

void check_positive(double v, const char* what, const char* field) {
  if (!(v > 0.0) || !std::isfinite(v)) throw ConfigError(fmt::format("{}: {} must be positive, got {}", what, field, v));
}

void check_unit(float v, const char* what, const char* field) {
  if (!(v >= 0.0f && v <= 1.0f)) throw ConfigError(fmt::format("{}: {} must be in [0, 1], got {}", what, field, v));
}

/// Adds one octave of periodic value noise to `buf` (n x n, n a multiple of cell): lattice
/// values uniform in [-1, 1] every `cell` texels, C1 (smoothstep) interpolation between
/// them, evaluated at texel centres. cell == 1 gives independent values per texel.
void add_value_noise(std::vector<float>& buf, int n, int cell, float amplitude, std::uint64_t seed,
                     std::uint64_t octave) {
  const int g = n / cell;
  std::vector<float> lattice(static_cast<std::size_t>(g) * static_cast<std::size_t>(g));
  for (int j = 0; j < g; ++j)
    for (int i = 0; i < g; ++i)
      lattice[static_cast<std::size_t>(j * g + i)] = static_cast<float>(
          2.0 * detail::to_unit(detail::hash(seed, octave, static_cast<std::uint64_t>(i), static_cast<std::uint64_t>(j))) -
          1.0);
  // Per-coordinate lattice cell and fade weight (the same for rows and columns).
  std::vector<int> i0(static_cast<std::size_t>(n));
  std::vector<float> fade(static_cast<std::size_t>(n));
  for (int x = 0; x < n; ++x) {
    const double gx = (x + 0.5) / cell - 0.5;
    const double fl = std::floor(gx);
    const double f = gx - fl;
    i0[static_cast<std::size_t>(x)] = (static_cast<int>(fl) + g) % g;
    fade[static_cast<std::size_t>(x)] = static_cast<float>(f * f * (3.0 - 2.0 * f));
  }
  for (int y = 0; y < n; ++y) {
    const int j0 = i0[static_cast<std::size_t>(y)];
    const int j1 = (j0 + 1) % g;
    const float fy = fade[static_cast<std::size_t>(y)];
    const float* r0 = lattice.data() + static_cast<std::ptrdiff_t>(j0) * g;
    const float* r1 = lattice.data() + static_cast<std::ptrdiff_t>(j1) * g;
    float* out = buf.data() + static_cast<std::ptrdiff_t>(y) * n;
    for (int x = 0; x < n; ++x) {
      const int a = i0[static_cast<std::size_t>(x)];
      const int b = a + 1 == g ? 0 : a + 1;
      const float fx = fade[static_cast<std::size_t>(x)];
      const float top = r0[a] + fx * (r0[b] - r0[a]);
      const float bot = r1[a] + fx * (r1[b] - r1[a]);
      out[x] += amplitude * (top + fy * (bot - top));
    }
  }
}

/// Rescales `buf` to the given mean and standard deviation, clamped to [0, 1].
void normalise(std::vector<float>& buf, float mean, float stddev) {
  double s = 0.0;
  double s2 = 0.0;
  for (const float v : buf) {
    s += v;
    s2 += static_cast<double>(v) * v;
  }
  const double n = static_cast<double>(buf.size());
  const double m = s / n;
  const double sd = std::sqrt(std::max(1e-20, s2 / n - m * m));
  const double k = stddev / sd;
  for (float& v : buf) v = std::clamp(static_cast<float>(mean + k * (v - m)), 0.0f, 1.0f);
}

struct Octave {
  int cell;
  float amplitude;
};

std::vector<float> noise_texture(int n, std::span<const Octave> octaves, std::uint64_t seed, std::uint64_t stream) {
  std::vector<float> buf(static_cast<std::size_t>(n) * static_cast<std::size_t>(n), 0.0f);
  std::uint64_t o = stream * 64;
  for (const Octave& oct : octaves)
    if (oct.cell <= n) add_value_noise(buf, n, oct.cell, oct.amplitude, seed, o++);
  return buf;
}

/// Fraction of [a, b) covered by bands [k p - g/2, k p + g/2] (all integers k), exactly.
double band_coverage(double a, double b, double p, double g) {
  // Primitive of the band indicator after shifting bands to [k p, k p + g].
  auto prim = [p, g](double x) {
    const double s = x + 0.5 * g;
    const double k = std::floor(s / p);
    return k * g + std::min(s - k * p, g);
  };
  return (prim(b) - prim(a)) / (b - a);
}

}  // namespace

std::string_view to_string(SurfaceKind kind) noexcept {
  switch (kind) {
    case SurfaceKind::kCarpet: return "carpet";
    case SurfaceKind::kTiles: return "tiles";
    case SurfaceKind::kGlossy: return "glossy";
    case SurfaceKind::kPaper: return "paper";
  }
  return "?";
}

std::optional<SurfaceKind> surface_kind_from_string(std::string_view name) noexcept {
  for (const SurfaceKind k : {SurfaceKind::kCarpet, SurfaceKind::kTiles, SurfaceKind::kGlossy, SurfaceKind::kPaper})
    if (to_string(k) == name) return k;
  return std::nullopt;
}

SurfaceKind parse_surface_kind(std::string_view name, std::string_view label) {
  const auto kind = surface_kind_from_string(name);
  if (!kind) throw ConfigError(fmt::format("{} '{}': expected carpet, tiles, glossy or paper", label, name));
  return *kind;
}

void CarpetParams::validate() const {
  check_size(size_px, "carpet surface");
  check_positive(texel_m, "carpet surface", "texel size (m)");
  check_unit(mean, "carpet surface", "mean");
  check_unit(contrast, "carpet surface", "contrast");
}

void TileParams::validate() const {
  check_size(size_px, "tile surface");
  check_positive(tile_m, "tile surface", "tile size (m)");
  if (tiles_per_period < 1 || tiles_per_period > 64)
    throw ConfigError(fmt::format("tile surface: tiles per period must be in 1..64, got {}", tiles_per_period));
  check_positive(grout_m, "tile surface", "grout width (m)");
  if (!(grout_m < tile_m)) throw ConfigError("tile surface: the grout must be narrower than a tile");
  check_unit(tile_mean, "tile surface", "tile mean");
  check_unit(tile_shade, "tile surface", "tile shade");
  check_unit(tile_texture, "tile surface", "tile texture");
  check_unit(grout, "tile surface", "grout reflectance");
}

void GlossyParams::validate() const {
  check_size(size_px, "glossy surface");
  check_positive(texel_m, "glossy surface", "texel size (m)");
  check_unit(mean, "glossy surface", "mean");
  check_unit(contrast, "glossy surface", "contrast");
}

void PaperParams::validate() const { check_unit(reflectance, "paper surface", "reflectance"); }

std::shared_ptr<const Surface> make_carpet_surface(const CarpetParams& p, std::uint64_t seed) {
  p.validate();
  // Finest octaves strongest: pile-like grain with some mottling on top.
  const Octave octaves[] = {{1, 1.0f}, {2, 0.8f}, {4, 0.55f}, {8, 0.35f}, {32, 0.35f}, {128, 0.25f}};
  std::vector<float> buf = noise_texture(p.size_px, octaves, seed, 1);
  normalise(buf, p.mean, p.contrast);
  return std::make_shared<TextureSurface>(MipTexture(p.size_px, p.size_px, buf, p.texel_m));
}

std::shared_ptr<const Surface> make_tile_surface(const TileParams& p, std::uint64_t seed) {
  p.validate();
  const int n = p.size_px;
  const double texel = p.tile_m * p.tiles_per_period / n;
  // Fine texture of the tile glaze (and of the grout), zero mean, unit-ish spread.
  const Octave fine[] = {{1, 0.6f}, {2, 1.0f}, {4, 0.8f}, {16, 0.5f}};
  std::vector<float> grain = noise_texture(n, fine, seed, 2);
  normalise(grain, 0.5f, 0.1f);  // std 0.1 around 0.5; rescaled to tile_texture below
  // Per-tile shades, standard deviation tile_shade (uniform distribution).
  std::vector<float> shade(static_cast<std::size_t>(p.tiles_per_period * p.tiles_per_period));
  for (std::size_t k = 0; k < shade.size(); ++k)
    shade[k] = static_cast<float>((2.0 * detail::to_unit(detail::hash(seed, 3, k)) - 1.0) * std::sqrt(3.0) * p.tile_shade);
  std::vector<float> cov(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) cov[static_cast<std::size_t>(i)] = static_cast<float>(
      band_coverage(i * texel, (i + 1) * texel, p.tile_m, p.grout_m));
  std::vector<float> buf(static_cast<std::size_t>(n) * static_cast<std::size_t>(n));
  const float grain_scale = p.tile_texture / 0.1f;
  for (int j = 0; j < n; ++j) {
    const int tj = std::min(static_cast<int>((j + 0.5) * texel / p.tile_m), p.tiles_per_period - 1);
    for (int i = 0; i < n; ++i) {
      const int ti = std::min(static_cast<int>((i + 0.5) * texel / p.tile_m), p.tiles_per_period - 1);
      const std::size_t k = static_cast<std::size_t>(j) * static_cast<std::size_t>(n) + static_cast<std::size_t>(i);
      const float g = grain_scale * (grain[k] - 0.5f);
      const float cx = cov[static_cast<std::size_t>(i)];
      const float cy = cov[static_cast<std::size_t>(j)];
      const float grout_cover = 1.0f - (1.0f - cx) * (1.0f - cy);  // the union of the two line sets
      const float tile = p.tile_mean + shade[static_cast<std::size_t>(tj * p.tiles_per_period + ti)] + g;
      const float grout = p.grout + 2.0f * g;
      buf[k] = std::clamp(grout_cover * grout + (1.0f - grout_cover) * tile, 0.0f, 1.0f);
    }
  }
  return std::make_shared<TextureSurface>(MipTexture(n, n, buf, texel));
}

std::shared_ptr<const Surface> make_glossy_surface(const GlossyParams& p, std::uint64_t seed) {
  p.validate();
  const Octave octaves[] = {{1, 0.12f}, {4, 0.3f}, {16, 0.6f}, {64, 1.0f}, {256, 0.8f}};
  std::vector<float> buf = noise_texture(p.size_px, octaves, seed, 4);
  normalise(buf, p.mean, p.contrast);
  return std::make_shared<TextureSurface>(MipTexture(p.size_px, p.size_px, buf, p.texel_m));
}

std::shared_ptr<const Surface> make_paper_surface(const PaperParams& p) {
  p.validate();
  return std::make_shared<ConstantSurface>(p.reflectance);
}

std::shared_ptr<const Surface> make_procedural_surface(SurfaceKind kind, std::uint64_t seed, int size_px) {
  switch (kind) {
    case SurfaceKind::kCarpet: {
      CarpetParams p;
      if (size_px > 0) p.size_px = size_px;
      return make_carpet_surface(p, seed);
    }
    case SurfaceKind::kTiles: {
      TileParams p;
      if (size_px > 0) {
        // Keep the texel (and so the look) the same: fewer tiles per period.
        p.tiles_per_period = std::max(1, p.tiles_per_period * size_px / p.size_px);
        p.size_px = size_px;
      }
      return make_tile_surface(p, seed);
    }
    case SurfaceKind::kGlossy: {
      GlossyParams p;
      if (size_px > 0) p.size_px = size_px;
      return make_glossy_surface(p, seed);
    }
    case SurfaceKind::kPaper: return make_paper_surface();
  }
  throw ConfigError("unknown surface kind");
}

}  // namespace mvnav::sim
