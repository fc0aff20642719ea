#pragma once
// Private: RAII owners for FFmpeg handles, and error helpers. Never installed.
#include "mvnav/motion_field.hpp"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/dict.h>
#include <libavutil/frame.h>
#include <libswscale/swscale.h>
}

#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <string>
#include <utility>

namespace mvnav::av::detail {

struct FormatInputDeleter {
  void operator()(AVFormatContext* p) const noexcept { avformat_close_input(&p); }
};
struct FormatOutputDeleter {
  void operator()(AVFormatContext* p) const noexcept {
    if (p == nullptr) return;
    if (p->pb != nullptr && !(p->oformat->flags & AVFMT_NOFILE)) avio_closep(&p->pb);
    avformat_free_context(p);
  }
};
struct CodecContextDeleter {
  void operator()(AVCodecContext* p) const noexcept { avcodec_free_context(&p); }
};
struct FrameDeleter {
  void operator()(AVFrame* p) const noexcept { av_frame_free(&p); }
};
struct PacketDeleter {
  void operator()(AVPacket* p) const noexcept { av_packet_free(&p); }
};
struct SwsDeleter {
  void operator()(SwsContext* p) const noexcept { sws_freeContext(p); }
};
struct AvioDeleter {
  // The context's buffer may have been replaced by libavformat; free the current one.
  void operator()(AVIOContext* p) const noexcept {
    if (p == nullptr) return;
    av_freep(&p->buffer);
    avio_context_free(&p);
  }
};

using FormatInputPtr = std::unique_ptr<AVFormatContext, FormatInputDeleter>;
using FormatOutputPtr = std::unique_ptr<AVFormatContext, FormatOutputDeleter>;
using CodecContextPtr = std::unique_ptr<AVCodecContext, CodecContextDeleter>;
using FramePtr = std::unique_ptr<AVFrame, FrameDeleter>;
using PacketPtr = std::unique_ptr<AVPacket, PacketDeleter>;
using SwsPtr = std::unique_ptr<SwsContext, SwsDeleter>;
using AvioPtr = std::unique_ptr<AVIOContext, AvioDeleter>;

/// Owns an AVDictionary. Not a std::unique_ptr: FFmpeg takes `AVDictionary**` and may
/// replace or free the dictionary behind it, so out() lends the owned pointer's address.
class DictPtr {
 public:
  DictPtr() = default;
  DictPtr(const DictPtr&) = delete;
  DictPtr& operator=(const DictPtr&) = delete;
  DictPtr(DictPtr&& other) noexcept : p_(std::exchange(other.p_, nullptr)) {}
  DictPtr& operator=(DictPtr&& other) noexcept {
    if (this != &other) {
      av_dict_free(&p_);
      p_ = std::exchange(other.p_, nullptr);
    }
    return *this;
  }
  ~DictPtr() { av_dict_free(&p_); }

  /// For FFmpeg calls that fill, consume or replace the dictionary (av_dict_set, avcodec_open2).
  [[nodiscard]] AVDictionary** out() noexcept { return &p_; }
  [[nodiscard]] AVDictionary* get() const noexcept { return p_; }
  /// av_dict_set(); throws std::bad_alloc when FFmpeg cannot allocate the entry.
  void set(const char* key, const char* value) {
    if (av_dict_set(&p_, key, value, 0) < 0) throw std::bad_alloc();
  }
  void set(const char* key, const std::string& value) { set(key, value.c_str()); }

 private:
  AVDictionary* p_ = nullptr;
};

/// av_strerror as a string. For opening and writing files, where errno codes are real.
std::string error_string(int averror);
/// The same for decoder, encoder and demuxer calls: a bare -1, which old FFmpeg codec code
/// returns for damaged data and av_strerror reads as EPERM, reads as AVERROR_INVALIDDATA.
std::string codec_error_string(int averror);
/// FramePtr/PacketPtr allocation that throws std::bad_alloc on failure.
FramePtr make_frame();
PacketPtr make_packet();
/// Loads libavdevice and registers its input devices (cameras), once per process (thread-safe);
/// before a named demuxer is looked up. Empty when they are there, else why not.
std::string register_devices() noexcept;

/// Encodes one packed picture (`format` GRAY8 or RGB24: `row_bytes` a row, rows `stride_bytes`
/// apart from `data`) with libavcodec's PNG encoder into the file `path`: write_png_gray and
/// write_png_rgb differ only in the pixel format.
void write_png(const std::string& path, AVPixelFormat format, int width_px, int height_px, const std::uint8_t* data,
               std::ptrdiff_t stride_bytes, std::size_t row_bytes);

/// Calls (impl.*step)(); when it throws, impl.discard() first drops the partial output, so a
/// writer that fails to open or to finish leaves no half-written file behind.
template <typename Impl>
void run_or_discard(Impl& impl, void (Impl::*step)()) {
  try {
    (impl.*step)();
  } catch (...) {
    impl.discard();
    throw;
  }
}

/// libmvnav's picture type of an FFmpeg one: SI counts as I, SP and S (GMC) as P, BI as B.
PictureType picture_type(AVPictureType t) noexcept;
/// The frame's exported motion vectors into `out` (replacing its vectors; none without side data).
void copy_motion_vectors(const AVFrame* f, MotionField& out);

}  // namespace mvnav::av::detail
