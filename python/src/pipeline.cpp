// mvnav.Pipeline: mvnav::OdometryPipeline (and, on request, a PrecipiceDetector on the same
// fields) fed one Frame at a time, with the per-frame results as read-only Python objects.
#include "bindings.hpp"
#include "odom_rows.hpp"

#include "mvnav/error.hpp"
#include "mvnav/pipeline.hpp"
#include "mvnav/precipice.hpp"

#include <fmt/format.h>
#include <pybind11/eigen.h>
#include <pybind11/operators.h>
#include <pybind11/stl.h>

#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

namespace mvnav::python {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// One frame's result, copied out of the pipeline (its PipelineFrame points into state the
/// next push() overwrites).
struct Step {
  std::int64_t frame_index = 0;
  double time_s = 0.0;
  PictureType type = PictureType::kUnknown;
  OdometryStep step{};
  PlanarStep planar{};
  Pose2 pose{};
  double distance_m = 0.0;
  double turn_rad = 0.0;
  StepPath path = StepPath::kDecoded;
  RefineStats refine{};
  std::shared_ptr<Frame> analysed;  ///< the field the estimators saw: one frame of motion per vector
  std::optional<PrecipiceReport> precipice;
  OdomRow row;
};

OdometryMethod method_from_name(const std::string& name) {
  if (name == "planar") return OdometryMethod::kPlanar;
  if (name == "thesis") return OdometryMethod::kThesis;
  throw ConfigError(fmt::format("method '{}': expected 'planar' or 'thesis'", name));
}

/// The detector's parameters by method name, as mvnav-cliff's --precipice-method; an empty
/// name takes the odometry method's default (planar -> planar, thesis -> held-reference).
PrecipiceParams precipice_params(const std::string& name, OdometryMethod odometry) {
  const std::string resolved =
      !name.empty() ? name : odometry == OdometryMethod::kPlanar ? "planar" : "held-reference";
  PrecipiceParams p;
  if (resolved == "planar") p = PrecipiceParams::planar();
  else if (resolved == "thesis") p = PrecipiceParams::thesis();
  else if (resolved == "slope") p = PrecipiceParams::slope();
  else if (resolved != "held-reference")
    throw ConfigError(fmt::format("precipice '{}': expected 'planar', 'held-reference', 'thesis' or 'slope'", name));
  p.validate();
  return p;
}

class Pipeline {
 public:
  Pipeline(const std::optional<CameraSetup>& setup, const std::string& method, int refine_iterations,
           int max_baseline, double search_range_px, const py::object& precipice)
      : setup_(setup), method_(method_from_name(method)) {
    params_.method = method_;
    params_.planar.search_range_px = search_range_px;
    params_.refine.iterations = refine_iterations;
    params_.max_baseline_frames = max_baseline;
    params_.planar.validate();
    params_.refine.validate();
    params_.validate();
    if (setup_) setup_->validate();  // early: the frame size is adopted at the first frame
    // precipice: None/False = off, True = the method's default detector, or a method name.
    if (py::isinstance<py::bool_>(precipice)) {
      if (precipice.cast<bool>()) precipice_ = precipice_params("", method_);
    } else if (!precipice.is_none()) {
      precipice_ = precipice_params(precipice.cast<std::string>(), method_);
    }
  }

  Step push(const Frame& frame, const PrecipiceContext& context) {
    py::gil_scoped_release unlocked;
    const std::lock_guard lock(mutex_);
    const MotionField& raw = frame.field;
    if (!pipeline_) start(raw);
    const GrayImage* picture = frame.picture ? &*frame.picture : nullptr;
    const PipelineFrame& f = pipeline_->push(raw, picture);
    Step s;
    s.frame_index = f.frame_index;
    s.time_s = f.time_s;
    s.type = f.type;
    s.step = f.step;
    s.planar = f.planar;
    s.pose = f.pose;
    s.distance_m = f.distance_m;
    s.turn_rad = f.turn_rad;
    s.path = f.path;
    s.refine = f.refine;
    s.analysed = std::make_shared<Frame>();
    if (f.field != nullptr) s.analysed->field = *f.field;
    // Fed as examples/robot_loop.cpp feeds it: the analysed field and the step applied.
    if (detector_ && f.field != nullptr) s.precipice = detector_->update(*f.field, f.step, context);
    s.row = odometry_row(f, raw, method_);
    return s;
  }

