#include "mvnav/camera.hpp"
#include "mvnav/error.hpp"
#include "mvnav/io/camera_info.hpp"

#include "catch.hpp"

#include <string>

using Catch::Contains;
using mvnav::DistortionModel;
using mvnav::io::parse_camera_info;
using mvnav::io::read_camera_info;

namespace {

const std::string kDir = std::string(MVNAV_TESTDATA_DIR) + "/camera_info/";

/// `text` with `from` (which must occur in it) replaced by `to`.
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

/// A ROS camera_info (the plumb_bob sample's values) with `from` replaced by `to`.
std::string ros_with(const std::string& from, const std::string& to) {
  const std::string text =
      "image_width: 320\n"
      "image_height: 240\n"
      "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [277.1, 0, 161.3, 0, 277.4, 118.2, 0, 0, 1]\n"
      "distortion_model: plumb_bob\n"
      "distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [-0.2, 0.05, 0.001, -0.0005, 0]\n";
  return replaced(text, from, to);
}

}  // namespace

TEST_CASE("camera info: a ROS plumb_bob file is read exactly, principal point shifted by half a pixel",
          "[camera_info]") {
  const auto info = read_camera_info(kDir + "ros_plumb_bob_320x240.yaml");
  CHECK(info.format == "ros camera_info");
  CHECK(info.width_px == 320);
  CHECK(info.height_px == 240);
  const mvnav::CameraIntrinsics& in = info.intrinsics;
  CHECK(in.fx_px == 277.1);
  CHECK(in.fy_px == 277.4);
  CHECK(in.cx_px == 161.3 + 0.5);
  CHECK(in.cy_px == 118.2 + 0.5);
  CHECK(in.model == DistortionModel::kPlumbBob);
  CHECK(in.coeffs == std::array<double, 5>{-0.2, 0.05, 0.001, -0.0005, 0.0});
}

TEST_CASE("camera info: a ROS equidistant camera_info gives the fisheye model's four coefficients", "[camera_info]") {
  const auto info = read_camera_info(kDir + "ros_equidistant_320x240.yaml");
  CHECK(info.format == "ros camera_info");
  CHECK(info.intrinsics.model == DistortionModel::kEquidistant);
  CHECK(info.intrinsics.fx_px == 161.4);
  CHECK(info.intrinsics.cx_px == 159.2 + 0.5);
  CHECK(info.intrinsics.cy_px == 121.7 + 0.5);
  CHECK(info.intrinsics.coeffs == std::array<double, 5>{0.041, -0.012, 0.0031, -0.0007, 0.0});
}

TEST_CASE("camera info: an OpenCV FileStorage YAML (%YAML:1.0, !!opencv-matrix) is read as plumb_bob",
          "[camera_info]") {
  const auto info = read_camera_info(kDir + "opencv_plumb_bob_640x480.yaml");
  CHECK(info.format == "opencv");
  CHECK(info.width_px == 640);
  CHECK(info.height_px == 480);
  CHECK(info.intrinsics.fx_px == 554.12);
  CHECK(info.intrinsics.fy_px == 553.87);
  CHECK(info.intrinsics.cx_px == 321.38 + 0.5);
  CHECK(info.intrinsics.cy_px == 242.16 + 0.5);
  CHECK(info.intrinsics.model == DistortionModel::kPlumbBob);
  CHECK(info.intrinsics.coeffs == std::array<double, 5>{-0.1842, 0.0412, 0.0006, -0.00031, -0.0027});
}

TEST_CASE("camera info: an OpenCV YAML marked fisheye is equidistant", "[camera_info]") {
  const auto info = read_camera_info(kDir + "opencv_fisheye_640x480.yaml");
  CHECK(info.format == "opencv");
  CHECK(info.intrinsics.model == DistortionModel::kEquidistant);
  CHECK(info.intrinsics.fx_px == 332.41);
  CHECK(info.intrinsics.cy_px == 241.33 + 0.5);
  CHECK(info.intrinsics.coeffs == std::array<double, 5>{0.0321, -0.0087, 0.0019, -0.0003, 0.0});
}

TEST_CASE("camera info: OpenCV's 4-coefficient plumb_bob and trailing zeros are accepted", "[camera_info]") {
  const std::string opencv =
      "%YAML:1.0\n---\nimage_width: 320\nimage_height: 240\n"
      "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
      "   data: [ 300., 0., 159.5, 0., 300., 119.5, 0., 0., 1. ]\n"
      "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 4\n   dt: d\n   data: [ -0.1, 0.01, 0., 0. ]\n";
  const auto four = parse_camera_info(opencv, "four.yaml");
  CHECK(four.format == "opencv");
  CHECK(four.intrinsics.model == DistortionModel::kPlumbBob);
  CHECK(four.intrinsics.coeffs == std::array<double, 5>{-0.1, 0.01, 0.0, 0.0, 0.0});
  CHECK(four.intrinsics.cx_px == 160.0);
  const std::string five = "cols: 5\n  data: [-0.2, 0.05, 0.001, -0.0005, 0]";
  const auto eight =
      parse_camera_info(ros_with(five, "cols: 8\n  data: [-0.2, 0.05, 0.001, -0.0005, 0, 0, 0, 0]"), "eight.yaml");
  CHECK(eight.intrinsics.coeffs == std::array<double, 5>{-0.2, 0.05, 0.001, -0.0005, 0.0});
  const auto none = parse_camera_info(ros_with(five, "cols: 0\n  data: []"), "none.yaml");
  CHECK(none.intrinsics.model == DistortionModel::kNone);
}

