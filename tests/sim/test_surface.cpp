#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/sim/procedural.hpp"
#include "mvnav/sim/surface.hpp"

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

using namespace mvnav::sim;

namespace {

/// Texels are stored with 8 bits: half a step of rounding (plus float slack).
constexpr double kQuantum = 0.5 / 255.0 + 1e-6;

std::vector<float> random_image(int w, int h, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<float> v(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  for (float& x : v) x = u(rng);
  return v;
}

/// Mean of `n` point samples of the surface over one full period (a grid).
double period_mean(const MipTexture& t, double period_x, double period_y, float lod, int n) {
  double s = 0.0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      s += t.sample_lod(static_cast<float>((i + 0.37) * period_x / n), static_cast<float>((j + 0.61) * period_y / n), lod);
  return s / (static_cast<double>(n) * n);
}

}  // namespace

TEST_CASE("MipTexture: level 0 reproduces the texels at their centres and interpolates between them",
          "[sim][surface]") {
  const int w = 64, h = 32;
  const std::vector<float> img = random_image(w, h, 1);
  const double texel = 0.002;
  const MipTexture t(w, h, img, texel);
  REQUIRE(t.width_px() == 64);
  REQUIRE(t.height_px() == 32);
  REQUIRE(t.level_count() == 3);  // down to 8 texels on the short side
  for (int j = 0; j < h; j += 5) {
    for (int i = 0; i < w; i += 7) {
      const float x = static_cast<float>((i + 0.5) * texel);
      const float y = static_cast<float>((j + 0.5) * texel);
      CHECK(t.sample_lod(x, y, 0.0f) == Approx(img[static_cast<std::size_t>(j * w + i)]).margin(kQuantum));
      CHECK(t.texel(0, i, j) == Approx(img[static_cast<std::size_t>(j * w + i)]).margin(kQuantum));
    }
  }
  // Half way between two texel centres along x: their mean.
  const float xm = static_cast<float>(11.0 * texel), ym = static_cast<float>(4.5 * texel);
  CHECK(t.sample_lod(xm, ym, 0.0f) == Approx(0.5 * (img[4 * w + 10] + img[4 * w + 11])).margin(kQuantum));
}

TEST_CASE("MipTexture: the pattern repeats with its period, also for negative coordinates", "[sim][surface]") {
  const std::vector<float> img = random_image(32, 16, 2);
  const MipTexture t(32, 16, img, 0.01);
  const float px = 0.32f, py = 0.16f;
  for (const float lod : {0.0f, 0.6f, 1.0f}) {
    for (const float x : {0.0123f, 0.2f, 0.31f}) {
      for (const float y : {0.001f, 0.155f}) {
        const float v = t.sample_lod(x, y, lod);
        CHECK(t.sample_lod(x + px, y, lod) == Approx(v).margin(1e-4));
        CHECK(t.sample_lod(x - 3 * px, y + 2 * py, lod) == Approx(v).margin(1e-4));
        CHECK(t.sample_lod(x - px, y - py, lod) == Approx(v).margin(1e-4));
      }
    }
  }
}

TEST_CASE("MipTexture: levels are exact box averages and keep the mean", "[sim][surface]") {
  const int n = 64;
  const std::vector<float> img = random_image(n, n, 3);
  const MipTexture t(n, n, img, 0.001);
  for (int j = 0; j < 8; ++j)
    for (int i = 0; i < 8; ++i) {
      double s = 0.0;
      for (int b = 0; b < 4; ++b)
        for (int a = 0; a < 4; ++a) s += img[static_cast<std::size_t>((4 * j + b) * n + 4 * i + a)];
      CHECK(t.texel(2, i, j) == Approx(s / 16.0).margin(3 * kQuantum));  // three roundings
    }
  double mean = 0.0;
  for (const float v : img) mean += v;
  mean /= static_cast<double>(img.size());
  CHECK(period_mean(t, 0.064, 0.064, 0.0f, 128) == Approx(mean).margin(1e-3));
  CHECK(period_mean(t, 0.064, 0.064, 2.0f, 128) == Approx(mean).margin(1e-3));
}

TEST_CASE("MipTexture: the level of detail matches a box footprint", "[sim][surface]") {
  const std::vector<float> img = random_image(256, 256, 4);
  const MipTexture t(256, 256, img, 0.001);
  const float unit = static_cast<float>(std::sqrt(3.0) * 0.001);
  CHECK(t.lod(0.0f) == 0.0f);
  CHECK(t.lod(0.5f * unit) == 0.0f);
  CHECK(t.lod(unit) == Approx(0.0f).margin(1e-5));
  CHECK(t.lod(4.0f * unit) == Approx(2.0f).margin(1e-5));
  CHECK(t.lod(1e6f) == static_cast<float>(t.level_count() - 1));
  // More filtering, less variance.
  double var0 = 0.0, var3 = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const float x = 0.0137f * static_cast<float>(k), y = 0.0071f * static_cast<float>(k);
    var0 += std::pow(t.sample_lod(x, y, 0.0f) - 0.5, 2);
    var3 += std::pow(t.sample_lod(x, y, 3.0f) - 0.5, 2);
  }
  CHECK(var3 < 0.1 * var0);
}

