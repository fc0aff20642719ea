#pragma once
/// @file pty_server.hpp  A SimRobot (sim_robot.hpp) served in real time on a pseudo-terminal,
/// so that programs that open a serial device (mvnav-pioneer, mvnav-cliff --pioneer) talk to
/// it as to a robot: what mvnav-pioneer-sim runs. The robot's clock follows the wall clock.
/// POSIX; not thread-safe.
#include "mvnav/export.hpp"
#include "mvnav/pioneer/sim_robot.hpp"

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

namespace mvnav::pioneer {

struct PtyServeOptions {
  /// Send every packet in its own write, 3 ms apart (SimFaults::split_packets on a real tty).
  bool split_packets = false;
  /// End 0.2 s after the first client session closes.
  bool exit_after_close = false;
  /// End after this long, s (0 = no limit).
  double max_seconds = 0.0;
  /// End once raised (e.g. by a signal handler); nullptr = never. Must outlive serve().
  const std::atomic<bool>* stop = nullptr;
  /// Robot time of the next thing the caller must do (a camera frame), s; the waits end by then.
  std::function<double()> next_due_s;
  /// After each turn (the robot advanced to now, its output written): the caller's work.
  std::function<void(const SimRobot&)> on_turn;
};

enum class PtyServeEnd : std::uint8_t { kStopped, kSessionClosed, kMaxSeconds };

struct PtyServeResult {
  PtyServeEnd end = PtyServeEnd::kStopped;
  std::uint64_t writes_dropped = 0;  ///< output nobody read (the pty's buffer was full)
};

class MVNAV_API PtyServer {
 public:
  /// Creates the pty. Its slave side is held open in raw mode, so its settings are raw
  /// before any client opens it and there is no hang-up between clients. Throws IoError.
  PtyServer();
  ~PtyServer();
  PtyServer(const PtyServer&) = delete;
  PtyServer& operator=(const PtyServer&) = delete;

  /// The path clients open, e.g. /dev/pts/3.
  [[nodiscard]] const std::string& slave_name() const noexcept { return slave_name_; }
  /// Serves `robot` until options.stop, exit_after_close or max_seconds ends it. Throws what
  /// on_turn throws.
  PtyServeResult serve(SimRobot& robot, const PtyServeOptions& options);

 private:
  int master_ = -1;
  int slave_ = -1;
  std::string slave_name_;
};

/// The robot's final true and odometric pose and its session counts as CSV (mvnav-pioneer-sim
/// --pose-out): a header line and one row, mm and degrees.
[[nodiscard]] MVNAV_API std::string pose_report_csv(const SimRobot& robot);

}  // namespace mvnav::pioneer
