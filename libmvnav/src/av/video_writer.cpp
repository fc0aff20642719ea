#include "mvnav/av/video_writer.hpp"

#include "handles.hpp"
#include "mvnav/error.hpp"
#include "mvnav/io/output_target.hpp"

extern "C" {
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
}

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <condition_variable>
#include <deque>
#include <exception>
#include <fstream>
#include <mutex>
#include <thread>
#include <vector>

namespace mvnav::av {

using namespace detail;

namespace {

void check_view(const RgbView& v, const std::string& path) {
  if (v.width_px <= 0 || v.height_px <= 0 || v.data == nullptr || v.stride_bytes < 3 * v.width_px)
    throw ConfigError(fmt::format("'{}': the RGB image is empty or its stride is below 3 x width ({}x{}, stride {})",
                                  path, v.width_px, v.height_px, v.stride_bytes));
}

bool is_mpeg_family(const std::string& name) {
  return name == "mpeg4" || name == "mpeg2video" || name == "mpeg1video" || name == "msmpeg4" || name == "h263p";
}

}  // namespace

void write_png_rgb(const std::string& path, const RgbView& image) {
  check_view(image, path);
  write_png(path, AV_PIX_FMT_RGB24, image.width_px, image.height_px, image.data, image.stride_bytes,
            static_cast<std::size_t>(image.width_px) * 3);
}

void VideoWriterOptions::validate() const {
  if (codec.empty()) throw ConfigError("video writer: codec is empty");
  if (!(frame_rate_hz > 0.0) || !std::isfinite(frame_rate_hz) || frame_rate_hz > 1000.0)
    throw ConfigError(fmt::format("video writer: frame_rate_hz {}: expected a rate in (0, 1000]", frame_rate_hz));
  if (quality < 0 || quality > 51) throw ConfigError(fmt::format("video writer: quality {}: expected 0..51", quality));
  if (gop_frames < 0) throw ConfigError(fmt::format("video writer: gop_frames {}: expected >= 0", gop_frames));
  if (threads < 1 || threads > 64) throw ConfigError(fmt::format("video writer: threads {}: expected 1..64", threads));
}

namespace {

/// One frame as planar YUV 4:2:0, tightly packed (Y: w*h, U and V: w/2*h/2).
using YuvBuffer = std::vector<std::uint8_t>;

/// RGB24 -> YUV 4:2:0, BT.601 limited range (integer coefficients of ITU-R BT.601 scaled
/// by 256), chroma from the mean of each 2 x 2 block. Precondition: even width and height.
void rgb_to_yuv420(const RgbView& v, YuvBuffer& out) {
  const int w = v.width_px, h = v.height_px;
  const std::size_t ny = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  out.resize(ny + ny / 2);
  std::uint8_t* py = out.data();
  std::uint8_t* pu = py + ny;
  std::uint8_t* pv = pu + ny / 4;
  // Luma row by row (a plain stride-3 loop the compiler vectorises), then chroma per 2 x 2.
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* p = v.data + static_cast<std::ptrdiff_t>(y) * v.stride_bytes;
    std::uint8_t* yr = py + static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    for (int x = 0; x < w; ++x)
      yr[x] = static_cast<std::uint8_t>(((66 * p[3 * x] + 129 * p[3 * x + 1] + 25 * p[3 * x + 2] + 128) >> 8) + 16);
  }
  const int cw = w / 2;
  for (int y = 0; y < h; y += 2) {
    const std::uint8_t* r0 = v.data + static_cast<std::ptrdiff_t>(y) * v.stride_bytes;
    const std::uint8_t* r1 = r0 + v.stride_bytes;
    std::uint8_t* u = pu + static_cast<std::size_t>(y / 2) * static_cast<std::size_t>(cw);
    std::uint8_t* vv = pv + static_cast<std::size_t>(y / 2) * static_cast<std::size_t>(cw);
    for (int x = 0; x < cw; ++x) {
      const int r = r0[6 * x] + r0[6 * x + 3] + r1[6 * x] + r1[6 * x + 3];  // sums of 4 (coefficients / 4)
      const int g = r0[6 * x + 1] + r0[6 * x + 4] + r1[6 * x + 1] + r1[6 * x + 4];
      const int b = r0[6 * x + 2] + r0[6 * x + 5] + r1[6 * x + 2] + r1[6 * x + 5];
      // +131072 keeps the shifted value non-negative (128 << 10 added before the shift).
      u[x] = static_cast<std::uint8_t>((-38 * r - 74 * g + 112 * b + 512 + 131072) >> 10);
      vv[x] = static_cast<std::uint8_t>((112 * r - 94 * g - 18 * b + 512 + 131072) >> 10);
    }
  }
}

}  // namespace

