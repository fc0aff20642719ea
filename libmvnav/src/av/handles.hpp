#pragma once
// Private: RAII owners for FFmpeg handles, and error helpers. Never installed.
extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/dict.h>
#include <libavutil/frame.h>
#include <libswscale/swscale.h>
}

#include <memory>
#include <string>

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
struct DictDeleter {
  void operator()(AVDictionary* p) const noexcept { av_dict_free(&p); }
};

using FormatInputPtr = std::unique_ptr<AVFormatContext, FormatInputDeleter>;
using FormatOutputPtr = std::unique_ptr<AVFormatContext, FormatOutputDeleter>;
using CodecContextPtr = std::unique_ptr<AVCodecContext, CodecContextDeleter>;
using FramePtr = std::unique_ptr<AVFrame, FrameDeleter>;
using PacketPtr = std::unique_ptr<AVPacket, PacketDeleter>;
using SwsPtr = std::unique_ptr<SwsContext, SwsDeleter>;

/// av_strerror as a string. For opening and writing files, where errno codes are real.
std::string error_string(int averror);
/// The same for decoder, encoder and demuxer calls: a bare -1, which old FFmpeg codec code
/// returns for damaged data and av_strerror reads as EPERM, reads as AVERROR_INVALIDDATA.
std::string codec_error_string(int averror);
/// FramePtr/PacketPtr allocation that throws std::bad_alloc on failure.
FramePtr make_frame();
PacketPtr make_packet();
/// Registers libavdevice's input devices once per process (idempotent, thread-safe).
void init_ffmpeg() noexcept;

}  // namespace mvnav::av::detail
