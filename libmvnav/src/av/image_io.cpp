#include "mvnav/av/image_io.hpp"

#include "handles.hpp"
#include "mvnav/error.hpp"

extern "C" {
#include <libavutil/imgutils.h>
}

#include <fmt/format.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

namespace mvnav::av {

using namespace detail;

namespace {

std::vector<std::uint8_t> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(fmt::format("cannot open image '{}': no such file or not readable", path));
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw IoError(fmt::format("cannot read image '{}'", path));
  return bytes;
}

GrayImage to_gray(const AVFrame* f, const std::string& path) {
  SwsPtr sws(sws_getContext(f->width, f->height, static_cast<AVPixelFormat>(f->format), f->width, f->height,
                            AV_PIX_FMT_GRAY8, SWS_POINT, nullptr, nullptr, nullptr));
  if (!sws) throw FormatError(fmt::format("image '{}': cannot convert its pixel format to grey", path));
  GrayImage img(f->width, f->height);
  std::uint8_t* dst[4] = {img.pixels.data(), nullptr, nullptr, nullptr};
  int dst_stride[4] = {f->width, 0, 0, 0};
  sws_scale(sws.get(), f->data, f->linesize, 0, f->height, dst, dst_stride);
  return img;
}

}  // namespace

GrayImage read_image_gray(const std::string& path) {
  std::vector<std::uint8_t> bytes = read_file(path);
  static constexpr std::uint8_t kPngSig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kPngSig, 8) != 0)
    throw FormatError(fmt::format("image '{}' is not a PNG file (expected the PNG signature)", path));
  const AVCodec* codec = avcodec_find_decoder(AV_CODEC_ID_PNG);
  if (codec == nullptr) throw DecodeError("this FFmpeg has no PNG decoder");
  CodecContextPtr ctx(avcodec_alloc_context3(codec));
  if (!ctx) throw std::bad_alloc();
  ctx->thread_count = 1;
  int rc = avcodec_open2(ctx.get(), codec, nullptr);
  if (rc < 0) throw DecodeError(fmt::format("cannot open the PNG decoder: {}", codec_error_string(rc)), rc);
  PacketPtr pkt = make_packet();
  rc = av_new_packet(pkt.get(), static_cast<int>(bytes.size()));
  if (rc < 0) throw std::bad_alloc();
  std::memcpy(pkt->data, bytes.data(), bytes.size());
  FramePtr frame = make_frame();
  rc = avcodec_send_packet(ctx.get(), pkt.get());
  if (rc >= 0) rc = avcodec_receive_frame(ctx.get(), frame.get());
  if (rc < 0) throw FormatError(fmt::format("image '{}' is not a decodable PNG: {}", path, codec_error_string(rc)));
  if (frame->width <= 0 || frame->height <= 0) throw FormatError(fmt::format("image '{}' is empty", path));
  return to_gray(frame.get(), path);
}

void write_png_gray(const std::string& path, const GrayImage& image) {
  write_png(path, AV_PIX_FMT_GRAY8, image.width_px, image.height_px, image.pixels.data(), image.width_px,
            static_cast<std::size_t>(image.width_px));
}

}  // namespace mvnav::av