struct VideoWriter::Impl {
  std::string path;
  mvnav::io::OutputTarget target;
  VideoWriterOptions options;
  int width = 0;
  int height = 0;
  CodecContextPtr encoder;
  FormatOutputPtr muxer;
  AVStream* stream = nullptr;
  FramePtr frame = make_frame();
  PacketPtr packet = make_packet();
  std::int64_t frames = 0;   // frames accepted by write()
  std::int64_t encoded = 0;  // frames sent to the encoder (worker side)
  bool finished = false;
  YuvBuffer scratch;

  // Background encoding: a bounded queue of converted frames and a free list.
  std::thread worker;
  std::mutex mutex;
  std::condition_variable cv;
  std::deque<YuvBuffer> queue;
  std::vector<YuvBuffer> free_buffers;
  std::size_t in_flight = 0;
  bool stop = false;
  std::exception_ptr worker_error;
  static constexpr std::size_t kMaxInFlight = 3;

  void open() {
    options.validate();
    if (width <= 0 || height <= 0 || (width % 2) != 0 || (height % 2) != 0)
      throw ConfigError(fmt::format("'{}': video size {}x{}: expected positive, even width and height", path, width,
                                    height));
    const AVOutputFormat* of = av_guess_format(nullptr, path.c_str(), nullptr);
    if (of == nullptr)
      throw ConfigError(fmt::format("cannot tell the container of '{}' from its extension (use .mp4, .mkv or .avi)",
                                    path));
    const std::string codec_name = options.codec == "h264" ? "libx264" : options.codec;
    const AVCodec* enc = avcodec_find_encoder_by_name(codec_name.c_str());
    if (enc == nullptr) throw DecodeError(fmt::format("encoder '{}' is not available in this FFmpeg", codec_name));
    AVFormatContext* oc = nullptr;
    int rc = avformat_alloc_output_context2(&oc, of, nullptr, path.c_str());
    if (rc < 0 || oc == nullptr) throw IoError(fmt::format("cannot create '{}': {}", path, error_string(rc)));
    muxer.reset(oc);
    encoder.reset(avcodec_alloc_context3(enc));
    if (!encoder) throw std::bad_alloc();
    AVCodecContext* e = encoder.get();
    e->width = width;
    e->height = height;
    e->pix_fmt = AV_PIX_FMT_YUV420P;
    const AVRational rate = av_d2q(options.frame_rate_hz, 100000);
    e->time_base = av_inv_q(rate);
    e->framerate = rate;
    e->gop_size = options.gop_frames == 0 ? 250 : options.gop_frames;
    e->max_b_frames = 0;
    e->thread_count = options.threads;
    if (oc->oformat->flags & AVFMT_GLOBALHEADER) e->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    DictPtr opts;
    if (is_mpeg_family(codec_name)) {
      e->flags |= AV_CODEC_FLAG_QSCALE;
      e->global_quality = FF_QP2LAMBDA * (options.quality == 0 ? 5 : options.quality);
      e->strict_std_compliance = FF_COMPLIANCE_EXPERIMENTAL;  // any frame rate
      // A picture for people, not for analysis: no motion search (about a third of the
      // encoding time; the static overlay parts cost nothing either way).
      opts.set("motion_est", "zero");
    } else if (codec_name == "libx264") {
      opts.set("preset", "ultrafast");
      opts.set("crf", fmt::format("{}", options.quality == 0 ? 20 : options.quality));
    }
    rc = avcodec_open2(e, enc, opts.out());
    if (rc < 0)
      throw DecodeError(fmt::format("cannot open the {} encoder for '{}' at {}x{}: {}", codec_name, path, width, height,
                                    codec_error_string(rc)),
                        rc);
    stream = avformat_new_stream(oc, nullptr);
    if (stream == nullptr) throw std::bad_alloc();
    rc = avcodec_parameters_from_context(stream->codecpar, e);
    if (rc < 0) throw DecodeError(fmt::format("'{}': {}", path, error_string(rc)), rc);
    stream->time_base = e->time_base;
    stream->avg_frame_rate = rate;
    target = mvnav::io::OutputTarget(path);
    if (!(oc->oformat->flags & AVFMT_NOFILE)) {
      rc = avio_open(&oc->pb, target.write_path().c_str(), AVIO_FLAG_WRITE);
      if (rc < 0) throw IoError(fmt::format("cannot write '{}': {}", path, error_string(rc)));
    }
    rc = avformat_write_header(oc, nullptr);
    if (rc < 0) throw IoError(fmt::format("cannot write the header of '{}': {}", path, error_string(rc)));
    frame->format = AV_PIX_FMT_YUV420P;
    frame->width = width;
    frame->height = height;
    rc = av_frame_get_buffer(frame.get(), 0);
    if (rc < 0) throw std::bad_alloc();
    if (options.background) worker = std::thread([this] { run_worker(); });
  }

