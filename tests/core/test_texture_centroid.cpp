// Texture centroids: where in its block a vector measures the motion (texture_centroid.hpp).
#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/image.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/texture_centroid.hpp"
#include "texture_centroid_sums.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace {

mvnav::BlockVector block_at(int col, int row) {
  mvnav::BlockVector v;
  v.source = -1;
  v.dst_x = static_cast<std::int16_t>(col * 16 + 8);
  v.dst_y = static_cast<std::int16_t>(row * 16 + 8);
  v.src_x = v.dst_x;
  v.src_y = v.dst_y;
  v.motion_scale = 4;
  return v;
}

mvnav::MotionField field_of(int w, int h, std::initializer_list<mvnav::BlockVector> vs) {
  mvnav::MotionField f(w, h);
  f.reset(1, 0.1, mvnav::PictureType::kP, w, h);
  for (const auto& v : vs) f.add(v);
  return f;
}

}  // namespace

TEST_CASE("texture centroids: a bar puts the point on the bar, a flat block at the centre", "[core][centroid]") {
  // 80x48 picture of grey 100. Block (1, 1) (columns and rows 16..31, centre (24, 24)) holds
  // a horizontal bar of 200 on rows 26-27, columns 18-29. Its central differences down the
  // columns are +-50 on rows 25, 26, 27, 28 (centres 25.5 .. 28.5): the centroid is v = 27,
  // 3 px below the centre; across, the bar's ends give +-50 at columns 17, 18 and 29, 30,
  // symmetric about u = 24. Block (3, 1) (columns 48..63, centre (56, 24)) holds a vertical
  // bar on columns 50-51, rows 18-29: u = 51 (5 px left), v at the centre. Block (0, 0) is flat.
  mvnav::GrayImage img(80, 48, 100);
  for (int x = 18; x <= 29; ++x) img.at(x, 26) = img.at(x, 27) = 200;
  for (int y = 18; y <= 29; ++y) img.at(50, y) = img.at(51, y) = 200;
  auto f = field_of(80, 48, {block_at(0, 0), block_at(1, 1), block_at(3, 1)});
  REQUIRE_FALSE(f.has_centroids());
  mvnav::compute_texture_centroids(img.view(), f);
  REQUIRE(f.has_centroids());
  const auto c = f.centroids();
  CHECK(c[0].dx_px == 0.0f);
  CHECK(c[0].dy_px == 0.0f);
  CHECK(c[1].dx_px == Approx(0.0).margin(1e-5));
  CHECK(c[1].dy_px == Approx(3.0).margin(1e-5));
  CHECK(c[2].dx_px == Approx(-5.0).margin(1e-5));
  CHECK(c[2].dy_px == Approx(0.0).margin(1e-5));
}

TEST_CASE("texture centroids: symmetric texture gives the centre, sizes are checked", "[core][centroid]") {
  mvnav::GrayImage img(48, 48, 0);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 48; ++x) img.at(x, y) = static_cast<std::uint8_t>(((x / 2 + y / 2) % 2) * 200 + 20);
  auto f = field_of(48, 48, {block_at(0, 0), block_at(1, 1)});
  mvnav::compute_texture_centroids(img.view(), f);
  // A checkerboard of 2 px squares: every central difference inside the picture is +-100, so
  // an interior block weighs all its pixels alike and its centroid is its centre.
  CHECK(std::abs(f.centroids()[1].dx_px) < 1e-4f);
  CHECK(std::abs(f.centroids()[1].dy_px) < 1e-4f);
  mvnav::GrayImage small(16, 16, 0);
  CHECK_THROWS_AS(mvnav::compute_texture_centroids(small.view(), f), mvnav::ConfigError);
  CHECK_THROWS_WITH(mvnav::compute_texture_centroids(small.view(), f), Catch::Contains("16x16") && Catch::Contains("48x48"));
  // reset() drops them with the vectors; an empty field gets none.
  f.reset(2, 0.2, mvnav::PictureType::kP, 48, 48);
  CHECK_FALSE(f.has_centroids());
  mvnav::compute_texture_centroids(img.view(), f);
  CHECK(f.centroids().empty());
}

namespace {

// The definition, in doubles, pixel by pixel: central differences (one-sided and doubled on
// the picture's border rows and columns), the centroid of their squares per axis, 0 below the
// energy floor of 0.25 level^2 per pixel (of the doubled differences: 4 x 0.25 x area).
mvnav::BlockOffset reference_centroid(const std::vector<std::uint8_t>& px, int stride, int W, int H,
                                      const mvnav::BlockVector& bv) {
  const int x0 = bv.dst_x - bv.w / 2, y0 = bv.dst_y - bv.h / 2;
  const int xa = std::max(x0, 0), xb = std::min(x0 + bv.w, W), ya = std::max(y0, 0), yb = std::min(y0 + bv.h, H);
  auto at = [&](int x, int y) { return static_cast<double>(px[static_cast<std::size_t>(y * stride + x)]); };
  double ex = 0, mx = 0, ey = 0, my = 0;
  for (int y = ya; y < yb; ++y)
    for (int x = xa; x < xb; ++x) {
      const double gx = x == 0 ? 2 * (at(1, y) - at(0, y)) : x == W - 1 ? 2 * (at(W - 1, y) - at(W - 2, y)) : at(x + 1, y) - at(x - 1, y);
      const double gy = y == 0 ? 2 * (at(x, 1) - at(x, 0)) : y == H - 1 ? 2 * (at(x, H - 1) - at(x, H - 2)) : at(x, y + 1) - at(x, y - 1);
      ex += gx * gx, mx += gx * gx * (x + 0.5);
      ey += gy * gy, my += gy * gy * (y + 0.5);
    }
  const double floor_sum = 1.0 * (xb - xa) * (yb - ya);
  mvnav::BlockOffset o;
  o.dx_px = ex > floor_sum ? static_cast<float>(mx / ex - bv.dst_x) : 0.0f;
  o.dy_px = ey > floor_sum ? static_cast<float>(my / ey - bv.dst_y) : 0.0f;
  return o;
}

}  // namespace

