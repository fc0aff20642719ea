#include "mvnav/io/camera_info.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <system_error>
#include <utility>
#include <vector>

namespace mvnav::io {

namespace {

constexpr int kMaxSidePx = 65535;                  // larger than any sensor: a typo
constexpr std::streamsize kMaxFileBytes = 1 << 20;  // calibrations are a few kB; not /dev/zero

/// Names the file in every message: "'cam.yaml': camera_matrix.data: expected ...".
class Context {
 public:
  explicit Context(std::string_view file) : file_(file) {}
  [[noreturn]] void fail(std::string_view field, std::string_view what) const {
    throw FormatError(fmt::format("'{}': {}: {}", file_, field, what));
  }
  [[noreturn]] void fail_file(std::string_view what) const { throw FormatError(fmt::format("'{}': {}", file_, what)); }
  [[nodiscard]] const std::string& file() const noexcept { return file_; }

 private:
  std::string file_;
};

/// A matrix as both formats write it: {rows, cols, data: [...]} (OpenCV adds dt).
struct Matrix {
  int rows = -1;  ///< -1 when the file does not say
  int cols = -1;
  std::vector<double> data;
};

/// What a node holds, for "got ..." in messages.
std::string describe(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Scalar: return fmt::format("'{}'", n.Scalar());
    case YAML::NodeType::Sequence: return "a list";
    case YAML::NodeType::Map: return "a mapping";
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined: break;
  }
  return "nothing";
}

/// Locale-free and strict (yaml-cpp's own conversion reads "010" as octal).
template <typename T>
bool parse_scalar(const YAML::Node& n, T& out) {
  if (!n.IsScalar()) return false;
  std::string_view s = n.Scalar();
  if (s.size() > 1 && s.front() == '+') s.remove_prefix(1);
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc{} && end == s.data() + s.size();
}

double number(const YAML::Node& n, const std::string& field, const Context& cx) {
  double v = 0.0;
  if (!parse_scalar(n, v) || !std::isfinite(v)) cx.fail(field, fmt::format("expected a number, got {}", describe(n)));
  return v;
}

int whole(const YAML::Node& n, const std::string& field, int lo, int hi, const Context& cx) {
  long long v = 0;
  if (!parse_scalar(n, v) || v < lo || v > hi)
    cx.fail(field, fmt::format("expected a whole number in [{}, {}], got {}", lo, hi, describe(n)));
  return static_cast<int>(v);
}

YAML::Node required(const YAML::Node& map, const std::string& key, const std::string& field, std::string_view expected,
                    const Context& cx) {
  YAML::Node n = map[key];
  if (!n || n.IsNull()) cx.fail(field, fmt::format("missing; expected {}", expected));
  return n;
}

Matrix matrix(const YAML::Node& root, const std::string& key, const Context& cx) {
  const YAML::Node m = required(root, key, key, "a matrix {rows, cols, data: [...]}", cx);
  if (!m.IsMap()) cx.fail(key, fmt::format("expected a matrix {{rows, cols, data: [...]}}, got {}", describe(m)));
  Matrix out;
  if (const YAML::Node r = m["rows"]) out.rows = whole(r, key + ".rows", 0, 100, cx);
  if (const YAML::Node c = m["cols"]) out.cols = whole(c, key + ".cols", 0, 100, cx);
  const YAML::Node data = required(m, "data", key + ".data", "a list of numbers", cx);
  if (!data.IsSequence()) cx.fail(key + ".data", fmt::format("expected a list of numbers, got {}", describe(data)));
  for (std::size_t i = 0; i < data.size(); ++i)
    out.data.push_back(number(data[i], fmt::format("{}.data[{}]", key, i), cx));
  if (out.rows >= 0 && out.cols >= 0 && static_cast<std::size_t>(out.rows * out.cols) != out.data.size())
    cx.fail(key + ".data", fmt::format("expected {} numbers (rows {} x cols {}), got {}", out.rows * out.cols, out.rows,
                                       out.cols, out.data.size()));
  return out;
}

/// Focal lengths and principal point from K (row-major), which must be a plain pinhole.
CameraIntrinsics pinhole(const Matrix& k, int width_px, int height_px, const Context& cx) {
  if ((k.rows >= 0 && k.rows != 3) || (k.cols >= 0 && k.cols != 3))
    cx.fail("camera_matrix", fmt::format("expected a 3x3 matrix, got {}x{}", k.rows, k.cols));
  if (k.data.size() != 9)
    cx.fail("camera_matrix.data", fmt::format("expected 9 numbers (3x3, row-major), got {}", k.data.size()));
  const std::vector<double>& K = k.data;
  for (const auto& [i, name] :
       {std::pair{std::size_t{0}, "camera_matrix.data[0] (fx)"}, {std::size_t{4}, "camera_matrix.data[4] (fy)"}})
    if (!(K[i] > 0.0)) cx.fail(name, fmt::format("expected a positive focal length in px, got {}", K[i]));
  // Numerically zero is zero; real skew would need a model libmvnav does not have.
  if (std::abs(K[1]) > 1e-9 * K[0])
    cx.fail("camera_matrix.data[1] (skew)", fmt::format("expected 0, got {}: skewed pixels are not modelled", K[1]));
  if (K[3] != 0.0) cx.fail("camera_matrix.data[3]", fmt::format("expected 0 (K is upper triangular), got {}", K[3]));
  if (K[6] != 0.0 || K[7] != 0.0 || K[8] != 1.0)
    cx.fail("camera_matrix.data[6..8]", fmt::format("expected the last row 0, 0, 1, got {}, {}, {}", K[6], K[7], K[8]));
  CameraIntrinsics in;
  in.fx_px = K[0];
  in.fy_px = K[4];
  // Theirs: pixel (0,0)'s centre at (0,0); ours (0.5,0.5).
  in.cx_px = K[2] + 0.5;
  in.cy_px = K[5] + 0.5;
  // Far outside the frame means K belongs to another image size.
  if (!(in.cx_px >= 0.0 && in.cx_px <= width_px))
    cx.fail("camera_matrix.data[2] (cx)", fmt::format("{} lies outside the {} px wide image", K[2], width_px));
  if (!(in.cy_px >= 0.0 && in.cy_px <= height_px))
    cx.fail("camera_matrix.data[5] (cy)", fmt::format("{} lies outside the {} px high image", K[5], height_px));
  return in;
}

DistortionModel model_named(const YAML::Node& n, const Context& cx) {
  const std::string name = n.IsScalar() ? n.Scalar() : std::string();
  if (name == "plumb_bob") return DistortionModel::kPlumbBob;
  if (name == "equidistant" || name == "fisheye") return DistortionModel::kEquidistant;
  if (name == "rational_polynomial")
    cx.fail("distortion_model", "'rational_polynomial' (k1..k6) is not supported: expected plumb_bob or equidistant "
                                "(calibrate without the rational model)");
  cx.fail("distortion_model",
          fmt::format("unknown model {}: expected plumb_bob or equidistant (fisheye)", describe(n)));
}

/// The model's coefficients; more are accepted only as trailing zeros. None = no distortion.
void set_coefficients(const std::vector<double>& d, DistortionModel model, CameraIntrinsics& in, const Context& cx) {
  const char* field = "distortion_coefficients.data";
  const bool fisheye = model == DistortionModel::kEquidistant;
  const std::size_t count = fisheye ? 4 : 5;
  const char* expected = fisheye ? "the equidistant (fisheye) model has 4, k1 k2 k3 k4"
                                 : "plumb_bob has 4 or 5, k1 k2 p1 p2 [k3] (OpenCV's rational, thin-prism and "
                                   "tilted models are not supported)";
  if (d.empty()) {
    in.model = DistortionModel::kNone;
    return;
  }
  if (d.size() < 4) cx.fail(field, fmt::format("got {} coefficients: {}", d.size(), expected));
  for (std::size_t i = count; i < d.size(); ++i)
    if (d[i] != 0.0)
      cx.fail(field, fmt::format("coefficient {} of {} is {}, not 0: {}", i + 1, d.size(), d[i], expected));
  in.model = model;
  for (std::size_t i = 0; i < count && i < d.size(); ++i) in.coeffs[i] = d[i];
}

/// OpenCV starts its files with "%YAML:1.0", a directive yaml-cpp refuses: blank that
/// line (keeping the line numbers) and note who wrote the file.
std::string without_opencv_directive(std::string_view text, bool& opencv) {
  std::string s(text);
  if (s.rfind("%YAML:", 0) == 0) {
    opencv = true;
    s.erase(0, s.find('\n'));
  }
  return s;
}

YAML::Node load(std::string_view text, bool& opencv, const Context& cx) {
  if (text.find_first_not_of(" \t\r\n") == std::string_view::npos)
    cx.fail_file("the file is empty; expected a ROS camera_info or OpenCV calibration YAML");
  if (text.rfind("<?xml", 0) == 0 || text.rfind("<opencv_storage>", 0) == 0)
    cx.fail_file("OpenCV XML is not read: save the calibration as YAML (.yaml, .yml)");
  YAML::Node root;
  try {
    root = YAML::Load(without_opencv_directive(text, opencv));
  } catch (const YAML::ParserException& e) {
    cx.fail_file(fmt::format("line {}: not YAML ({}); expected a ROS camera_info or OpenCV calibration YAML",
                             e.mark.line + 1, e.msg));
  }
  if (!root.IsMap())
    cx.fail_file(fmt::format("expected a mapping with image_width, image_height, camera_matrix and "
                             "distortion_coefficients, got {}",
                             describe(root)));
  return root;
}

CameraInfo parse_root(const YAML::Node& root, bool opencv, const Context& cx) {
  CameraInfo info;
  info.width_px = whole(required(root, "image_width", "image_width", "the image width in px", cx), "image_width", 1,
                        kMaxSidePx, cx);
  info.height_px = whole(required(root, "image_height", "image_height", "the image height in px", cx), "image_height",
                         1, kMaxSidePx, cx);
  const Matrix k = matrix(root, "camera_matrix", cx);
  opencv = opencv || root["camera_matrix"].Tag().find("opencv-matrix") != std::string::npos;
  info.format = opencv ? "opencv" : "ros camera_info";
  info.intrinsics = pinhole(k, info.width_px, info.height_px, cx);
  // OpenCV names no model: plumb_bob unless the file says otherwise.
  DistortionModel model = DistortionModel::kPlumbBob;
  if (!opencv || root["distortion_model"])
    model = model_named(required(root, "distortion_model", "distortion_model", "plumb_bob or equidistant", cx), cx);
  set_coefficients(matrix(root, "distortion_coefficients", cx).data, model, info.intrinsics, cx);
  return info;
}

}  // namespace