  void drain() {
    while (true) {
      const int rc = avcodec_receive_packet(encoder.get(), packet.get());
      if (rc == AVERROR(EAGAIN) || rc == AVERROR_EOF) return;
      if (rc < 0) throw DecodeError(fmt::format("encoding '{}' failed: {}", path, codec_error_string(rc)), rc);
      av_packet_rescale_ts(packet.get(), encoder->time_base, stream->time_base);
      packet->stream_index = stream->index;
      const int wrc = av_interleaved_write_frame(muxer.get(), packet.get());
      if (wrc < 0) throw IoError(fmt::format("writing '{}' failed: {}", path, error_string(wrc)));
    }
  }

  /// Encodes one converted frame (caller's thread or the worker).
  void encode(const YuvBuffer& yuv) {
    int rc = av_frame_make_writable(frame.get());
    if (rc < 0) throw std::bad_alloc();
    const std::uint8_t* src = yuv.data();
    for (int p = 0; p < 3; ++p) {
      const int pw = p == 0 ? width : width / 2, ph = p == 0 ? height : height / 2;
      for (int y = 0; y < ph; ++y, src += pw)
        std::memcpy(frame->data[p] + static_cast<std::ptrdiff_t>(y) * frame->linesize[p], src,
                    static_cast<std::size_t>(pw));
    }
    frame->pts = encoded;
    if (is_mpeg_family(options.codec)) frame->quality = encoder->global_quality;
    rc = avcodec_send_frame(encoder.get(), frame.get());
    if (rc < 0)
      throw DecodeError(fmt::format("encoding frame {} of '{}' failed: {}", encoded, path, codec_error_string(rc)), rc);
    drain();
    ++encoded;
  }

  void run_worker() noexcept {
    while (true) {
      YuvBuffer buf;
      {
        std::unique_lock lock(mutex);
        cv.wait(lock, [&] { return stop || !queue.empty(); });
        if (queue.empty()) return;  // stop requested and nothing left
        buf = std::move(queue.front());
        queue.pop_front();
      }
      bool failed = false;
      if (!worker_error) {
        try {
          encode(buf);
        } catch (...) {
          std::lock_guard lock(mutex);
          worker_error = std::current_exception();
          failed = true;
        }
      }
      {
        std::lock_guard lock(mutex);
        free_buffers.push_back(std::move(buf));
        --in_flight;
        (void)failed;
      }
      cv.notify_all();
    }
  }

