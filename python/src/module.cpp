// _mvnav: the compiled half of the `mvnav` Python package (mvnav/__init__.py is the other).
#include "bindings.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/version.hpp"

PYBIND11_MODULE(_mvnav, m) {
  m.doc() = "libmvnav: visual odometry and precipice detection from video motion vectors";
  m.attr("__version__") = MVNAV_VERSION_STRING;
  // As the tools do: the library's exceptions carry FFmpeg's messages, its log would only
  // repeat them on stderr.
  mvnav::av::set_ffmpeg_log_quiet(true);
  m.def("set_ffmpeg_log_quiet", &mvnav::av::set_ffmpeg_log_quiet, pybind11::arg("quiet"),
        "True (the default on import): FFmpeg prints only fatal messages; False: FFmpeg's default level.");
  mvnav::python::bind_errors(m);
  mvnav::python::bind_frames(m);
  mvnav::python::bind_camera(m);
  mvnav::python::bind_pipeline(m);
}
