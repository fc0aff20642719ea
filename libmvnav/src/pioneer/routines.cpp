#include "mvnav/pioneer/routines.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace mvnav::pioneer {
namespace {

bool raised(const std::atomic<bool>* flag) noexcept { return flag != nullptr && flag->load(); }

/// Runs `body`; on any exception sends STOP (the robot may be moving) and rethrows.
template <typename Body>
auto stopping_on_error(PioneerDriver& driver, Body&& body) {
  try {
    return body();
  } catch (...) {
    driver.try_stop();
    throw;
  }
}

}  // namespace

DriveOutcome drive_for(PioneerDriver& d, const TimedDrive& drive, const std::string& device,
                       const std::atomic<bool>* interrupt, const std::function<void(double)>& on_poll) {
  return stopping_on_error(d, [&] {
    d.enable_motors(true);
    if (!d.wait_for_motors(true, drive.motors_timeout))
      throw IoError(fmt::format("Pioneer on '{}': motors did not enable (FLAGS bit 0 stayed 0; is the motor power "
                                "switch on?)",
                                device));
    d.set_velocity(drive.vel_m_s, drive.rot_vel_rad_s);
    DriveOutcome out;
    const double start = d.session_time_s();
    while (d.session_time_s() - start < drive.seconds) {
      if (raised(interrupt)) {
        out.interrupted = true;
        break;
      }
      const double left = drive.seconds - (d.session_time_s() - start);
      d.poll(std::chrono::milliseconds(std::max(1L, std::min(50L, std::lround(left * 1000.0)))));
      if (on_poll) on_poll(d.session_time_s() - start);
    }
    out.driven_s = d.session_time_s() - start;
    return out;
  });
}

bool stop_and_close(PioneerDriver& d, std::chrono::milliseconds timeout) {
  return stopping_on_error(d, [&] {
    d.stop();
    const bool still = d.wait_until_stopped(timeout);
    d.close();
    return still;
  });
}

bool stop_and_wait(PioneerDriver& d, int slices, std::chrono::milliseconds slice, const std::atomic<bool>* interrupt) {
  d.stop();
  bool still = false;
  for (int i = 0; i < slices && !still && !raised(interrupt); ++i) still = d.wait_until_stopped(slice);
  d.close();
  return still;
}

void stream_sips(PioneerDriver& d, double seconds, const std::atomic<bool>* interrupt,
                 const std::function<void(double, const RobotState&)>& on_sip) {
  stopping_on_error(d, [&] {
    const double start = d.session_time_s();
    while (!raised(interrupt) && (seconds == 0.0 || d.session_time_s() - start < seconds)) {
      if (d.poll(std::chrono::milliseconds(100)) == 0) continue;
      on_sip(d.session_time_s() - start, d.state());
    }
    d.stop();
    d.close();
  });
}

}  // namespace mvnav::pioneer