  /// Waits for the worker to finish everything queued and stops it. Rethrows its error.
  void join_worker() {
    if (!worker.joinable()) return;
    {
      std::lock_guard lock(mutex);
      stop = true;
    }
    cv.notify_all();
    worker.join();
    if (worker_error) std::rethrow_exception(worker_error);
  }

  void write(const RgbView& v) {
    if (finished) throw ConfigError(fmt::format("'{}': write() after finish()", path));
    check_view(v, path);
    if (v.width_px != width || v.height_px != height)
      throw ConfigError(fmt::format("'{}': frame {} is {}x{}, the video is {}x{}", path, frames, v.width_px,
                                    v.height_px, width, height));
    if (!worker.joinable()) {
      rgb_to_yuv420(v, scratch);
      encode(scratch);
      ++frames;
      return;
    }
    YuvBuffer buf;
    {
      std::unique_lock lock(mutex);
      cv.wait(lock, [&] { return worker_error || in_flight < kMaxInFlight; });
      if (worker_error) std::rethrow_exception(worker_error);
      if (!free_buffers.empty()) {
        buf = std::move(free_buffers.back());
        free_buffers.pop_back();
      }
    }
    rgb_to_yuv420(v, buf);
    {
      std::lock_guard lock(mutex);
      queue.push_back(std::move(buf));
      ++in_flight;
    }
    cv.notify_all();
    ++frames;
  }

  void finish() {
    if (finished) return;
    finished = true;
    join_worker();
    const int rc = avcodec_send_frame(encoder.get(), nullptr);
    if (rc < 0 && rc != AVERROR_EOF)
      throw DecodeError(fmt::format("flushing '{}' failed: {}", path, codec_error_string(rc)), rc);
    drain();
    const int trc = av_write_trailer(muxer.get());
    if (trc < 0) throw IoError(fmt::format("finishing '{}' failed: {}", path, error_string(trc)));
    int crc = 0;
    if (muxer->pb != nullptr) crc = avio_closep(&muxer->pb);
    muxer.reset();
    if (crc < 0) throw IoError(fmt::format("writing '{}' failed (disk full?): {}", path, error_string(crc)));
    target.commit();
  }

  void discard() noexcept {
    if (worker.joinable()) {
      {
        std::lock_guard lock(mutex);
        stop = true;
        queue.clear();
        in_flight = 0;
      }
      cv.notify_all();
      worker.join();
    }
    muxer.reset();
    target.discard();
  }

  ~Impl() { discard(); }
};

VideoWriter::VideoWriter(const std::string& path, int width_px, int height_px, const VideoWriterOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->width = width_px;
  impl_->height = height_px;
  impl_->options = options;
  run_or_discard(*impl_, &Impl::open);
}

VideoWriter::VideoWriter(VideoWriter&&) noexcept = default;
VideoWriter& VideoWriter::operator=(VideoWriter&& other) noexcept {
  if (this != &other) {
    if (impl_ && !impl_->finished) impl_->discard();
    impl_ = std::move(other.impl_);
  }
  return *this;
}

VideoWriter::~VideoWriter() {
  if (impl_ && !impl_->finished) impl_->discard();
}

void VideoWriter::write(const RgbView& frame) {
  try {
    impl_->write(frame);
  } catch (...) {
    impl_->finished = true;  // unusable now; the partial file goes
    impl_->discard();
    throw;
  }
}

void VideoWriter::finish() { run_or_discard(*impl_, &Impl::finish); }

std::int64_t VideoWriter::frames_written() const noexcept { return impl_->frames; }
const std::string& VideoWriter::path() const noexcept { return impl_->path; }

}  // namespace mvnav::av