TEST_CASE("camera info: bad calibration files are refused naming the file and the field", "[camera_info]") {
  using mvnav::FormatError;
  auto read = [](const std::string& name) { return read_camera_info(kDir + name); };
  CHECK_THROWS_AS(read("bad_missing_image_width.yaml"), FormatError);
  CHECK_THROWS_WITH(read("bad_missing_image_width.yaml"),
                    Contains("bad_missing_image_width.yaml': image_width: missing"));
  CHECK_THROWS_AS(read("bad_camera_matrix_6_numbers.yaml"), FormatError);
  CHECK_THROWS_WITH(read("bad_camera_matrix_6_numbers.yaml"),
                    Contains("bad_camera_matrix_6_numbers.yaml': camera_matrix.data: expected 9 numbers") &&
                        Contains("got 6"));
  CHECK_THROWS_WITH(read("bad_skew.yaml"),
                    Contains("bad_skew.yaml': camera_matrix.data[1] (skew): expected 0, got 0.8"));
  CHECK_THROWS_WITH(read("bad_unknown_model.yaml"),
                    Contains("bad_unknown_model.yaml': distortion_model: unknown model 'unified'"));
  CHECK_THROWS_WITH(read("bad_rational_polynomial.yaml"),
                    Contains("distortion_model: 'rational_polynomial' (k1..k6) is not supported"));
  CHECK_THROWS_WITH(read("bad_opencv_rational.yaml"),
                    Contains("bad_opencv_rational.yaml': distortion_coefficients.data: coefficient 6 of 8 is "
                             "0.113, not 0"));
  CHECK_THROWS_WITH(read("bad_non_numeric.yaml"),
                    Contains("bad_non_numeric.yaml': camera_matrix.data[4]: expected a number, got 'n/a'"));
  CHECK_THROWS_AS(read("bad_garbage.yaml"), FormatError);
  CHECK_THROWS_WITH(read("bad_garbage.yaml"), Contains("bad_garbage.yaml': line ") && Contains("not YAML"));
  // The distortion folds over inside the frame: CameraIntrinsics::validate's ConfigError, with the file.
  CHECK_THROWS_AS(read("bad_distortion_too_strong.yaml"), mvnav::ConfigError);
  CHECK_THROWS_WITH(read("bad_distortion_too_strong.yaml"),
                    Contains("bad_distortion_too_strong.yaml': camera intrinsics: the distortion cannot be inverted"));
}

TEST_CASE("camera info: the camera matrix must be a positive, unskewed pinhole", "[camera_info]") {
  const std::string k = "data: [277.1, 0, 161.3, 0, 277.4, 118.2, 0, 0, 1]";
  auto with_k = [&](const std::string& data) { return parse_camera_info(ros_with(k, data), "cam.yaml"); };
  CHECK_THROWS_WITH(with_k("data: [0, 0, 161.3, 0, 277.4, 118.2, 0, 0, 1]"),
                    Contains("'cam.yaml': camera_matrix.data[0] (fx): expected a positive focal length in px, got 0"));
  CHECK_THROWS_WITH(with_k("data: [277.1, 0, 161.3, 0, -277.4, 118.2, 0, 0, 1]"),
                    Contains("camera_matrix.data[4] (fy): expected a positive focal length"));
  CHECK_THROWS_WITH(with_k("data: [277.1, 0, 161.3, 0, 277.4, 118.2, 0, 0, 2]"),
                    Contains("camera_matrix.data[6..8]: expected the last row 0, 0, 1, got 0, 0, 2"));
  CHECK_THROWS_WITH(with_k("data: [277.1, 0, 161.3, 0.5, 277.4, 118.2, 0, 0, 1]"),
                    Contains("camera_matrix.data[3]: expected 0"));
  CHECK_THROWS_WITH(with_k("data: [277.1, 0, 161.3, 0, 277.4, .nan, 0, 0, 1]"),
                    Contains("camera_matrix.data[5]: expected a number, got '.nan'"));
  CHECK_THROWS_WITH(with_k("data: [277.1, 0, 641.3, 0, 277.4, 118.2, 0, 0, 1]"),
                    Contains("camera_matrix.data[2] (cx): 641.3 lies outside the 320 px wide image"));
  CHECK_THROWS_WITH(with_k("data: 277.1"), Contains("camera_matrix.data: expected a list of numbers, got '277.1'"));
  CHECK_THROWS_WITH(parse_camera_info(ros_with("rows: 3\n  cols: 3", "rows: 2\n  cols: 3"), "cam.yaml"),
                    Contains("camera_matrix.data: expected 6 numbers (rows 2 x cols 3), got 9"));
  CHECK_THROWS_WITH(parse_camera_info(ros_with("camera_matrix:\n  rows: 3\n  cols: 3\n  " + k + "\n", ""), "cam.yaml"),
                    Contains("'cam.yaml': camera_matrix: missing"));
}