TEST_CASE("MipTexture: an image of any size is resampled with its period kept", "[sim][surface]") {
  const int w = 45, h = 30;
  std::vector<float> img(static_cast<std::size_t>(w * h));
  // A smooth periodic pattern, so resampling is near-exact.
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i)
      img[static_cast<std::size_t>(j * w + i)] = static_cast<float>(
          0.5 + 0.3 * std::sin(2 * std::numbers::pi * (i + 0.5) / w) * std::cos(2 * std::numbers::pi * 2 * (j + 0.5) / h));
  const double texel = 0.004;
  const MipTexture t(w, h, img, texel);
  CHECK(t.width_px() == 64);
  CHECK(t.height_px() == 32);
  CHECK(t.texel_x_m() * t.width_px() == Approx(w * texel));
  CHECK(t.texel_y_m() * t.height_px() == Approx(h * texel));
  for (int j = 0; j < h; j += 3)
    for (int i = 0; i < w; i += 4) {
      const float x = static_cast<float>((i + 0.5) * texel), y = static_cast<float>((j + 0.5) * texel);
      CHECK(t.sample_lod(x, y, 0.0f) == Approx(img[static_cast<std::size_t>(j * w + i)]).margin(0.01));
      CHECK(t.sample_lod(x + static_cast<float>(w * texel), y, 0.0f) == Approx(t.sample_lod(x, y, 0.0f)).margin(1e-4));
    }
}

TEST_CASE("MipTexture: the batch (vector) path computes what the scalar path computes", "[sim][surface]") {
  const std::vector<float> img = random_image(512, 256, 5);
  const MipTexture t(512, 256, img, 0.0015);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> pos(-30.0f, 30.0f);
  std::uniform_real_distribution<float> lod(-1.0f, 7.5f);
  const std::size_t n = 1003;  // not a multiple of the vector width
  std::vector<float> x(n), y(n), l(n), a(n), b(n);
  for (std::size_t k = 0; k < n; ++k) {
    x[k] = pos(rng);
    y[k] = pos(rng);
    l[k] = t.lod(static_cast<float>(std::exp2(lod(rng))) * 0.0015f);
  }
  t.sample_many(x, y, l, a);
  t.sample_many_scalar(x, y, l, b);
  for (std::size_t k = 0; k < n; ++k) {
    CHECK(a[k] == Approx(b[k]).margin(1e-5));
    CHECK(b[k] == Approx(t.sample_lod(x[k], y[k], l[k])).margin(0.0));
  }
}