TEST_CASE("texture centroids: every block, interior and border, matches the per-pixel definition", "[core][centroid]") {
  // A 100x70 picture with a padded stride (rows of 113 bytes), so the 16 px grid leaves
  // partial blocks on the right and bottom; 16x16 blocks everywhere, plus 8x8 and 16x8 ones
  // and blocks hanging over each border, a 16x48 one and a 100 px wide one. Four textures:
  // smooth-ish random, full-swing 0/255 noise, a 0,0,255,255 checker whose every central
  // difference is +-255 (the largest squared differences the integer sums must hold, over
  // the widest and tallest blocks), and flat.
  constexpr int W = 100, H = 70, kStride = 113;
  for (int texture = 0; texture < 4; ++texture) {
    std::vector<std::uint8_t> px(static_cast<std::size_t>(kStride * H), 0);
    std::uint32_t state = 12345u + static_cast<std::uint32_t>(texture);
    auto rnd = [&state] { return (state = state * 1664525u + 1013904223u) >> 24; };
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < kStride; ++x)
        px[static_cast<std::size_t>(y * kStride + x)] =
            texture == 0   ? static_cast<std::uint8_t>((x * 7 + y * 3 + static_cast<int>(rnd() % 40)) % 256)
            : texture == 1 ? static_cast<std::uint8_t>((rnd() & 1) != 0 ? 255 : 0)
            : texture == 2 ? static_cast<std::uint8_t>(((x / 2 + y / 2) % 2) * 255)
                           : std::uint8_t{90};
    mvnav::ImageView view;
    view.width_px = W;
    view.height_px = H;
    view.data[0] = px.data();
    view.stride[0] = kStride;
    mvnav::MotionField f(W, H);
    f.reset(1, 0.1, mvnav::PictureType::kP, W, H);
    for (int cy = 8; cy < H + 8; cy += 16)
      for (int cx = 8; cx < W + 8; cx += 16) {
        mvnav::BlockVector v;
        v.dst_x = static_cast<std::int16_t>(cx);
        v.dst_y = static_cast<std::int16_t>(cy);
        f.add(v);
      }
    for (const auto [w, h, cx, cy] : {std::array{8, 8, 4, 4}, std::array{8, 8, 52, 36}, std::array{16, 8, 40, 20},
                                      std::array{16, 8, 92, 66}, std::array{16, 16, 2, 30}, std::array{16, 16, 99, 69},
                                      std::array{16, 48, 40, 35}, std::array{100, 16, 50, 30}}) {
      mvnav::BlockVector v;
      v.w = static_cast<std::uint8_t>(w);
      v.h = static_cast<std::uint8_t>(h);
      v.dst_x = static_cast<std::int16_t>(cx);
      v.dst_y = static_cast<std::int16_t>(cy);
      f.add(v);
    }
    mvnav::compute_texture_centroids(view, f);
    REQUIRE(f.has_centroids());
    int nonzero = 0;
    for (std::size_t i = 0; i < f.size(); ++i) {
      const auto want = reference_centroid(px, kStride, W, H, f.vectors()[i]);
      INFO("texture " << texture << ", block " << i << " at (" << f.vectors()[i].dst_x << ", " << f.vectors()[i].dst_y
                      << ") " << int{f.vectors()[i].w} << "x" << int{f.vectors()[i].h});
      CHECK(f.centroids()[i].dx_px == Approx(want.dx_px).margin(1e-4));
      CHECK(f.centroids()[i].dy_px == Approx(want.dy_px).margin(1e-4));
      nonzero += (want.dx_px != 0.0f || want.dy_px != 0.0f) ? 1 : 0;
    }
    if (texture < 2) CHECK(nonzero > static_cast<int>(f.size()) / 2);  // the textures do move the points
    else if (texture == 3) CHECK(nonzero == 0);
  }
}

TEST_CASE("texture centroid block sums: the SIMD versions equal the portable one", "[core][centroid]") {
  // 18 x 18 bytes around a 16x16 block, random and full-swing (0/255: the largest squared
  // differences, which the 32-bit lanes must hold), 1..16 rows.
  constexpr int kStride = 40;
  std::vector<std::uint8_t> px(static_cast<std::size_t>(kStride * 20));
  std::uint32_t state = 99u;
  auto rnd = [&state] { return (state = state * 1664525u + 1013904223u) >> 24; };
  for (int trial = 0; trial < 40; ++trial) {
    for (auto& b : px) b = static_cast<std::uint8_t>(trial % 2 == 0 ? rnd() : ((rnd() & 1) != 0 ? 255 : 0));
    const std::uint8_t* p = px.data() + kStride + 1;
    for (int rows = 1; rows <= 16; ++rows) {
      const auto want = mvnav::detail::interior16_sums_scalar(p, kStride, rows);
      INFO("trial " << trial << " rows " << rows);
#if defined(MVNAV_CENTROID_X86)
      CHECK(mvnav::detail::interior16_sums_sse2(p, kStride, rows) == want);
      if (mvnav::detail::cpu_has_avx2()) CHECK(mvnav::detail::interior16_sums_avx2(p, kStride, rows) == want);
#endif
      CHECK(mvnav::detail::interior16_sums(p, kStride, rows, mvnav::detail::cpu_has_avx2()) == want);
      if (trial == 1 && rows == 16) CHECK(want.ey > 16LL * 16 * 255 * 255 / 4);  // the full swing was exercised
    }
  }
}