TEST_CASE("camera info: frame size, model and coefficient counts are checked", "[camera_info]") {
  CHECK_THROWS_WITH(parse_camera_info(ros_with("image_width: 320", "image_width: 0"), "cam.yaml"),
                    Contains("'cam.yaml': image_width: expected a whole number in [1, 65535], got '0'"));
  CHECK_THROWS_WITH(parse_camera_info(ros_with("image_height: 240", "image_height: 240.5"), "cam.yaml"),
                    Contains("image_height: expected a whole number"));
  CHECK_THROWS_WITH(parse_camera_info(ros_with("image_height: 240\n", ""), "cam.yaml"),
                    Contains("image_height: missing"));
  // ROS always names its model; only OpenCV files may leave it out.
  CHECK_THROWS_WITH(parse_camera_info(ros_with("distortion_model: plumb_bob\n", ""), "cam.yaml"),
                    Contains("'cam.yaml': distortion_model: missing; expected plumb_bob or equidistant"));
  // A fifth coefficient of 0 is a trailing zero for the four of the equidistant model.
  const auto fisheye = parse_camera_info(ros_with("plumb_bob", "equidistant"), "cam.yaml");
  CHECK(fisheye.intrinsics.model == DistortionModel::kEquidistant);
  CHECK(fisheye.intrinsics.coeffs == std::array<double, 5>{-0.2, 0.05, 0.001, -0.0005, 0.0});
  const std::string d = "data: [-0.2, 0.05, 0.001, -0.0005, 0]";
  CHECK_THROWS_WITH(parse_camera_info(replaced(ros_with("plumb_bob", "equidistant"), d,
                                               "data: [0.04, -0.01, 0.003, -0.0007, 0.01]"),
                                      "cam.yaml"),
                    Contains("distortion_coefficients.data: coefficient 5 of 5 is 0.01, not 0: the equidistant "
                             "(fisheye) model has 4"));
  CHECK_THROWS_WITH(parse_camera_info(ros_with("cols: 5\n  " + d, "cols: 3\n  data: [-0.2, 0.05, 0.001]"), "cam.yaml"),
                    Contains("distortion_coefficients.data: got 3 coefficients: plumb_bob has 4 or 5"));
  CHECK_THROWS_WITH(parse_camera_info(ros_with(d, "data: [-0.2, 0.05, 0.001, -0.0005]"), "cam.yaml"),
                    Contains("distortion_coefficients.data: expected 5 numbers (rows 1 x cols 5), got 4"));
  CHECK_THROWS_WITH(parse_camera_info(ros_with("model: plumb_bob", "model: [plumb_bob]"), "cam.yaml"),
                    Contains("distortion_model: unknown model a list"));
}

TEST_CASE("camera info: empty, XML and non-mapping files are refused", "[camera_info]") {
  CHECK_THROWS_WITH(parse_camera_info("", "cam.yaml"), Contains("'cam.yaml': the file is empty"));
  CHECK_THROWS_WITH(parse_camera_info("  \n\n", "cam.yaml"), Contains("the file is empty"));
  CHECK_THROWS_WITH(parse_camera_info("# only a comment\n", "cam.yaml"),
                    Contains("expected a mapping") && Contains("got nothing"));
  CHECK_THROWS_WITH(parse_camera_info("<?xml version=\"1.0\"?>\n<opencv_storage>\n", "cam.xml"),
                    Contains("'cam.xml': OpenCV XML is not read"));
  CHECK_THROWS_WITH(parse_camera_info("just some words\n", "cam.yaml"),
                    Contains("expected a mapping with image_width") && Contains("got 'just some words'"));
  CHECK_THROWS_WITH(parse_camera_info("- 1\n- 2\n", "cam.yaml"), Contains("got a list"));
}

TEST_CASE("camera info: a file that cannot be read is an IoError naming it", "[camera_info]") {
  CHECK_THROWS_AS(read_camera_info(kDir + "no_such_file.yaml"), mvnav::IoError);
  CHECK_THROWS_WITH(read_camera_info(kDir + "no_such_file.yaml"),
                    Contains("no_such_file.yaml': cannot open: No such file or directory"));
  CHECK_THROWS_WITH(read_camera_info(kDir), Contains("is a directory"));
  // Not a calibration, and never read whole.
  CHECK_THROWS_AS(read_camera_info("/dev/zero"), mvnav::FormatError);
  CHECK_THROWS_WITH(read_camera_info("/dev/zero"), Contains("'/dev/zero': larger than 1048576 bytes"));
}
