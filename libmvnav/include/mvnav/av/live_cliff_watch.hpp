#pragma once
/// @file live_cliff_watch.hpp  A CliffWatch (mvnav/cliff_watch.hpp) on a live source: waits
/// for each frame only until its absence becomes danger, raises the fail-safe PANIC while a
/// stall lasts (judged on the frames' clock, when it happens, not when the next frame comes),
/// stops the robot within the frame that raises PANIC, starts it once frames arrive, and
/// keeps each decision's latency. What mvnav-cliff runs.
///
/// A lossless file (LiveSource::lossless()) has no capture clock: its frames' ages say
/// nothing and it has no stall timer. One consumer thread; the source, watch and robot must
/// outlive this object.
#include "mvnav/av/live_source.hpp"
#include "mvnav/cliff_watch.hpp"
#include "mvnav/export.hpp"

#include <atomic>
#include <cstdint>
#include <exception>
#include <vector>

namespace mvnav::av {

/// What next() got.
struct LiveCliffEvent {
  enum class Kind : std::uint8_t {
    kFrame,  ///< a frame was decided
    kStall,  ///< no frame for too long: the fail-safe PANIC (frame = the last one's)
    kEnd,    ///< the input ended, or the interrupt flag was raised
    kLost,   ///< the input was lost mid-run (the robot was told to stop): rethrow `error`
  };
  Kind kind = Kind::kEnd;
  /// kFrame, kStall: the decision (valid until the next call).
  const PrecipiceReport* report = nullptr;
  /// kFrame: the frame's odometry step (valid until the next call).
  const OdometryStep* step = nullptr;
  /// kFrame: capture -> decision; kStall: the last frame's capture -> now. ms.
  double latency_ms = 0.0;
  /// The robot was sent E_STOP (rather than STOP) for this PANIC.
  bool emergency_stop = false;
  /// kLost: what the source threw.
  std::exception_ptr error;
};

/// The decisions' latency and the source's drops so far.
struct LiveCliffStats {
  double latency_median_ms = 0.0;
  double latency_p95_ms = 0.0;
  double latency_max_ms = 0.0;
  std::int64_t frames_dropped = 0;  ///< by the source, because the consumer was behind
};

class MVNAV_API LiveCliffWatch {
 public:
  /// `robot` may be nullptr; `commanded_forward`: the robot is believed to drive forward
  /// whatever it reports (PrecipiceContext::commanded_forward). `interrupt` (may be
  /// nullptr): next() returns kEnd once it is raised.
  LiveCliffWatch(LiveSource& source, CliffWatch& watch, WatchedRobot* robot = nullptr,
                 bool commanded_forward = false, const std::atomic<bool>* interrupt = nullptr);

  /// Waits for the next frame or stall decision. Throws what the robot throws (a lost link);
  /// an error of the input comes back as kLost.
  LiveCliffEvent next();

  /// The last frame delivered (its luma may be moved out).
  [[nodiscard]] LiveFrame& frame() noexcept { return frame_; }
  [[nodiscard]] LiveCliffStats stats() const;

 private:
  [[nodiscard]] PrecipiceContext context() const;
  [[nodiscard]] bool stop_for(const PrecipiceReport& r);
  [[nodiscard]] bool on_timeout(LiveCliffEvent& event);
  [[nodiscard]] LiveCliffEvent on_frame();

  LiveSource& source_;
  CliffWatch& watch_;
  WatchedRobot* robot_;
  bool commanded_forward_;
  const std::atomic<bool>* interrupt_;
  bool lossless_;
  double frame_period_s_;
  LiveClock::duration period_;
  LiveClock::time_point wake_ = LiveClock::time_point::max();
  LiveFrame frame_;
  PrecipiceReport stall_{};
  std::vector<double> latencies_;
};

}  // namespace mvnav::av