  std::optional<PrecipiceReport> overdue(double now_s, const PrecipiceContext& context) const {
    if (!detector_) throw ConfigError("overdue(): this Pipeline has no precipice detector (precipice=None)");
    return detector_->overdue(now_s, context);
  }

  [[nodiscard]] std::int64_t frames() const noexcept { return pipeline_ ? pipeline_->frames() : 0; }
  [[nodiscard]] std::int64_t long_steps() const noexcept { return pipeline_ ? pipeline_->long_steps() : 0; }
  [[nodiscard]] std::int64_t anchor_steps() const noexcept { return pipeline_ ? pipeline_->anchor_steps() : 0; }
  [[nodiscard]] RefineStats refine_totals() const { return pipeline_ ? pipeline_->refine_totals() : RefineStats{}; }
  /// The setup in use (the first frame's size), or the one given before the first frame.
  [[nodiscard]] std::optional<CameraSetup> setup() const {
    return pipeline_ ? std::optional<CameraSetup>(pipeline_->setup()) : setup_;
  }
  [[nodiscard]] const char* method() const noexcept { return method_ == OdometryMethod::kPlanar ? "planar" : "thesis"; }
  [[nodiscard]] std::optional<std::string> precipice_method() const {
    if (!precipice_) return std::nullopt;
    return std::string(to_string(precipice_->method));
  }

 private:
  /// The camera of the first frame, as mvnav-odom makes it: the frame size is the input's,
  /// and a calibrated lens must have been calibrated at that size.
  void start(const MotionField& first) {
    CameraSetup s = setup_.value_or(CameraSetup{});
    if (s.intrinsics && (s.width_px != first.width_px() || s.height_px != first.height_px()))
      throw ConfigError(fmt::format("setup: the lens (intrinsics) is calibrated for {}x{}, the video is {}x{}",
                                    s.width_px, s.height_px, first.width_px(), first.height_px()));
    s.width_px = first.width_px();
    s.height_px = first.height_px();
    pipeline_.emplace(s, params_);
    if (precipice_) detector_.emplace(s, *precipice_);
  }

