// field_stats: the core API alone. Builds a motion field by hand, the way a robot's own
// encoder integration would, and looks at it through the macroblock grid.
//
// A robot driving forward makes the floor flow down the image, so the MPEG vectors (which
// point from a block to where its content was in the previous frame) point up.
#include <mvnav/camera.hpp>
#include <mvnav/motion_field.hpp>

#include <cstdio>

int main() {
  const mvnav::CameraModel camera(mvnav::CameraSetup{});  // the thesis rig
  mvnav::MotionField field;
  field.reset(/*frame_index=*/1, /*time_s=*/0.1, mvnav::PictureType::kP, 320, 240);
  // The lower half of the image: every block's content came from 1.5 px higher up.
  for (int row = 8; row < 15; ++row)
    for (int col = 0; col < 20; ++col) {
      mvnav::BlockVector v;
      v.dst_x = static_cast<std::int16_t>(col * 16 + 8);
      v.dst_y = static_cast<std::int16_t>(row * 16 + 8);
      v.motion_y = -6;  // quarter-pel units
      v.motion_scale = 4;
      field.add(v);
    }
  const mvnav::MacroblockGrid grid(field);
  std::printf("%d x %d macroblocks, %d hold a vector\n", grid.cols(), grid.rows(), grid.filled_cells());
  // Where on the floor the centre block's content was, and where it is now:
  const auto& v = grid.cell(10, 12)[0];
  const auto now = camera.floor_point_robot(v.center_px());
  const auto before = camera.floor_point_robot(v.reference_px());
  if (now && before)
    std::printf("block (10,12): floor point moved %.2f cm toward the robot\n", (before->x() - now->x()) * 100.0);
  return 0;
}
