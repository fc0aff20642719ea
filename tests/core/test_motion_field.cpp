#include "catch.hpp"

#include "mvnav/motion_field.hpp"

namespace {
mvnav::BlockVector block(int w, int h, int cx, int cy, int mx, int my, int scale = 4, int source = -1) {
  mvnav::BlockVector v;
  v.source = source;
  v.w = static_cast<std::uint8_t>(w);
  v.h = static_cast<std::uint8_t>(h);
  v.dst_x = static_cast<std::int16_t>(cx);
  v.dst_y = static_cast<std::int16_t>(cy);
  v.motion_x = mx;
  v.motion_y = my;
  v.motion_scale = static_cast<std::uint16_t>(scale);
  v.src_x = static_cast<std::int16_t>(cx + mx / scale);
  v.src_y = static_cast<std::int16_t>(cy + my / scale);
  return v;
}
}  // namespace

TEST_CASE("sub-pel motion is exact and points to the reference", "[core][field]") {
  const auto v = block(16, 16, 24, 40, -5, 7, 4);
  CHECK(v.motion_px().x() == -1.25);
  CHECK(v.motion_px().y() == 1.75);
  CHECK(v.reference_px().x() == 22.75);
  CHECK(v.reference_px().y() == 41.75);
  CHECK(v.direction() == mvnav::RefDirection::kPast);
  CHECK(block(16, 16, 8, 8, 0, 0, 2, 1).direction() == mvnav::RefDirection::kFuture);
  CHECK(block(16, 16, 8, 8, 0, 0).is_zero());
  CHECK_FALSE(v.is_zero());
}

TEST_CASE("the macroblock grid is 20x15 at 320x240 and marks empty cells", "[core][field]") {
  mvnav::MotionField f;
  f.reset(3, 0.3, mvnav::PictureType::kP, 320, 240);
  CHECK(f.mb_cols() == 20);
  CHECK(f.mb_rows() == 15);
  f.add(block(16, 16, 8, 8, 4, 0));        // cell (0,0)
  f.add(block(8, 8, 36, 4, 1, 1));         // cell (2,0): four 8x8 partitions
  f.add(block(8, 8, 44, 4, 1, 1));
  f.add(block(8, 8, 36, 12, 1, 1));
  f.add(block(8, 8, 44, 12, 1, 1));
  f.add(block(16, 16, 312, 232, 0, -8));   // last cell (19,14)
  mvnav::MacroblockGrid g(f);
  CHECK(g.cols() == 20);
  CHECK(g.rows() == 15);
  CHECK(g.cell(0, 0).size() == 1);
  CHECK(g.cell(2, 0).size() == 4);
  CHECK(g.is_empty(1, 0));
  CHECK(g.cell(19, 14).size() == 1);
  CHECK(g.cell(19, 14)[0].motion_y == -8);
  CHECK(g.filled_cells() == 3);
}

TEST_CASE("partial edge blocks get cells of their own", "[core][field]") {
  mvnav::MotionField f(1024, 436);  // 436 = 27 * 16 + 4
  CHECK(f.mb_cols() == 64);
  CHECK(f.mb_rows() == 28);
  f.add(block(16, 16, 1016, 440, 0, 0));  // centre of the partial bottom row's block
  mvnav::MacroblockGrid g(f);
  CHECK(g.rows() == 28);
  CHECK(g.cell(63, 27).size() == 1);
}

TEST_CASE("a reused field and grid keep their storage", "[core][field]") {
  mvnav::MotionField f;
  mvnav::MacroblockGrid g;
  f.reset(0, 0.0, mvnav::PictureType::kP, 320, 240);
  for (int i = 0; i < 300; ++i) f.add(block(16, 16, 8 + 16 * (i % 20), 8 + 16 * (i / 20), i, -i));
  g.assign(f);
  const auto* data = f.vectors().data();
  const auto* grid_data = g.cell(0, 0).data();
  for (int frame = 1; frame < 5; ++frame) {
    f.reset(frame, frame * 0.1, mvnav::PictureType::kP, 320, 240);
    for (int i = 0; i < 300; ++i) f.add(block(16, 16, 8 + 16 * (i % 20), 8 + 16 * (i / 20), i, frame));
    g.assign(f);
    CHECK(f.vectors().data() == data);
    CHECK(g.cell(0, 0).data() == grid_data);
    CHECK(g.filled_cells() == 300);
  }
}

TEST_CASE("picture type characters round trip", "[core][field]") {
  for (auto t : {mvnav::PictureType::kI, mvnav::PictureType::kP, mvnav::PictureType::kB, mvnav::PictureType::kUnknown})
    CHECK(mvnav::picture_type_from_char(mvnav::to_char(t)) == t);
  CHECK(mvnav::picture_type_from_char('x') == mvnav::PictureType::kUnknown);
}
