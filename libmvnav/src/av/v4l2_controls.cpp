#include "mvnav/av/v4l2_controls.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>
#include <linux/videodev2.h>

#include <fcntl.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace mvnav::av {

namespace {

std::uint32_t v4l2_id(AutoControl c) noexcept {
  switch (c) {
    case AutoControl::kExposureAuto: return V4L2_CID_EXPOSURE_AUTO;
    case AutoControl::kExposureAutoPriority: return V4L2_CID_EXPOSURE_AUTO_PRIORITY;
    case AutoControl::kAutoGain: return V4L2_CID_AUTOGAIN;
    case AutoControl::kAutoWhiteBalance: return V4L2_CID_AUTO_WHITE_BALANCE;
    case AutoControl::kAutoBrightness: return V4L2_CID_AUTOBRIGHTNESS;
  }
  return 0;
}

int xioctl(int fd, unsigned long request, void* arg) {
  int rc = 0;
  do {
    rc = ::ioctl(fd, request, arg);
  } while (rc == -1 && errno == EINTR);
  return rc;
}

class V4l2ControlDevice final : public ControlDevice {
 public:
  explicit V4l2ControlDevice(int fd) : fd_(fd) {}
  ~V4l2ControlDevice() override { ::close(fd_); }
  V4l2ControlDevice(const V4l2ControlDevice&) = delete;
  V4l2ControlDevice& operator=(const V4l2ControlDevice&) = delete;

  std::optional<ControlInfo> query(AutoControl c) override {
    v4l2_queryctrl q{};
    q.id = v4l2_id(c);
    if (xioctl(fd_, VIDIOC_QUERYCTRL, &q) != 0) return std::nullopt;
    ControlInfo info;
    info.name = reinterpret_cast<const char*>(q.name);
    info.minimum = q.minimum;
    info.maximum = q.maximum;
    info.disabled = (q.flags & (V4L2_CTRL_FLAG_DISABLED | V4L2_CTRL_FLAG_READ_ONLY | V4L2_CTRL_FLAG_INACTIVE)) != 0;
    if (q.type == V4L2_CTRL_TYPE_MENU || q.type == V4L2_CTRL_TYPE_INTEGER_MENU) {
      for (std::int32_t i = q.minimum; i <= q.maximum; ++i) {
        v4l2_querymenu m{};
        m.id = q.id;
        m.index = static_cast<std::uint32_t>(i);
        if (xioctl(fd_, VIDIOC_QUERYMENU, &m) == 0) info.menu_values.push_back(i);
      }
    }
    return info;
  }

  std::optional<std::int32_t> get(AutoControl c, std::string& error) override {
    v4l2_control ctl{};
    ctl.id = v4l2_id(c);
    if (xioctl(fd_, VIDIOC_G_CTRL, &ctl) != 0) {
      error = std::strerror(errno);
      return std::nullopt;
    }
    return ctl.value;
  }

  bool set(AutoControl c, std::int32_t value, std::string& error) override {
    v4l2_control ctl{};
    ctl.id = v4l2_id(c);
    ctl.value = value;
    if (xioctl(fd_, VIDIOC_S_CTRL, &ctl) != 0) {
      error = std::strerror(errno);
      return false;
    }
    return true;
  }

 private:
  int fd_;
};

std::string exposure_mode_name(std::int32_t v) {
  switch (v) {
    case V4L2_EXPOSURE_AUTO: return "auto (0)";
    case V4L2_EXPOSURE_MANUAL: return "manual (1)";
    case V4L2_EXPOSURE_SHUTTER_PRIORITY: return "shutter priority (2)";
    case V4L2_EXPOSURE_APERTURE_PRIORITY: return "aperture priority (3)";
    default: return fmt::format("mode {}", v);
  }
}

std::string value_name(AutoControl c, std::int32_t v) {
  if (c == AutoControl::kExposureAuto) return exposure_mode_name(v);
  return v != 0 ? fmt::format("on ({})", v) : "off (0)";
}

}  // namespace

const char* to_string(AutoControl c) noexcept {
  switch (c) {
    case AutoControl::kExposureAuto: return "exposure_auto";
    case AutoControl::kExposureAutoPriority: return "exposure_auto_priority";
    case AutoControl::kAutoGain: return "gain_automatic";
    case AutoControl::kAutoWhiteBalance: return "white_balance_automatic";
    case AutoControl::kAutoBrightness: return "brightness_automatic";
  }
  return "?";
}

std::vector<std::string> lock_auto_controls(ControlDevice& device) {
  std::vector<std::string> report;
  for (const AutoControl c : {AutoControl::kExposureAuto, AutoControl::kExposureAutoPriority, AutoControl::kAutoGain,
                              AutoControl::kAutoWhiteBalance, AutoControl::kAutoBrightness}) {
    const char* name = to_string(c);
    const std::optional<ControlInfo> info = device.query(c);
    if (!info) {
      report.push_back(fmt::format("{}: not present", name));
      continue;
    }
    if (info->disabled) {
      report.push_back(fmt::format("{}: present but disabled or read-only, left alone", name));
      continue;
    }
    const std::int32_t target = c == AutoControl::kExposureAuto ? V4L2_EXPOSURE_MANUAL : 0;
    if (c == AutoControl::kExposureAuto && !info->menu_values.empty()) {
      bool has_manual = false;
      for (const auto v : info->menu_values) has_manual = has_manual || v == target;
      if (!has_manual) {
        report.push_back(fmt::format("{}: the camera offers no manual mode, left automatic", name));
        continue;
      }
    } else if (target < info->minimum || target > info->maximum) {
      report.push_back(fmt::format("{}: {} is outside its range {}..{}, left alone", name, target, info->minimum,
                                   info->maximum));
      continue;
    }
    std::string error;
    const std::optional<std::int32_t> before = device.get(c, error);
    const std::string was = before ? value_name(c, *before) : "unreadable";
    if (before && *before == target) {
      report.push_back(fmt::format("{}: already {}", name, value_name(c, target)));
      continue;
    }
    if (!device.set(c, target, error)) {
      report.push_back(fmt::format("{}: could not set {}: {} (stays {})", name, value_name(c, target), error, was));
      continue;
    }
    const std::optional<std::int32_t> after = device.get(c, error);
    if (after && *after != target)
      report.push_back(fmt::format("{}: set {} but the camera reads back {}", name, value_name(c, target),
                                   value_name(c, *after)));
    else
      report.push_back(fmt::format("{}: {} -> {}", name, was, value_name(c, target)));
  }
  return report;
}

std::unique_ptr<ControlDevice> open_v4l2_controls(const std::string& device) {
  const int fd = ::open(device.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw IoError(fmt::format("camera '{}': cannot open it for its controls: {}", device, std::strerror(errno)));
  v4l2_capability cap{};
  if (xioctl(fd, VIDIOC_QUERYCAP, &cap) != 0) {
    const int err = errno;
    ::close(fd);
    throw IoError(fmt::format("'{}' is not a V4L2 video device: {}", device, std::strerror(err)));
  }
  return std::make_unique<V4l2ControlDevice>(fd);
}

}  // namespace mvnav::av
