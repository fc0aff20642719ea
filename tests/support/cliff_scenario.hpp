#pragma once
/// @file cliff_scenario.hpp  One simulated run of the precipice detector, as a robot meets it
/// without commanded motion: mvnav::sim (the thesis camera) -> MvEncoder (mpeg4 quarter-pel)
/// -> odometry (planar or thesis) -> precipice_step(), on a virtual clock. Used by the sim
/// tests (tests/sim/test_precipice_sim.cpp) and the bench (tests/bench/bench_precipice.cpp).
///
/// Edge runs: the robot drives one constant (v, w) arc; the edge is a straight line that the
/// camera's foot point meets after `cross_m` of arc, with its normal `incidence_rad` off the
/// heading there (0: head on at the crossing). The run ends when the foot point reaches the
/// line. Edge-free runs: any list of segments (arcs, S-curves, turns in place, stops).
#include "mvnav/precipice.hpp"
#include "mvnav/sim/sensor.hpp"
#include "mvnav/sim/surface.hpp"
#include "mvnav/sim/trajectory.hpp"

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace mvnav::testing {

/// The benches' floors ("brick", "carpet", "tile" with a glare spot, "corridor"): the
/// odometry bench's seeds and looks. Throws std::invalid_argument for another name.
struct BenchFloor {
  std::shared_ptr<const sim::Surface> surface;
  sim::SensorParams sensor;
};
[[nodiscard]] BenchFloor make_bench_floor(const std::string& name);

/// What lies beyond the edge.
enum class Beyond : std::uint8_t { kNone, kPaper, kStairwell, kStep18, kStep10, kVoid };
[[nodiscard]] const char* to_string(Beyond b) noexcept;

/// The odometry feeding the detector: the planar estimate with PrecipiceParams::planar(), or
/// the thesis classifier with the held-reference detector (mvnav-cliff --method thesis).
enum class CliffMethod : std::uint8_t { kPlanar, kThesis };

struct CliffScenario {
  std::string surface = "brick";  ///< brick, carpet, tile (with glare), corridor
  Beyond beyond = Beyond::kNone;
  double v_m_s = 0.25;            ///< edge runs: the arc's speed
  double w_rad_s = 0.0;           ///< edge runs: the arc's turn rate (v / radius), CCW positive
  double cross_m = 1.5;           ///< edge runs: arc length to the crossing, m
  double incidence_rad = 0.0;     ///< edge runs: edge normal minus heading at the crossing
  std::vector<sim::Segment> segments;  ///< edge-free runs: the path (after 0.3 s at rest)
  /// The robot reaches the first (v, w) from rest at this acceleration, m/s^2 (w scaled
  /// alike, so an arc keeps its radius; a turn in place reaches w when 0.5 m of lever would
  /// reach v); 0: at once. 0.3 m/s^2 is the Pioneer's default.
  double accel_m_s2 = 0.3;
  double fps = 10.0;
  std::uint64_t seed = 1;         ///< sensor noise and the start pose on the surface
  CliffMethod method = CliffMethod::kPlanar;
  bool trace = false;             ///< one line per frame on stderr (debugging)
  /// The detector's parameters; default: the method's (PrecipiceParams::planar() / {}).
  std::optional<PrecipiceParams> precipice;
};

struct CliffResult {
  std::int64_t frames = 0;
  bool panicked = false;
  double panic_edge_m = 0.0;   ///< camera foot point to the edge line at the first PANIC, m (edge runs)
  double panic_time_s = 0.0;
  DangerReason reason = DangerReason::kNone;  ///< of the first PANIC
  int panic_frames = 0;
  std::map<DangerReason, int> reasons;        ///< PANIC frames by reason
  std::int64_t judged_frames = 0;
  int watching_frames = 0;  ///< frames with WATCHING raised (a margin on edge-free runs)
  int warning_frames = 0;   ///< frames with WARNING raised (one step from PANIC)
};

/// Runs one scenario. Throws mvnav::Error kinds for bad settings.
[[nodiscard]] CliffResult run_cliff_scenario(const CliffScenario& scenario);

/// From rest to (v, w) at acceleration a (m/s^2) in slices of at most 10 ms; w scaled with v
/// (a turn in place: as if 0.5 m of lever reached v).
[[nodiscard]] std::vector<sim::Segment> ramp_segments(double v_m_s, double w_rad_s, double accel_m_s2);

/// A stop from v at a constant deceleration a (m/s^2), after `cruise_s` at v, as segments of
/// at most 10 ms (the simulator's segments are constant-velocity).
[[nodiscard]] std::vector<sim::Segment> stop_segments(double v_m_s, double w_rad_s, double cruise_s, double decel_m_s2,
                                                      double rest_s = 0.5);

}  // namespace mvnav::testing