CameraInfo parse_camera_info(std::string_view text, std::string_view name_for_messages) {
  const Context cx(name_for_messages);
  CameraInfo info;
  try {
    bool opencv = false;
    const YAML::Node root = load(text, opencv, cx);
    info = parse_root(root, opencv, cx);
  } catch (const YAML::Exception& e) {  // yaml-cpp's own exceptions stay inside
    cx.fail_file(fmt::format("not a calibration YAML: {}", e.what()));
  }
  try {
    info.intrinsics.validate(info.width_px, info.height_px);
  } catch (const ConfigError& e) {
    throw ConfigError(fmt::format("'{}': {}", cx.file(), e.what()));
  }
  return info;
}

CameraInfo read_camera_info(const std::filesystem::path& file) {
  const std::string name = file.string();
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec))
    throw IoError(fmt::format("'{}' is a directory; expected a calibration YAML file", name));
  std::ifstream in(file, std::ios::binary);
  if (!in) throw IoError(fmt::format("'{}': cannot open: {}", name, std::strerror(errno)));
  std::string text(static_cast<std::size_t>(kMaxFileBytes) + 1, '\0');
  in.read(text.data(), kMaxFileBytes + 1);
  if (in.bad()) throw IoError(fmt::format("'{}': cannot read: {}", name, std::strerror(errno)));
  if (in.gcount() > kMaxFileBytes)
    throw FormatError(fmt::format("'{}': larger than {} bytes; expected a calibration YAML of a few kB", name,
                                  kMaxFileBytes));
  text.resize(static_cast<std::size_t>(in.gcount()));
  return parse_camera_info(text, name);
}

}  // namespace mvnav::io
