#pragma once
/// @file v4l2_controls.hpp  Locking a V4L2 camera's automatic exposure, gain and white
/// balance (the thesis' caveat: auto brightness creates false motion), and saying what
/// was set. Linux V4L2 ioctls (VIDIOC_QUERYCTRL, VIDIOC_G_CTRL, VIDIOC_S_CTRL); no FFmpeg.
#include "mvnav/export.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace mvnav::av {

/// The automatic controls libmvnav switches off, by their V4L2 names.
enum class AutoControl : std::uint8_t {
  kExposureAuto,          ///< V4L2_CID_EXPOSURE_AUTO (menu) -> V4L2_EXPOSURE_MANUAL
  kExposureAutoPriority,  ///< V4L2_CID_EXPOSURE_AUTO_PRIORITY -> 0 (frame rate stays fixed)
  kAutoGain,              ///< V4L2_CID_AUTOGAIN -> 0
  kAutoWhiteBalance,      ///< V4L2_CID_AUTO_WHITE_BALANCE -> 0
  kAutoBrightness,        ///< V4L2_CID_AUTOBRIGHTNESS -> 0
};

/// V4L2's own name of the control ("exposure_auto", "gain_automatic", ...).
[[nodiscard]] MVNAV_API const char* to_string(AutoControl c) noexcept;

/// What a device says about one control.
struct ControlInfo {
  std::string name;      ///< the driver's name ("Auto Exposure")
  std::int32_t minimum = 0;
  std::int32_t maximum = 0;
  bool disabled = false;  ///< present but disabled / read-only / inactive
  /// For menu controls: the menu entries the driver accepts (index values).
  std::vector<std::int32_t> menu_values{};
};

/// The control interface of a camera; V4L2 in production, a fake in tests.
class MVNAV_API ControlDevice {
 public:
  virtual ~ControlDevice() = default;
  /// nullopt when the device has no such control.
  virtual std::optional<ControlInfo> query(AutoControl c) = 0;
  /// Current value; nullopt (errno text in `error`) when it cannot be read.
  virtual std::optional<std::int32_t> get(AutoControl c, std::string& error) = 0;
  /// Sets the value; false (errno text in `error`) when the driver refuses.
  virtual bool set(AutoControl c, std::int32_t value, std::string& error) = 0;
};

/// Switches every automatic control of `device` off (exposure to manual), re-reading each
/// value to confirm. Returns one line per control, e.g.
/// "exposure_auto: aperture priority (3) -> manual (1)", "gain_automatic: not present",
/// "white_balance_automatic: could not set 0: Input/output error". Never throws for a
/// control the camera lacks or refuses: the report says so.
[[nodiscard]] MVNAV_API std::vector<std::string> lock_auto_controls(ControlDevice& device);

/// Opens a V4L2 device node (e.g. "/dev/video0") for its controls. Throws IoError naming
/// the device when it cannot be opened or is not a V4L2 device.
[[nodiscard]] MVNAV_API std::unique_ptr<ControlDevice> open_v4l2_controls(const std::string& device);

}  // namespace mvnav::av
