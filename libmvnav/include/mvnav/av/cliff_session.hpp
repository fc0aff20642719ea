#pragma once
/// @file cliff_session.hpp  A precipice watch on a live source, put together for a run: the
/// CliffWatch of the source's camera, driven by LiveCliffWatch (stalls, the robot's stop),
/// one CSV row per decision (and a side log's, e.g. the robot's wheels), the pictures fed,
/// and how the run ended. What mvnav-cliff runs; the caller opens and completes the files
/// and says what happened. One consumer thread.
#include "mvnav/av/live_cliff_watch.hpp"
#include "mvnav/av/live_source.hpp"
#include "mvnav/camera.hpp"
#include "mvnav/cliff_watch.hpp"
#include "mvnav/export.hpp"
#include "mvnav/viz/watch_pictures.hpp"

#include <atomic>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <string_view>

namespace mvnav::av {

/// One decision, with the frame it is about.
struct CliffDecision {
  const LiveCliffEvent& event;  ///< kFrame or kStall
  bool stall = false;
  std::int64_t frame = 0;   ///< the frame decided; a stall: the last frame's index
  double time_s = 0.0;      ///< its time; a stall: now, on the frames' clock
  std::string_view motion;  ///< the step's motion class, or "STALL"
};

struct CliffRunOptions {
  WatchedRobot* robot = nullptr;                 ///< stopped within the frame that raises PANIC; may be null
  bool commanded_forward = false;                ///< PrecipiceContext::commanded_forward whatever the robot says
  const std::atomic<bool>* interrupt = nullptr;  ///< the run ends (kInterrupted) once raised
  bool stop_on_panic = false;                    ///< end at the first PANIC (a stall's included)
  std::ostream* csv = nullptr;                   ///< cliff_csv_header(), then one row per decision
  /// The robot's log (WatchedRobot::log_row), a row per frame (not for stalls) before its CSV row.
  std::ostream* robot_log = nullptr;
  viz::WatchPictures* pictures = nullptr;  ///< offered every decided frame (not stalls)
  /// After each decision's rows (status lines and the like).
  std::function<void(const CliffDecision&)> on_decision;
};

struct CliffRunOutcome {
  enum class End : std::uint8_t {
    kEnded,        ///< the input ended
    kInterrupted,  ///< the interrupt was raised: the robot stopped first, then the source
    kPanic,        ///< stop_on_panic: the first PANIC (the source is stopped)
    kLost,         ///< the input was lost mid-run (the robot was told to stop, the LOST row written): rethrow `error`
  };
  End end = End::kEnded;
  PrecipiceReport report{};  ///< kPanic: the PANIC
  std::exception_ptr error;  ///< kLost: what the source threw
};

class MVNAV_API CliffSession {
 public:
  /// The watch (ConfigError for bad params) of `setup`, the camera as mounted at the open
  /// `source`'s frame size.
  CliffSession(std::unique_ptr<LiveSource> source, const CameraSetup& setup, const CliffWatchParams& params);
  ~CliffSession();
  CliffSession(const CliffSession&) = delete;
  CliffSession& operator=(const CliffSession&) = delete;

  /// Decides frames (and stalls) until the run ends. Throws what the robot, the streams'
  /// callbacks and `on_decision` throw. Call once.
  CliffRunOutcome run(const CliffRunOptions& options);

  [[nodiscard]] LiveSource& source() noexcept { return *source_; }
  [[nodiscard]] CliffWatch& watch() noexcept { return watch_; }
  [[nodiscard]] const CliffWatch& watch() const noexcept { return watch_; }
  /// The last frame delivered.
  [[nodiscard]] LiveFrame& frame() noexcept;
  /// Latency and drops so far (zeros before run()).
  [[nodiscard]] LiveCliffStats stats() const;

 private:
  void write_rows(const CliffRunOptions& options, const CliffDecision& d);
  [[nodiscard]] std::string lost_row();

  std::unique_ptr<LiveSource> source_;
  CliffWatch watch_;
  std::unique_ptr<LiveCliffWatch> loop_;
  LiveFrame idle_frame_;  // frame() before run()
};

}  // namespace mvnav::av
