// Texture centroids: where in its block a vector measures the motion (texture_centroid.hpp).
#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/image.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/texture_centroid.hpp"

#include <cmath>
#include <cstdint>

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

TEST_CASE("texture centroids: symmetric texture gives the centre; sizes are checked", "[core][centroid]") {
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
