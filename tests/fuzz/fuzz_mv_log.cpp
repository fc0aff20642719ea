// libFuzzer target: a motion-vector log (any bytes) through MvLogReader into both odometry
// methods (PlanarOdometry, VOdometry) and the precipice detector's three methods, as
// mvnav-odom and mvnav-cliff feed them. Every field read must also survive a write/read
// round trip unchanged (mv_log.hpp's promise), and the poses must stay finite.
#include "mvnav/camera.hpp"
#include "mvnav/error.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/mv_log.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/precipice.hpp"
#include "mvnav/vodometry.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <sstream>
#include <string>

namespace {

// Frames judged per input: enough for the detectors' persistence and trend windows.
constexpr int kMaxFrames = 48;
// --min-valid-blocks 8: small frames (cheap, quick to mutate) still reach the estimators.
const mvnav::VOdometryParams kThesisParams{.min_valid_blocks = 8};

void check_round_trip(const mvnav::MotionField& field) {
  std::stringstream log;
  mvnav::MvLogWriter writer(log, field.has_centroids());
  writer.write(field);
  mvnav::MvLogReader reader(log, "round-trip");
  mvnav::MotionField back;
  if (!reader.next(back) || !(back == field)) std::abort();
}

struct Pipeline {
  mvnav::PlanarOdometry planar;
  mvnav::VOdometry thesis;
  mvnav::PrecipiceDetector held;
  mvnav::PrecipiceDetector thesis_rule;
  mvnav::PrecipiceDetector slope;

  explicit Pipeline(const mvnav::CameraSetup& setup)
      : planar(setup),
        thesis(setup, kThesisParams),
        held(thesis.estimator().lut()),
        thesis_rule(thesis.estimator().lut(), mvnav::PrecipiceParams::thesis()),
        slope(thesis.estimator().lut(), mvnav::PrecipiceParams::slope()) {}

  void feed(const mvnav::MotionField& field, int n) {
    (void)planar.update(field);
    const mvnav::OdometryStep& step = thesis.update(field);
    // Alternate the caller's context so both the odometry-driven and the commanded path run.
    mvnav::PrecipiceContext context;
    context.commanded_forward = (n / 8) % 2 == 1;
    (void)held.update(field, step, context);
    (void)thesis_rule.update(field, step, context);
    (void)slope.update(field, step, context);
    // Whatever the vectors, the accumulated motion a robot would act on stays a number.
    const auto finite = [](const mvnav::Pose2& p, double distance_m, double turn_rad) {
      return std::isfinite(p.x_m) && std::isfinite(p.y_m) && std::isfinite(p.yaw_rad) && std::isfinite(distance_m) &&
             std::isfinite(turn_rad);
    };
    if (!finite(planar.pose(), planar.distance_m(), planar.turn_rad()) ||
        !finite(thesis.pose(), thesis.distance_m(), thesis.turn_rad()))
      std::abort();
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    mvnav::MvLogReader reader(in, "fuzz.csv");
    mvnav::MotionField field;
    std::optional<Pipeline> pipeline;
    for (int n = 0; n < kMaxFrames && reader.next(field); ++n) {
      check_round_trip(field);
      if (!pipeline) {
        // The tools take the frame size from the input and the rest from the thesis rig.
        mvnav::CameraSetup setup;
        setup.width_px = field.width_px();
        setup.height_px = field.height_px();
        pipeline.emplace(setup);
      } else if (field.width_px() != pipeline->thesis.estimator().lut().width_px() ||
                 field.height_px() != pipeline->thesis.estimator().lut().height_px()) {
        return 0;  // the tools refuse a size change (FormatError)
      }
      pipeline->feed(field, n);
    }
  } catch (const mvnav::Error&) {
    // Bad logs and frame sizes no camera setup fits are refused with mvnav errors; anything
    // else escapes and libFuzzer reports it.
  }
  return 0;
}
