#include "mvnav/cliff_watch.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

namespace mvnav {
namespace {

PlanarParams planar_params_for(const FieldRectifier& rectifier) {
  PlanarParams p;
  // A rectified field carries each vector's exact measured point.
  p.exact_positions = !rectifier.is_identity();
  return p;
}

const CliffWatchParams& checked(const CliffWatchParams& p) {
  if (p.method != OdometryMethod::kPlanar && p.method != OdometryMethod::kThesis)
    throw ConfigError(fmt::format("cliff watch: unknown odometry method {}", static_cast<int>(p.method)));
  return p;
}

}  // namespace

CliffWatch::CliffWatch(const CameraSetup& setup, const CliffWatchParams& params)
    : params_(checked(params)),
      rectifier_(setup),
      planar_(planar_params_for(rectifier_)),
      thesis_(rectifier_.ideal_setup(), params_.thesis),
      detector_(thesis_.lut(), params_.precipice),
      visual_(thesis_.lut().setup(), params_.thesis) {}

const OdometryStep& CliffWatch::estimate(const MotionField& raw) {
  field_ = &rectifier_.apply(raw);
  if (params_.method == OdometryMethod::kPlanar)
    step_ = to_odometry_step(planar_.estimate(*field_, thesis_.lut()));
  else
    step_ = thesis_.estimate(*field_, params_.thesis_debug ? &debug_ : nullptr);
  return step_;
}

const PrecipiceReport& CliffWatch::decide(const PrecipiceContext& context) {
  if (field_ == nullptr) throw ConfigError("cliff watch: decide() without a frame estimated");
  const PrecipiceReport& r = detector_.update(*field_, step_, context);
  field_ = nullptr;
  ++counts_.frames;
  count(r);
  visual_.apply(step_);
  return r;
}

std::optional<PrecipiceReport> CliffWatch::overdue(double now_s, const PrecipiceContext& context) {
  std::optional<PrecipiceReport> r = detector_.overdue(now_s, context);
  if (r) count(*r);
  return r;
}

void CliffWatch::count(const PrecipiceReport& r) noexcept {
  if (!r.panic) return;
  ++counts_.panics;
  if (counts_.first_panic_frame < 0) counts_.first_panic_frame = r.frame_index;
}

const Classification* CliffWatch::classification() const noexcept {
  return params_.method == OdometryMethod::kPlanar ? nullptr : &debug_.classification;
}

double CliffWatch::eval_top_fraction() const noexcept {
  return params_.method == OdometryMethod::kPlanar ? planar_.params().eval_top_fraction
                                                   : params_.thesis.eval_top_fraction;
}

const char* cliff_csv_header() noexcept {
  return "frame,time_s,motion,watching,warning,panic,state,reason,latency_ms";
}

std::string format_cliff_row(std::int64_t frame, double time_s, std::string_view motion, const PrecipiceReport& r,
                             double latency_ms) {
  return fmt::format("{},{:.6f},{},{:d},{:d},{:d},{},{},{:.3f}", frame, time_s, motion, r.watching, r.warning, r.panic,
                     to_string(r.state), to_string(r.reason), latency_ms);
}

std::string format_cliff_lost_row(std::int64_t frame, double time_s, const PrecipiceReport& last, double latency_ms) {
  return fmt::format("{},{:.6f},LOST,{:d},{:d},1,PANIC,input lost,{:.3f}", frame, time_s, last.watching, last.warning,
                     latency_ms);
}

}  // namespace mvnav
