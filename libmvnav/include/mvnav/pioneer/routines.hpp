#pragma once
/// @file routines.hpp  Whole routines on a connected PioneerDriver, each keeping the link
/// alive while it waits: drive at set velocities for a time, stop and wait until the robot
/// stands still, stream its SIPs. Each ends early once the caller's interrupt flag is raised,
/// and any error while the robot may move sends STOP before it propagates. What
/// mvnav-pioneer's drive, stop and monitor run.
#include "mvnav/export.hpp"
#include "mvnav/pioneer/driver.hpp"

#include <atomic>
#include <chrono>
#include <functional>
#include <string>

namespace mvnav::pioneer {

struct TimedDrive {
  double vel_m_s = 0.0;        ///< forward, + ahead
  double rot_vel_rad_s = 0.0;  ///< counter-clockwise +
  double seconds = 0.0;        ///< of session time (> 0)
  /// The motors must report enabled within this long.
  std::chrono::milliseconds motors_timeout{1500};
};

struct DriveOutcome {
  double driven_s = 0.0;     ///< session time between the velocity command and the end of the drive
  bool interrupted = false;  ///< ended early by the interrupt flag
};

/// Enables the motors, sends the velocities and keeps the link alive (a poll at least every
/// 50 ms) for `drive.seconds`, calling `on_poll(elapsed_s)` after each poll. Leaves the robot
/// moving: follow with stop_and_close(). Throws IoError naming `device` when the motors do
/// not report enabled (STOP sent first, as for any error).
MVNAV_API DriveOutcome drive_for(PioneerDriver& driver, const TimedDrive& drive, const std::string& device,
                       const std::atomic<bool>* interrupt = nullptr,
                       const std::function<void(double)>& on_poll = {});

/// STOP, a wait of up to `timeout` until both wheels report 0, CLOSE. Returns whether the
/// robot stood still. STOP again on any error.
MVNAV_API bool stop_and_close(PioneerDriver& driver, std::chrono::milliseconds timeout);

/// STOP, then waits until the robot stands still, in `slices` waits of `slice` each, which
/// the interrupt flag ends early (the STOP is already out); then CLOSE. Returns whether it
/// stood still.
MVNAV_API bool stop_and_wait(PioneerDriver& driver, int slices, std::chrono::milliseconds slice,
                   const std::atomic<bool>* interrupt = nullptr);

/// Streams the SIPs for `seconds` of session time (0: until interrupted): `on_sip(elapsed_s,
/// state)` for each poll that decoded one (polls every 100 ms at most). Then STOP and CLOSE.
MVNAV_API void stream_sips(PioneerDriver& driver, double seconds, const std::atomic<bool>* interrupt,
                 const std::function<void(double, const RobotState&)>& on_sip);

}  // namespace mvnav::pioneer
