#include "handles.hpp"

#include "mvnav/av/ffmpeg_log.hpp"

extern "C" {
#include <libavdevice/avdevice.h>
#include <libavutil/log.h>
#include <libavutil/motion_vector.h>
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

PictureType picture_type(AVPictureType t) noexcept {
  switch (t) {
    case AV_PICTURE_TYPE_I:
    case AV_PICTURE_TYPE_SI: return PictureType::kI;
    case AV_PICTURE_TYPE_P:
    case AV_PICTURE_TYPE_SP:
    case AV_PICTURE_TYPE_S: return PictureType::kP;
    case AV_PICTURE_TYPE_B:
    case AV_PICTURE_TYPE_BI: return PictureType::kB;
    default: return PictureType::kUnknown;
  }
}

void copy_motion_vectors(const AVFrame* f, MotionField& out) {
  auto& vs = out.mutable_vectors();
  const AVFrameSideData* sd = av_frame_get_side_data(f, AV_FRAME_DATA_MOTION_VECTORS);
  if (sd == nullptr) {
    vs.clear();
    return;
  }
  const auto* mvs = reinterpret_cast<const AVMotionVector*>(sd->data);
  const std::size_t n = sd->size / sizeof(AVMotionVector);
  vs.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const AVMotionVector& m = mvs[i];
    vs[i] = BlockVector{m.source, m.w, m.h, m.src_x, m.src_y, m.dst_x, m.dst_y, m.motion_x, m.motion_y, m.motion_scale};
  }
}

void init_ffmpeg() noexcept {
  static std::once_flag once;
  std::call_once(once, [] { avdevice_register_all(); });
}

}  // namespace mvnav::av::detail

namespace mvnav::av {

void set_ffmpeg_log_quiet(bool quiet) noexcept { av_log_set_level(quiet ? AV_LOG_FATAL : AV_LOG_INFO); }


}  // namespace mvnav::av
