// A drive's fields prepared for the mount calibration (calibration_drive.hpp).
#include "catch.hpp"
#include "synthetic_field.hpp"

#include "mvnav/calibration_drive.hpp"
#include "mvnav/error.hpp"

TEST_CASE("calibration drive: one prepared field per frame, the camera from the first", "[core][calibration]") {
  mvnav::CameraSetup seed;
  seed.height_m = 0.33;
  int cameras = 0;
  mvnav::CalibrationDrive drive(
      [&](int w, int h) {
        ++cameras;
        mvnav::CameraSetup s;
        s.width_px = w;
        s.height_px = h;
        return s;
      },
      mvnav::RefineParams{}, "drive.mp4", seed);
  CHECK_THROWS_WITH(drive.fields(), Catch::Contains("'drive.mp4' holds no frames"));
  const mvnav::CameraModel cam(mvnav::CameraSetup{});
  for (int i = 0; i < 5; ++i) {
    mvnav::MotionField f = mvnav::testing::exact_field(cam, 0.02, 0.0, 0.0, 65535,
                                                       i == 0 ? mvnav::PictureType::kI : mvnav::PictureType::kP);
    if (i == 0) f.mutable_vectors().clear();
    f.set_frame_index(i);
    drive.push(f, nullptr);
  }
  CHECK(cameras == 1);
  CHECK(drive.setup().height_m == 0.33);  // the seed, being of the same size
  REQUIRE(drive.fields().size() == 5);
  CHECK(drive.fields()[3].frame_index() == 3);
  CHECK_FALSE(drive.fields()[3].empty());
  CHECK_THROWS_WITH(drive.push(mvnav::MotionField(160, 120), nullptr),
                    Catch::Contains("'drive.mp4': frame 0 is 160x120, earlier frames were 320x240"));
}