TEST_CASE("MipTexture and surfaces refuse bad arguments", "[sim][surface]") {
  const std::vector<float> img(16, 0.5f);
  CHECK_THROWS_AS(MipTexture(4, 4, img, 0.0), mvnav::ConfigError);
  CHECK_THROWS_AS(MipTexture(4, 5, img, 0.01), mvnav::ConfigError);
  CHECK_THROWS_AS(MipTexture(0, 4, img, 0.01), mvnav::ConfigError);
  CHECK_THROWS_AS(ConstantSurface(1.5f), mvnav::ConfigError);
  CHECK_THROWS_AS(make_image_surface(mvnav::GrayImage{}, 0.01), mvnav::ConfigError);
  CarpetParams c;
  c.size_px = 1000;
  CHECK_THROWS_AS(make_carpet_surface(c, 1), mvnav::ConfigError);
  TileParams tp;
  tp.grout_m = 0.5;
  CHECK_THROWS_AS(make_tile_surface(tp, 1), mvnav::ConfigError);
}

TEST_CASE("An image surface maps grey 255 to reflectance 1, centred on the origin, tiled or mirrored",
          "[sim][surface]") {
  mvnav::GrayImage img(16, 8, 0);
  for (int i = 0; i < 16; ++i) img.at(i, 3) = 255;  // row 3 white: world y in [-0.01, 0)
  img.at(2, 6) = 100;                                // one texel: world x in [-0.06, -0.05), y in [0.02, 0.03)
  const auto rep = make_image_surface(img, 0.01, Tiling::kRepeat);
  CHECK(rep->sample(0.003f, -0.005f, 0.0f) == Approx(1.0f).margin(1e-4));
  CHECK(rep->sample(0.003f, 0.005f, 0.0f) == Approx(0.0f).margin(1e-4));
  CHECK(rep->sample(0.003f + 0.16f, -0.005f - 0.08f, 0.0f) == Approx(1.0f).margin(1e-4));
  CHECK(rep->sample(-0.055f, 0.025f, 0.0f) == Approx(100.0f / 255.0f).margin(1e-4));
  const auto mir = make_image_surface(img, 0.01);  // mirrored by default: period 0.32 x 0.16
  CHECK(mir->sample(-0.055f, 0.025f, 0.0f) == Approx(100.0f / 255.0f).margin(1e-4));
  CHECK(mir->sample(-0.055f + 0.32f, 0.025f + 0.16f, 0.0f) == Approx(100.0f / 255.0f).margin(1e-4));
  // The mirrored copy to the right: texel 2 of the first copy reappears as texel 2*16-1-2 = 29.
  CHECK(mir->sample(-0.08f + 0.295f, 0.025f, 0.0f) == Approx(100.0f / 255.0f).margin(1e-4));
  CHECK(mir->sample(-0.055f + 0.16f, 0.025f, 0.0f) == Approx(0.0f).margin(1e-4));
}

TEST_CASE("MipTexture: the origin shifts the pattern", "[sim][surface]") {
  const std::vector<float> img = random_image(32, 32, 9);
  const MipTexture a(32, 32, img, 0.01);
  const MipTexture b(32, 32, img, 0.01, -0.123, 0.456);
  for (const float x : {0.0f, 0.05f, -0.3f})
    for (const float y : {0.0f, 0.07f})
      CHECK(b.sample_lod(x, y, 0.5f) == Approx(a.sample_lod(x + 0.123f, y - 0.456f, 0.5f)).margin(1e-4));
}

