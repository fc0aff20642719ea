#include "handles.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/error.hpp"
#include "mvnav/io/output_target.hpp"

extern "C" {
#include <libavdevice/version_major.h>  // LIBAVDEVICE_VERSION_MAJOR: the library's soname
#include <libavutil/log.h>
#include <libavutil/motion_vector.h>
}

#include <fmt/format.h>

#include <dlfcn.h>

#include <cstring>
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

// libavdevice is loaded only when a named demuxer (a camera) is opened: linked, it and what
// it pulls in (libavfilter, SDL, X11, PulseAudio) slow every tool's start-up
// (docs/decisions.md, 2026-12-22 (night)).
std::string register_devices() noexcept {
  static std::once_flag once;
  static std::string error;
  std::call_once(once, [] {
    const std::string soname = fmt::format("libavdevice.so.{}", LIBAVDEVICE_VERSION_MAJOR);
    void* lib = dlopen(soname.c_str(), RTLD_NOW | RTLD_LOCAL);  // kept open: the devices live in it
    void* reg = lib == nullptr ? nullptr : dlsym(lib, "avdevice_register_all");
    if (reg == nullptr) {
      const char* why = dlerror();
      error = fmt::format("FFmpeg's device library {} could not be loaded ({}); cameras need it (Debian: apt-get "
                          "install libavdevice{})",
                          soname, why != nullptr ? why : "no avdevice_register_all", LIBAVDEVICE_VERSION_MAJOR);
      return;
    }
    reinterpret_cast<void (*)()>(reg)();
  });
  return error;
}

void write_png(const std::string& path, AVPixelFormat format, int width_px, int height_px, const std::uint8_t* data,
               std::ptrdiff_t stride_bytes, std::size_t row_bytes) {
  const AVCodec* codec = avcodec_find_encoder(AV_CODEC_ID_PNG);
  if (codec == nullptr) throw DecodeError("this FFmpeg has no PNG encoder");
  CodecContextPtr ctx(avcodec_alloc_context3(codec));
  if (!ctx) throw std::bad_alloc();
  ctx->width = width_px;
  ctx->height = height_px;
  ctx->pix_fmt = format;
  ctx->time_base = {1, 1};
  int rc = avcodec_open2(ctx.get(), codec, nullptr);
  if (rc < 0)
    throw DecodeError(fmt::format("cannot open the PNG encoder for '{}': {}", path, codec_error_string(rc)), rc);
  FramePtr frame = make_frame();
  frame->width = width_px;
  frame->height = height_px;
  frame->format = format;
  rc = av_frame_get_buffer(frame.get(), 0);
  if (rc < 0) throw std::bad_alloc();
  for (int y = 0; y < height_px; ++y)
    std::memcpy(frame->data[0] + static_cast<std::ptrdiff_t>(y) * frame->linesize[0],
                data + static_cast<std::ptrdiff_t>(y) * stride_bytes, row_bytes);
  PacketPtr pkt = make_packet();
  rc = avcodec_send_frame(ctx.get(), frame.get());
  if (rc >= 0) rc = avcodec_receive_packet(ctx.get(), pkt.get());
  if (rc < 0) throw DecodeError(fmt::format("PNG encoding of '{}' failed: {}", path, codec_error_string(rc)), rc);
  mvnav::io::write_whole_file(path, pkt->data, static_cast<std::size_t>(pkt->size));
}

}  // namespace mvnav::av::detail

namespace mvnav::av {

void set_ffmpeg_log_quiet(bool quiet) noexcept { av_log_set_level(quiet ? AV_LOG_FATAL : AV_LOG_INFO); }


}  // namespace mvnav::av