  std::optional<CameraSetup> setup_;
  OdometryMethod method_;
  OdometryPipelineParams params_;
  std::optional<PrecipiceParams> precipice_;
  std::mutex mutex_;
  std::optional<OdometryPipeline> pipeline_;
  std::optional<PrecipiceDetector> detector_;
};

PrecipiceContext make_context(bool commanded_forward, double frame_age_s, double frame_period_s) {
  PrecipiceContext c;
  c.commanded_forward = commanded_forward;
  c.frame_age_s = frame_age_s;
  c.frame_period_s = frame_period_s;
  return c;
}

py::dict row_dict(const OdomRow& r) {
  py::dict d;
  d["frame"] = r.frame;
  d["time_s"] = r.time_s;
  d["type"] = std::string(1, r.type);
  d["motion"] = r.motion;
  d["valid_blocks"] = r.valid_blocks;
  d["step_cm"] = r.step_cm;
  d["step_deg"] = r.step_deg;
  d["distance_cm"] = r.distance_cm;
  d["angle_deg"] = r.angle_deg;
  d["x_cm"] = r.x_cm;
  d["y_cm"] = r.y_cm;
  d["yaw_deg"] = r.yaw_deg;
  return d;
}

std::string pose_repr(const Pose2& p) {
  return fmt::format("mvnav.Pose2(x_m={}, y_m={}, yaw_rad={})", p.x_m, p.y_m, p.yaw_rad);
}

void bind_values(py::module_& m) {
  py::class_<Pose2>(m, "Pose2", "Planar pose, m and rad (x forward, y left, yaw counter-clockwise).")
      .def(py::init([](double x, double y, double yaw) { return Pose2{x, y, yaw}; }), py::arg("x_m") = 0.0,
           py::arg("y_m") = 0.0, py::arg("yaw_rad") = 0.0)
      .def_readwrite("x_m", &Pose2::x_m)
      .def_readwrite("y_m", &Pose2::y_m)
      .def_readwrite("yaw_rad", &Pose2::yaw_rad)
      .def("inverse", &Pose2::inverse)
      .def("compose", [](const Pose2& a, const Pose2& b) { return compose(a, b); }, py::arg("other"),
           "self * other (other applied in self's frame), yaw wrapped to (-pi, pi].")
      .def(py::self == py::self)
      .def("__repr__", &pose_repr);

  py::class_<OdometryStep>(m, "OdometryStep", "A frame's step, either method (read-only).")
      .def_property_readonly("status", [](const OdometryStep& s) { return to_string(s.status); })
      .def_property_readonly("motion", [](const OdometryStep& s) { return to_string(s.motion); })
      .def_readonly("valid_blocks", &OdometryStep::valid_blocks)
      .def_readonly("forward_m", &OdometryStep::forward_m)
      .def_readonly("lateral_m", &OdometryStep::lateral_m)
      .def_readonly("yaw_rad", &OdometryStep::yaw_rad)
      .def_readonly("rigid", &OdometryStep::rigid);

  py::class_<PlanarStep>(m, "PlanarStep", "The planar fit of a step, T_prev_cur, with its covariance (read-only).")
      .def_property_readonly("status", [](const PlanarStep& s) { return to_string(s.status); })
      .def_readonly("forward_m", &PlanarStep::forward_m)
      .def_readonly("lateral_m", &PlanarStep::lateral_m)
      .def_readonly("yaw_rad", &PlanarStep::yaw_rad)
      .def_readonly("covariance", &PlanarStep::covariance, "3x3 of (x, y, yaw): m^2, m rad, rad^2")
      .def_readonly("inliers", &PlanarStep::inliers)
      .def_readonly("used", &PlanarStep::used)
      .def_readonly("sigma_px", &PlanarStep::sigma_px)
      .def_readonly("iterations", &PlanarStep::iterations)
      .def_readonly("median_motion_px", &PlanarStep::median_motion_px)
      .def_readonly("model_motion_px", &PlanarStep::model_motion_px)
      .def_property_readonly("dominant", [](const PlanarStep& s) { return to_string(s.dominant); });

  py::class_<RefineStats>(m, "RefineStats", "How a field's vectors were normalised (read-only).")
      .def_readonly("vectors_in", &RefineStats::vectors_in)
      .def_readonly("used", &RefineStats::used)
      .def_readonly("refined", &RefineStats::refined)
      .def_readonly("predicted", &RefineStats::predicted)
      .def_readonly("rescued", &RefineStats::rescued)
      .def_readonly("textured", &RefineStats::textured)
      .def_readonly("unmeasured_dropped", &RefineStats::unmeasured_dropped)
      .def_readonly("searched", &RefineStats::searched)
      .def_readonly("future_dropped", &RefineStats::future_dropped)
      .def_readonly("no_reference", &RefineStats::no_reference)
      .def_readonly("by_distance", &RefineStats::by_distance, "used vectors per reference distance, frames (index)")
      .def("typical_distance", &RefineStats::typical_distance);

  py::class_<TrendLine>(m, "TrendLine", "Least-squares line through a band's last values (read-only).")
      .def_readonly("count", &TrendLine::count)
      .def_readonly("intercept_m", &TrendLine::intercept_m)
      .def_readonly("slope_m_per_frame", &TrendLine::slope_m_per_frame)
      .def("predicted_next_m", &TrendLine::predicted_next_m);

  py::class_<BandEvidence>(m, "BandEvidence", "One band's evidence in one frame (read-only).")
      .def_readonly("patch_step_m", &BandEvidence::patch_step_m)
      .def_readonly("patch_vectors", &BandEvidence::patch_vectors)
      .def_readonly("patch_valid", &BandEvidence::patch_valid)
      .def_readonly("valid_patches", &BandEvidence::valid_patches)
      .def_readonly("valid", &BandEvidence::valid)
      .def_readonly("mean_step_m", &BandEvidence::mean_step_m)
      .def_readonly("trend", &BandEvidence::trend)
      .def_readonly("relative_step", &BandEvidence::relative_step)
      .def_readonly("baseline_ratio", &BandEvidence::baseline_ratio)
      .def_readonly("relative_slope_per_frame", &BandEvidence::relative_slope_per_frame)
      .def_readonly("invalid_run", &BandEvidence::invalid_run)
      .def_readonly("valid_run", &BandEvidence::valid_run)
      .def_readonly("flagged", &BandEvidence::flagged);

  py::class_<PrecipiceReport>(m, "PrecipiceReport", "The precipice detector's verdict on one frame (read-only).")
      .def_readonly("frame_index", &PrecipiceReport::frame_index)
      .def_readonly("time_s", &PrecipiceReport::time_s)
      .def_property_readonly("state", [](const PrecipiceReport& r) { return std::string(to_string(r.state)); },
                             "'CLEAR', 'WATCHING', 'WARNING' or 'PANIC'")
      .def_readonly("watching", &PrecipiceReport::watching)
      .def_readonly("warning", &PrecipiceReport::warning)
      .def_readonly("panic", &PrecipiceReport::panic, "stop now")
      .def_property_readonly("reason", [](const PrecipiceReport& r) { return std::string(to_string(r.reason)); },
                             "'none', 'edge', 'too few vectors', 'stale frame', 'frame gap', 'no data', "
                             "'motion mismatch' or 'view lost'")
      .def_readonly("forward", &PrecipiceReport::forward)
      .def_readonly("judged", &PrecipiceReport::judged)
      .def_readonly("band_vectors", &PrecipiceReport::band_vectors)
      .def_readonly("reference_step_m", &PrecipiceReport::reference_step_m)
      .def_readonly("reference_held", &PrecipiceReport::reference_held)
      .def_readonly("reference_reanchored", &PrecipiceReport::reference_reanchored)
      .def_readonly("odometry_step_m", &PrecipiceReport::odometry_step_m)
      .def_readonly("predicted_step", &PrecipiceReport::predicted_step)
      .def_readonly("bands", &PrecipiceReport::bands, "WATCHING, WARNING, PANIC")
      .def("__repr__", [](const PrecipiceReport& r) {
        return fmt::format("<mvnav.PrecipiceReport frame {} {} ({})>", r.frame_index, to_string(r.state),
                           to_string(r.reason));
      });
}

}  // namespace