TEST_CASE("Procedural surfaces are deterministic from the seed and have the documented statistics",
          "[sim][surface]") {
  for (const SurfaceKind kind : {SurfaceKind::kCarpet, SurfaceKind::kTiles, SurfaceKind::kGlossy}) {
    INFO(to_string(kind));
    const auto a = make_procedural_surface(kind, 11, 256);
    const auto b = make_procedural_surface(kind, 11, 256);
    const auto c = make_procedural_surface(kind, 12, 256);
    int differ = 0;
    double s = 0.0, s2 = 0.0;
    const int n = 4000;
    for (int k = 0; k < n; ++k) {
      const float x = 0.00731f * static_cast<float>(k), y = 0.00419f * static_cast<float>(k % 977);
      const float va = a->sample(x, y, 0.0f);
      CHECK(va == b->sample(x, y, 0.0f));
      if (std::abs(va - c->sample(x, y, 0.0f)) > 1e-4f) ++differ;
      CHECK(va >= 0.0f);
      CHECK(va <= 1.0f);
      s += va;
      s2 += static_cast<double>(va) * va;
    }
    CHECK(differ > n / 2);
    const double mean = s / n, sd = std::sqrt(s2 / n - mean * mean);
    switch (kind) {
      case SurfaceKind::kCarpet:
        CHECK(mean == Approx(CarpetParams{}.mean).margin(0.02));
        CHECK(sd > 0.07);  // point samples of the bilinear texture: a bit below the texel contrast
        break;
      case SurfaceKind::kGlossy:
        CHECK(mean == Approx(GlossyParams{}.mean).margin(0.01));
        CHECK(sd < 0.04);
        break;
      default:
        CHECK(mean == Approx(TileParams{}.tile_mean).margin(0.05));
        break;
    }
  }
  const auto paper = make_procedural_surface(SurfaceKind::kPaper, 1);
  CHECK(paper->sample(0.3f, -2.0f, 0.01f) == Approx(PaperParams{}.reflectance));
}

TEST_CASE("Tiles have dark grout lines on the joints", "[sim][surface]") {
  const TileParams p;
  const auto t = make_tile_surface(p, 3);
  for (int k = 0; k < 5; ++k) {
    const auto joint = static_cast<float>(k * p.tile_m);
    const auto mid = static_cast<float>((k + 0.5) * p.tile_m);
    CHECK(t->sample(joint, mid, 0.0f) < p.grout + 0.08f);
    CHECK(t->sample(mid, joint, 0.0f) < p.grout + 0.08f);
    CHECK(t->sample(mid, mid, 0.0f) > p.tile_mean - 0.15f);
  }
}

TEST_CASE("Surface kinds round-trip through their names", "[sim][surface]") {
  for (const SurfaceKind k : {SurfaceKind::kCarpet, SurfaceKind::kTiles, SurfaceKind::kGlossy, SurfaceKind::kPaper})
    CHECK(surface_kind_from_string(to_string(k)) == k);
  CHECK_FALSE(surface_kind_from_string("marble").has_value());
}

TEST_CASE("make_moved_surface samples the inner surface at R(yaw) p + t", "[sim][surface]") {
  const auto inner = mvnav::sim::make_procedural_surface(mvnav::sim::SurfaceKind::kCarpet, 5, 256);
  const double x0 = 0.7, y0 = -1.3, yaw0 = 0.6;
  const auto moved = mvnav::sim::make_moved_surface(inner, x0, y0, yaw0);
  const float c = static_cast<float>(std::cos(yaw0)), s = static_cast<float>(std::sin(yaw0));
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  std::vector<float> xs, ys, keys, got(64);
  for (int k = 0; k < 64; ++k) {
    const float x = u(rng), y = u(rng);
    const float fx = c * x - s * y + static_cast<float>(x0), fy = s * x + c * y + static_cast<float>(y0);
    CHECK(moved->sample(x, y, 0.002f) == inner->sample(fx, fy, 0.002f));
    xs.push_back(x);
    ys.push_back(y);
    keys.push_back(moved->filter_key(0.002f));
  }
  CHECK(moved->filter_key(0.002f) == inner->filter_key(0.002f));
  moved->sample_many(xs, ys, keys, got);
  // The batch path may vectorise its arithmetic: equal to float rounding.
  for (std::size_t k = 0; k < got.size(); ++k)
    CHECK(got[k] == Approx(moved->sample(xs[k], ys[k], 0.002f)).margin(1e-5));
  CHECK_THROWS_AS(mvnav::sim::make_moved_surface(nullptr, 0, 0, 0), mvnav::ConfigError);
  CHECK_THROWS_AS(mvnav::sim::make_moved_surface(inner, std::nan(""), 0, 0), mvnav::ConfigError);
}
