#include "handles.hpp"

#include "mvnav/av/ffmpeg_log.hpp"

extern "C" {
#include <libavdevice/avdevice.h>
#include <libavutil/log.h>
}

#include <mutex>
#include <new>

namespace mvnav::av::detail {

std::string error_string(int averror) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {0};
  av_strerror(averror, buf, sizeof buf);
  return buf;
}

std::string codec_error_string(int averror) {
  return error_string(averror == AVERROR(EPERM) ? AVERROR_INVALIDDATA : averror);
}

FramePtr make_frame() {
  FramePtr f(av_frame_alloc());
  if (!f) throw std::bad_alloc();
  return f;
}

PacketPtr make_packet() {
  PacketPtr p(av_packet_alloc());
  if (!p) throw std::bad_alloc();
  return p;
}

void init_ffmpeg() noexcept {
  static std::once_flag once;
  std::call_once(once, [] { avdevice_register_all(); });
}

}  // namespace mvnav::av::detail

namespace mvnav::av {

void set_ffmpeg_log_quiet(bool quiet) noexcept { av_log_set_level(quiet ? AV_LOG_FATAL : AV_LOG_INFO); }


}  // namespace mvnav::av
