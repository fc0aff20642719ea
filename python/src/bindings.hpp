#pragma once
// The pieces of the _mvnav extension, one bind_* per source file (module.cpp calls them).
#include "mvnav/image.hpp"
#include "mvnav/motion_field.hpp"

#include <pybind11/pybind11.h>

#include <optional>

namespace mvnav::python {

namespace py = pybind11;

/// One decoded frame as Python sees it: the vectors as FFmpeg exported them and, when asked
/// for, the decoded luma. Immutable once made (a Frame may be fed to several pipelines).
struct Frame {
  MotionField field;
  std::optional<GrayImage> picture;
};

void bind_errors(py::module_& m);
void bind_frames(py::module_& m);
void bind_camera(py::module_& m);
void bind_pipeline(py::module_& m);

}  // namespace mvnav::python
