// mvnav.Frame and mvnav.read_motion_vectors(): the library's motion-vector readers (a video
// through mvnav::av::MvSource, or a --dump-mvs log through MvLogReader) as a Python iterator.
#include "bindings.hpp"

#include "mvnav/av/field_input.hpp"
#include "mvnav/av/mv_source.hpp"
#include "mvnav/error.hpp"
#include "mvnav/mv_log.hpp"

#include <fmt/format.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <mutex>
#include <string>

namespace mvnav::python {

namespace {

/// mv-extractor's column order, FFmpeg's AVMotionVector field order without `flags`.
constexpr int kColumns = 10;
constexpr const char* kColumnNames[kColumns] = {"source", "w", "h", "src_x", "src_y",
                                                "dst_x", "dst_y", "motion_x", "motion_y", "motion_scale"};

py::array_t<std::int32_t> vectors_array(const MotionField& field) {
  const auto vs = field.vectors();
  py::array_t<std::int32_t> out({static_cast<py::ssize_t>(vs.size()), static_cast<py::ssize_t>(kColumns)});
  auto a = out.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < static_cast<py::ssize_t>(vs.size()); ++i) {
    const BlockVector& v = vs[static_cast<std::size_t>(i)];
    const std::int32_t row[kColumns] = {v.source, v.w,     v.h,        v.src_x,    v.src_y,
                                        v.dst_x,  v.dst_y, v.motion_x, v.motion_y, v.motion_scale};
    for (int c = 0; c < kColumns; ++c) a(i, c) = row[c];
  }
  return out;
}

/// The column's value if it fits the AVMotionVector field, else ConfigError naming it.
template <typename T>
T checked(std::int64_t value, int column, py::ssize_t row) {
  if (value < std::numeric_limits<T>::min() || value > std::numeric_limits<T>::max())
    throw ConfigError(fmt::format("vectors[{}, {}] ({}): {} outside [{}, {}]", row, column, kColumnNames[column],
                                  value, static_cast<std::int64_t>(std::numeric_limits<T>::min()),
                                  static_cast<std::int64_t>(std::numeric_limits<T>::max())));
  return static_cast<T>(value);
}

std::shared_ptr<Frame> make_frame(std::int64_t index, double time_s, const std::string& picture_type,
                                  const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& vectors,
                                  int width_px, int height_px, const py::object& picture) {
  if (picture_type.size() != 1)
    throw ConfigError(fmt::format("picture_type '{}': expected one of 'I', 'P', 'B', '?'", picture_type));
  if (width_px < kMinFrameSidePx || width_px > kMaxFrameSidePx || height_px < kMinFrameSidePx ||
      height_px > kMaxFrameSidePx)
    throw ConfigError(fmt::format("frame size {}x{}: expected {}..{} px each way", width_px, height_px,
                                  kMinFrameSidePx, kMaxFrameSidePx));
  if (vectors.ndim() != 2 || vectors.shape(1) != kColumns)
    throw ConfigError(fmt::format("vectors: expected an (N, {}) array in mv-extractor's column order "
                                  "(source, w, h, src_x, src_y, dst_x, dst_y, motion_x, motion_y, motion_scale)",
                                  kColumns));
  auto f = std::make_shared<Frame>();
  f->field.reset(index, time_s, picture_type_from_char(picture_type[0]), width_px, height_px);
  const auto a = vectors.unchecked<2>();
  f->field.reserve(static_cast<std::size_t>(a.shape(0)));
  for (py::ssize_t i = 0; i < a.shape(0); ++i) {
    BlockVector v;
    v.source = checked<std::int32_t>(a(i, 0), 0, i);
    v.w = checked<std::uint8_t>(a(i, 1), 1, i);
    v.h = checked<std::uint8_t>(a(i, 2), 2, i);
    v.src_x = checked<std::int16_t>(a(i, 3), 3, i);
    v.src_y = checked<std::int16_t>(a(i, 4), 4, i);
    v.dst_x = checked<std::int16_t>(a(i, 5), 5, i);
    v.dst_y = checked<std::int16_t>(a(i, 6), 6, i);
    v.motion_x = checked<std::int32_t>(a(i, 7), 7, i);
    v.motion_y = checked<std::int32_t>(a(i, 8), 8, i);
    v.motion_scale = checked<std::uint16_t>(a(i, 9), 9, i);
    if (v.source == 0 || v.motion_scale == 0)
      throw ConfigError(fmt::format("vectors[{}]: source and motion_scale must be non-zero", i));
    f->field.add(v);
  }
  if (!picture.is_none()) {
    const auto img = picture.cast<py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>>();
    if (img.ndim() != 2 || img.shape(0) != height_px || img.shape(1) != width_px)
      throw ConfigError(fmt::format("picture: expected a ({}, {}) uint8 array (rows, columns) of the luma",
                                    height_px, width_px));
    GrayImage g(width_px, height_px);
    std::copy(img.data(), img.data() + g.pixels.size(), g.pixels.begin());
    f->picture = std::move(g);
  }
  return f;
}

/// True when the file's first line (after '#' comments) is a motion-vector log header; the
/// tools tell a log from a video the same way (tools/common/field_input.cpp, not in the library).
/// Frames of a video or a motion-vector log, in display order.
class MvReader {
 public:
  MvReader(const std::string& path, bool picture, int threads)
      : path_(path), picture_(picture), input_(std::in_place, path, threads) {}

  /// The next frame, or nullptr at the end. Decodes without the GIL.
  std::shared_ptr<Frame> next() {
    auto f = std::make_shared<Frame>();
    bool got = false;
    {
      py::gil_scoped_release unlocked;
      const std::lock_guard lock(mutex_);  // one decoder: calls from several threads take turns
      if (input_) {
        GrayImage luma;
        got = input_->next(f->field, picture_ && input_->is_video() ? &luma : nullptr);
        if (got && picture_ && input_->is_video()) f->picture = std::move(luma);
      }
      if (got) ++frames_;
    }
    return got ? f : nullptr;
  }

