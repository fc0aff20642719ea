#include "test_media.hpp"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/opt.h>
}

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <random>
#include <stdexcept>
#include <vector>

namespace mvnav::testing {

namespace {
void check(int rc, const char* what) {
  if (rc < 0) {
    char buf[256];
    av_strerror(rc, buf, sizeof buf);
    throw std::runtime_error(std::string(what) + ": " + buf);
  }
}
}  // namespace

void write_test_video(const std::string& path, const std::string& encoder, int w, int h, int frames) {
  // A noise pattern moving 2 px per frame.
  std::mt19937 rng(7);
  std::vector<std::uint8_t> noise(static_cast<std::size_t>(w + 64) * static_cast<std::size_t>(h));
  for (auto& p : noise) p = static_cast<std::uint8_t>(rng() & 0xff);
  std::vector<GrayImage> pictures;
  for (int i = 0; i < frames; ++i) {
    GrayImage g(w, h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) g.at(x, y) = noise[static_cast<std::size_t>(y * (w + 64) + x + (2 * i) % 64)];
    pictures.push_back(std::move(g));
  }
  std::vector<std::pair<std::string, std::string>> opts{{"g", "10"}};
  if (encoder == "libx265") opts.emplace_back("x265-params", "log-level=none");
  write_gray_video(path, encoder, pictures, 10, opts);
}

void write_gray_video(const std::string& path, const std::string& encoder, const std::vector<GrayImage>& frames,
                      int fps, const std::vector<std::pair<std::string, std::string>>& options) {
  if (frames.empty()) throw std::runtime_error("write_gray_video: no frames");
  const int w = frames.front().width_px, h = frames.front().height_px;
  const AVCodec* codec = avcodec_find_encoder_by_name(encoder.c_str());
  if (codec == nullptr) throw std::runtime_error("no encoder " + encoder);
  AVFormatContext* oc = nullptr;
  check(avformat_alloc_output_context2(&oc, nullptr, nullptr, path.c_str()), "output");
  AVCodecContext* c = avcodec_alloc_context3(codec);
  c->width = w;
  c->height = h;
  c->time_base = {1, fps};
  c->framerate = {fps, 1};
  c->pix_fmt = codec->id == AV_CODEC_ID_MJPEG ? AV_PIX_FMT_YUVJ420P : AV_PIX_FMT_YUV420P;
  if (oc->oformat->flags & AVFMT_GLOBALHEADER) c->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  AVDictionary* opts = nullptr;
  for (const auto& [k, v] : options) av_dict_set(&opts, k.c_str(), v.c_str(), 0);
  const int orc = avcodec_open2(c, codec, &opts);
  av_dict_free(&opts);
  check(orc, "open encoder");
  AVStream* st = avformat_new_stream(oc, nullptr);
  check(avcodec_parameters_from_context(st->codecpar, c), "params");
  st->time_base = c->time_base;
  check(avio_open(&oc->pb, path.c_str(), AVIO_FLAG_WRITE), "avio_open");
  check(avformat_write_header(oc, nullptr), "header");
  AVFrame* f = av_frame_alloc();
  f->format = c->pix_fmt;
  f->width = w;
  f->height = h;
  check(av_frame_get_buffer(f, 0), "frame buffer");
  AVPacket* pkt = av_packet_alloc();
  auto drain = [&] {
    while (avcodec_receive_packet(c, pkt) == 0) {
      if (pkt->duration == 0) pkt->duration = 1;  // one frame: mp4 would drop a last packet without one
      av_packet_rescale_ts(pkt, c->time_base, st->time_base);
      pkt->stream_index = st->index;
      check(av_interleaved_write_frame(oc, pkt), "write");
    }
  };
  for (std::size_t i = 0; i < frames.size(); ++i) {
    check(av_frame_make_writable(f), "writable");
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) f->data[0][y * f->linesize[0] + x] = frames[i].at(x, y);
    for (int p = 1; p < 3; ++p)
      for (int y = 0; y < h / 2; ++y)
        for (int x = 0; x < w / 2; ++x) f->data[p][y * f->linesize[p] + x] = 128;
    f->pts = static_cast<std::int64_t>(i);
    check(avcodec_send_frame(c, f), "send frame");
    drain();
  }
  avcodec_send_frame(c, nullptr);
  drain();
  check(av_write_trailer(oc), "trailer");
  av_packet_free(&pkt);
  av_frame_free(&f);
  avcodec_free_context(&c);
  avio_closep(&oc->pb);
  avformat_free_context(oc);
}

void write_truncated_copy(const std::string& from, const std::string& to, double fraction) {
  std::ifstream in(from, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.empty()) throw std::runtime_error("cannot read " + from);
  std::ofstream out(to, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(static_cast<double>(bytes.size()) * fraction));
}

void write_damaged_avi_copy(const std::string& from, const std::string& to, int frame) {
  std::ifstream in(from, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string movi = "movi";
  auto p = std::search(bytes.begin(), bytes.end(), movi.begin(), movi.end());
  if (p == bytes.end()) throw std::runtime_error(from + ": no AVI 'movi' list");
  // Walk the chunks of the movi list (id, little-endian size, payload padded to even).
  std::size_t at = static_cast<std::size_t>(p - bytes.begin()) + 4;
  int seen = 0;
  while (at + 8 <= bytes.size()) {
    const std::string id(bytes.data() + at, 4);
    std::uint32_t size = 0;
    for (int i = 3; i >= 0; --i) size = size << 8 | static_cast<std::uint8_t>(bytes[at + 4 + static_cast<std::size_t>(i)]);
    if (id == "00dc" && seen++ == frame) {
      if (size < 4 || at + 12 > bytes.size()) break;
      for (std::size_t i = 0; i < 4; ++i) bytes[at + 8 + i] = static_cast<char>(0xff);
      std::ofstream(to, std::ios::binary | std::ios::trunc).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
      return;
    }
    at += 8 + size + (size & 1u);
  }
  throw std::runtime_error(from + ": no video frame " + std::to_string(frame));
}

}  // namespace mvnav::testing