void bind_pipeline(py::module_& m) {
  bind_values(m);

  py::class_<Step>(m, "PipelineStep", "One frame through the pipeline (read-only).")
      .def_readonly("frame_index", &Step::frame_index)
      .def_readonly("time_s", &Step::time_s)
      .def_property_readonly("picture_type", [](const Step& s) { return std::string(1, to_char(s.type)); })
      .def_readonly("step", &Step::step, "the step applied (an intra frame repeats the last)")
      .def_readonly("planar", &Step::planar, "the planar fit applied (planar method)")
      .def_readonly("pose", &Step::pose, "of the rotation centre in the start frame")
      .def_readonly("distance_m", &Step::distance_m, "accumulated signed forward travel")
      .def_readonly("turn_rad", &Step::turn_rad, "accumulated turn, counter-clockwise positive, not wrapped")
      .def_property_readonly("covariance", [](const Step& s) -> Eigen::Matrix3d { return s.planar.covariance; },
                             "the planar step's 3x3 covariance of (x, y, yaw); zero for the thesis method")
      .def_property_readonly("path", [](const Step& s) { return to_string(s.path); },
                             "which path the step took: decoded vectors, refined on the pictures, long baseline")
      .def_readonly("refine", &Step::refine)
      .def_readonly("analysed", &Step::analysed, "the field analysed (one frame of motion per vector), a Frame")
      .def_readonly("precipice", &Step::precipice, "a PrecipiceReport, or None without a detector")
      .def_property_readonly("row", [](const Step& s) { return row_dict(s.row); },
                             "the row `mvnav-odom FILE` writes for this frame, unrounded, CSV column names")
      .def("__repr__", [](const Step& s) {
        return fmt::format("<mvnav.PipelineStep frame {} {} x {:.4f} m y {:.4f} m yaw {:.4f} rad>", s.frame_index,
                           to_char(s.type), s.pose.x_m, s.pose.y_m, s.pose.yaw_rad);
      });

  py::class_<Pipeline>(m, "Pipeline",
                       "The default odometry path of one stream (mvnav::OdometryPipeline), one push() per decoded "
                       "frame in display order; with `precipice` also the precipice detector on the same fields.")
      .def(py::init<const std::optional<CameraSetup>&, const std::string&, int, int, double, const py::object&>(),
           py::kw_only(), py::arg("setup") = py::none(), py::arg("method") = "planar",
           py::arg("refine_iterations") = RefineParams{}.iterations,
           py::arg("max_baseline") = OdometryPipelineParams{}.max_baseline_frames, py::arg("search_range_px") = 0.0,
           py::arg("precipice") = py::none(),
           "setup: the camera as mounted (None: the thesis rig); its frame size is taken from the first frame. "
           "method: 'planar' or 'thesis'. precipice: None, True (the method's default detector) or 'planar', "
           "'held-reference', 'thesis', 'slope'.")
      .def(
          "push",
          [](Pipeline& p, const Frame& frame, bool commanded_forward, double frame_age_s, double frame_period_s) {
            return p.push(frame, make_context(commanded_forward, frame_age_s, frame_period_s));
          },
          py::arg("frame"), py::kw_only(), py::arg("commanded_forward") = false, py::arg("frame_age_s") = kNaN,
          py::arg("frame_period_s") = kNaN,
          "Feeds the next frame (read with picture=True for the default, refined path); returns a PipelineStep. "
          "The keywords are the precipice detector's context (mvnav::PrecipiceContext).")
      .def(
          "overdue",
          [](const Pipeline& p, double now_s, bool commanded_forward, double frame_period_s) {
            return p.overdue(now_s, make_context(commanded_forward, kNaN, frame_period_s));
          },
          py::arg("now_s"), py::kw_only(), py::arg("commanded_forward") = false, py::arg("frame_period_s") = kNaN,
          "The fail-safe PANIC while no frame arrives (on the frames' clock), or None.")
      .def_property_readonly("frames", &Pipeline::frames)
      .def_property_readonly("long_steps", &Pipeline::long_steps, "frames whose step came from a longer baseline")
      .def_property_readonly("anchor_steps", &Pipeline::anchor_steps,
                             "I/P frames measured against the last I/P (or key) picture")
      .def_property_readonly("refine_totals", &Pipeline::refine_totals)
      .def_property_readonly("setup", &Pipeline::setup)
      .def_property_readonly("method", &Pipeline::method)
      .def_property_readonly("precipice_method", &Pipeline::precipice_method);

  m.def("_odometry_search_range_px", &odometry_search_range_px, py::arg("codec_name"));
  m.attr("ODOMETRY_COLUMNS") = py::make_tuple("frame", "time_s", "type", "motion", "valid_blocks", "step_cm",
                                              "step_deg", "distance_cm", "angle_deg", "x_cm", "y_cm", "yaw_deg");
}

}  // namespace mvnav::python