  void close() {
    py::gil_scoped_release unlocked;
    const std::lock_guard lock(mutex_);
    input_.reset();
  }

  const std::string& path() const noexcept { return path_; }
  // A log's size and rate are not known up front: 0, as before its first frame.
  bool is_video() const noexcept { return input_ && input_->is_video(); }
  std::string codec_name() const { return is_video() ? input_->codec_name() : std::string{}; }
  int width_px() const { return is_video() ? input_->width_px() : 0; }
  int height_px() const { return is_video() ? input_->height_px() : 0; }
  double frame_rate_hz() const { return is_video() ? input_->frame_rate_hz() : 0.0; }
  std::optional<std::int64_t> frames_total() const {
    return is_video() ? input_->progress().frames_total : std::nullopt;
  }
  std::int64_t frames_read() const noexcept { return frames_; }
  std::int64_t corrupt_packets() const { return is_video() ? input_->corrupt_packets() : 0; }

 private:
  std::string path_;
  bool picture_;
  std::mutex mutex_;
  std::optional<av::FieldInput> input_;
  std::int64_t frames_ = 0;
};

}  // namespace

void bind_frames(py::module_& m) {
  py::class_<Frame, std::shared_ptr<Frame>>(m, "Frame",
                                            "One decoded frame: its motion vectors as FFmpeg exported them and, "
                                            "with picture=True, the decoded luma.")
      .def(py::init(&make_frame), py::arg("index"), py::arg("time_s"), py::arg("picture_type"), py::arg("vectors"),
           py::arg("width_px"), py::arg("height_px"), py::arg("picture") = py::none(),
           "A frame from vectors of another reader: an (N, 10) integer array in mv-extractor's column order "
           "and, optionally, the (height, width) uint8 luma.")
      .def_property_readonly("index", [](const Frame& f) { return f.field.frame_index(); },
                             "display-order index from 0")
      .def_property_readonly("time_s", [](const Frame& f) { return f.field.time_s(); },
                             "presentation time from the start of the stream, s")
      .def_property_readonly("picture_type", [](const Frame& f) { return std::string(1, to_char(f.field.type())); },
                             "'I', 'P', 'B' or '?'")
      .def_property_readonly("width_px", [](const Frame& f) { return f.field.width_px(); })
      .def_property_readonly("height_px", [](const Frame& f) { return f.field.height_px(); })
      .def_property_readonly("vectors", [](const Frame& f) { return vectors_array(f.field); },
                             "(N, 10) int32, columns source, w, h, src_x, src_y, dst_x, dst_y, motion_x, motion_y, "
                             "motion_scale (FFmpeg's AVMotionVector); a new array on each access")
      .def_property_readonly(
          "picture",
          [](py::object self) -> py::object {
            const Frame& f = self.cast<const Frame&>();
            if (!f.picture) return py::none();
            const GrayImage& g = *f.picture;
            // A read-only view into the frame's own pixels; the array keeps the frame alive.
            py::array_t<std::uint8_t> a({g.height_px, g.width_px}, {g.width_px, 1}, g.pixels.data(), self);
            a.attr("setflags")(py::arg("write") = false);
            return a;
          },
          "the decoded luma, (height, width) uint8, read-only; None unless read with picture=True")
      .def("__len__", [](const Frame& f) { return f.field.size(); })
      .def("__repr__", [](const Frame& f) {
        return fmt::format("<mvnav.Frame {} {:.6f} s {} {}x{}, {} vectors{}>", f.field.frame_index(), f.field.time_s(),
                           to_char(f.field.type()), f.field.width_px(), f.field.height_px(), f.field.size(),
                           f.picture ? ", picture" : "");
      });
  m.attr("VECTOR_COLUMNS") = py::make_tuple("source", "w", "h", "src_x", "src_y", "dst_x", "dst_y", "motion_x",
                                            "motion_y", "motion_scale");

  py::class_<MvReader>(m, "MotionVectorReader",
                       "Iterator over the frames of a video (any file or URL FFmpeg opens whose codec exports motion "
                       "vectors) or of a motion-vector log (mvnav-odom --dump-mvs), in display order.")
      .def(py::init<const std::string&, bool, int>(), py::arg("path"), py::arg("picture") = false,
           py::arg("threads") = 1)
      .def("__iter__", [](py::object self) { return self; })
      .def("__next__",
           [](MvReader& r) {
             auto f = r.next();
             if (!f) throw py::stop_iteration();
             return f;
           })
      .def("close", &MvReader::close, "Closes the input now (iteration then ends).")
      .def("__enter__", [](py::object self) { return self; })
      .def("__exit__", [](MvReader& r, py::args) { r.close(); })
      .def_property_readonly("path", &MvReader::path)
      .def_property_readonly("is_video", &MvReader::is_video, "False for a motion-vector log (no pictures)")
      .def_property_readonly("codec_name", &MvReader::codec_name, "FFmpeg's codec name; '' for a log")
      .def_property_readonly("width_px", &MvReader::width_px, "0 for a log (each frame carries its size)")
      .def_property_readonly("height_px", &MvReader::height_px)
      .def_property_readonly("frame_rate_hz", &MvReader::frame_rate_hz, "nominal rate; 0.0 for a log")
      .def_property_readonly("frames_total", &MvReader::frames_total, "the container's frame count, or None")
      .def_property_readonly("frames_read", &MvReader::frames_read)
      .def_property_readonly("corrupt_packets", &MvReader::corrupt_packets);
}

}  // namespace mvnav::python
