// mvnav.CameraSetup, mvnav.CameraIntrinsics and the calibration readers of mvnav/io/camera_info.hpp.
// The tools' TOML setup file (--config) is read by tools/common/setup_file.cpp, which is not
// part of the library: it is not bound here.
#include "bindings.hpp"

#include "mvnav/camera.hpp"
#include "mvnav/error.hpp"
#include "mvnav/io/camera_info.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <pybind11/operators.h>
#include <pybind11/stl.h>

#include <string>

namespace mvnav::python {

namespace {

const char* model_name(DistortionModel m) {
  switch (m) {
    case DistortionModel::kPlumbBob: return "plumb_bob";
    case DistortionModel::kEquidistant: return "equidistant";
    case DistortionModel::kNone: break;
  }
  return "none";
}

DistortionModel model_from_name(const std::string& name) {
  if (name == "none") return DistortionModel::kNone;
  if (name == "plumb_bob") return DistortionModel::kPlumbBob;
  if (name == "equidistant") return DistortionModel::kEquidistant;
  throw ConfigError(fmt::format("distortion model '{}': expected 'none', 'plumb_bob' or 'equidistant'", name));
}

py::dict intrinsics_dict(const CameraIntrinsics& k) {
  py::dict d;
  d["fx_px"] = k.fx_px;
  d["fy_px"] = k.fy_px;
  d["cx_px"] = k.cx_px;
  d["cy_px"] = k.cy_px;
  d["model"] = model_name(k.model);
  d["coeffs"] = py::make_tuple(k.coeffs[0], k.coeffs[1], k.coeffs[2], k.coeffs[3], k.coeffs[4]);
  return d;
}

py::dict setup_dict(const CameraSetup& s) {
  py::dict d;
  d["height_m"] = s.height_m;
  d["axis_distance_m"] = s.axis_distance_m;
  d["hfov_rad"] = s.hfov_rad;
  d["vfov_rad"] = s.vfov_rad;
  d["width_px"] = s.width_px;
  d["height_px"] = s.height_px;
  d["offset_m"] = s.offset_m;
  d["lateral_offset_m"] = s.lateral_offset_m;
  d["yaw_rad"] = s.yaw_rad;
  d["roll_rad"] = s.roll_rad;
  d["intrinsics"] = s.intrinsics ? py::object(intrinsics_dict(*s.intrinsics)) : py::object(py::none());
  return d;
}

/// A CameraIntrinsics from an object or a dict of its fields (what to_dict() gives).
std::optional<CameraIntrinsics> to_intrinsics(const py::object& o) {
  if (o.is_none()) return std::nullopt;
  if (py::isinstance<py::dict>(o)) return py::type::of<CameraIntrinsics>()(**o.cast<py::dict>()).cast<CameraIntrinsics>();
  return o.cast<CameraIntrinsics>();
}

std::string setup_repr(const CameraSetup& s) {
  return fmt::format("mvnav.CameraSetup(height_m={}, axis_distance_m={}, hfov_rad={}, vfov_rad={}, width_px={}, "
                     "height_px={}, offset_m={}, lateral_offset_m={}, yaw_rad={}, roll_rad={}, intrinsics={})",
                     s.height_m, s.axis_distance_m, s.hfov_rad, s.vfov_rad, s.width_px, s.height_px, s.offset_m,
                     s.lateral_offset_m, s.yaw_rad, s.roll_rad, s.intrinsics ? "<CameraIntrinsics>" : "None");
}

}  // namespace

void bind_camera(py::module_& m) {
  py::class_<CameraIntrinsics>(m, "CameraIntrinsics",
                               "A calibrated lens: focal lengths, principal point (libmvnav's pixel convention: "
                               "pixel (0,0)'s centre is (0.5, 0.5)) and distortion.")
      .def(py::init([](double fx, double fy, double cx, double cy, const std::string& model,
                       const std::array<double, 5>& coeffs) {
             return CameraIntrinsics{fx, fy, cx, cy, model_from_name(model), coeffs};
           }),
           py::kw_only(), py::arg("fx_px") = 0.0, py::arg("fy_px") = 0.0, py::arg("cx_px") = 0.0,
           py::arg("cy_px") = 0.0, py::arg("model") = "none", py::arg("coeffs") = std::array<double, 5>{})
      .def_readwrite("fx_px", &CameraIntrinsics::fx_px)
      .def_readwrite("fy_px", &CameraIntrinsics::fy_px)
      .def_readwrite("cx_px", &CameraIntrinsics::cx_px)
      .def_readwrite("cy_px", &CameraIntrinsics::cy_px)
      .def_property(
          "model", [](const CameraIntrinsics& k) { return model_name(k.model); },
          [](CameraIntrinsics& k, const std::string& name) { k.model = model_from_name(name); },
          "'none', 'plumb_bob' (k1 k2 p1 p2 k3) or 'equidistant' (k1 k2 k3 k4)")
      .def_readwrite("coeffs", &CameraIntrinsics::coeffs, "five coefficients (equidistant: the fifth is 0)")
      .def("validate", &CameraIntrinsics::validate, py::arg("width_px"), py::arg("height_px"),
           "Raises ConfigError naming the field.")
      .def("to_dict", &intrinsics_dict)
      .def(py::self == py::self)
      .def("__repr__", [](const CameraIntrinsics& k) {
        return fmt::format("mvnav.CameraIntrinsics(fx_px={}, fy_px={}, cx_px={}, cy_px={}, model='{}', coeffs=({}))",
                           k.fx_px, k.fy_px, k.cx_px, k.cy_px, model_name(k.model), fmt::join(k.coeffs, ", "));
      });

  py::class_<CameraSetup>(m, "CameraSetup",
                          "How the camera is mounted (SI units, as in mvnav/camera.hpp). Defaults: the thesis rig. "
                          "The odometry takes the frame size from the video.")
      .def(py::init([](double height_m, double axis_distance_m, double hfov_rad, double vfov_rad, int width_px,
                       int height_px, double offset_m, double lateral_offset_m, double yaw_rad, double roll_rad,
                       const py::object& intrinsics, const std::optional<double>& pitch_rad) {
             CameraSetup s{height_m, axis_distance_m, hfov_rad, vfov_rad, width_px, height_px,
                           offset_m, lateral_offset_m, yaw_rad, roll_rad, to_intrinsics(intrinsics)};
             if (pitch_rad) s.set_pitch_rad(*pitch_rad);
             return s;
           }),
           py::kw_only(), py::arg("height_m") = CameraSetup{}.height_m,
           py::arg("axis_distance_m") = CameraSetup{}.axis_distance_m, py::arg("hfov_rad") = CameraSetup{}.hfov_rad,
           py::arg("vfov_rad") = CameraSetup{}.vfov_rad, py::arg("width_px") = CameraSetup{}.width_px,
           py::arg("height_px") = CameraSetup{}.height_px, py::arg("offset_m") = CameraSetup{}.offset_m,
           py::arg("lateral_offset_m") = CameraSetup{}.lateral_offset_m, py::arg("yaw_rad") = CameraSetup{}.yaw_rad,
           py::arg("roll_rad") = CameraSetup{}.roll_rad, py::arg("intrinsics") = py::none(),
           py::arg("pitch_rad") = py::none(),
           "pitch_rad, when given, replaces axis_distance_m (depression below the horizontal, (0, pi/2]).")
      .def_readwrite("height_m", &CameraSetup::height_m, "lens centre above the floor, m")
      .def_readwrite("axis_distance_m", &CameraSetup::axis_distance_m,
                     "floor distance from the camera's foot point to where the optical axis meets the floor, m")
      .def_readwrite("hfov_rad", &CameraSetup::hfov_rad, "horizontal view angle, rad (unused with intrinsics)")
      .def_readwrite("vfov_rad", &CameraSetup::vfov_rad, "vertical view angle, rad (unused with intrinsics)")
      .def_readwrite("width_px", &CameraSetup::width_px)
      .def_readwrite("height_px", &CameraSetup::height_px)
      .def_readwrite("offset_m", &CameraSetup::offset_m, "camera ahead (+) of the robot's rotation centre, m")
      .def_readwrite("lateral_offset_m", &CameraSetup::lateral_offset_m, "camera left (+) of the centreline, m")
      .def_readwrite("yaw_rad", &CameraSetup::yaw_rad, "mount yaw about the vertical, rad (+ left)")
      .def_readwrite("roll_rad", &CameraSetup::roll_rad, "roll about the optical axis, rad (+ image right side down)")
      .def_property(
          "intrinsics", [](const CameraSetup& s) { return s.intrinsics; },
          [](CameraSetup& s, const py::object& o) { s.intrinsics = to_intrinsics(o); },
          "a calibrated lens (a copy: assign a modified one back), or None")
      .def_property("pitch_rad", &CameraSetup::pitch_rad, &CameraSetup::set_pitch_rad,
                    "depression of the optical axis below the horizontal, rad; setting it changes axis_distance_m")
      .def("is_ideal", &CameraSetup::is_ideal)
      .def("ideal", &CameraSetup::ideal, "The ideal camera the analysis runs in (rectify.hpp).")
      .def("validate", &CameraSetup::validate, "Raises ConfigError naming the field.")
      .def("to_dict", &setup_dict, "The fields as a dict (intrinsics as a dict or None); CameraSetup(**d) inverts it.")
      .def_static(
          "from_dict", [](const py::dict& d) { return py::type::of<CameraSetup>()(**d).cast<CameraSetup>(); },
          py::arg("d"))
      .def_static(
          "from_camera_info",
          [](const std::string& path, const py::kwargs& mount) {
            const io::CameraInfo info = io::read_camera_info(path);
            CameraSetup s = py::type::of<CameraSetup>()(**mount).cast<CameraSetup>();
            s.width_px = info.width_px;
            s.height_px = info.height_px;
            s.intrinsics = info.intrinsics;
            s.validate();
            return s;
          },
          py::arg("path"),
          "The setup of a lens file (ROS camera_info or OpenCV YAML, as --camera-info): its frame size and "
          "intrinsics; keyword arguments give the mount (height_m=..., pitch_rad=...).")
      .def(py::self == py::self)
      .def("__copy__", [](const CameraSetup& s) { return s; })
      .def("__deepcopy__", [](const CameraSetup& s, const py::dict&) { return s; })
      .def(py::pickle([](const CameraSetup& s) { return setup_dict(s); },
                      [](const py::dict& d) { return py::type::of<CameraSetup>()(**d).cast<CameraSetup>(); }))
      .def("__repr__", &setup_repr);

  py::class_<io::CameraInfo>(m, "CameraInfo", "A lens calibration as read from a file.")
      .def_readonly("width_px", &io::CameraInfo::width_px)
      .def_readonly("height_px", &io::CameraInfo::height_px)
      .def_readonly("intrinsics", &io::CameraInfo::intrinsics)
      .def_readonly("format", &io::CameraInfo::format, "'ros camera_info' or 'opencv'");
  m.def("read_camera_info", [](const std::string& path) { return io::read_camera_info(path); }, py::arg("path"),
        "Reads a ROS camera_info or OpenCV calibration YAML (mvnav/io/camera_info.hpp).");
  m.def("parse_camera_info", &io::parse_camera_info, py::arg("text"), py::arg("name_for_messages") = "<text>");
}

}  // namespace mvnav::python
