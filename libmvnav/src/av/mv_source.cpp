#include "mvnav/av/mv_source.hpp"

#include "handles.hpp"
#include "mvnav/error.hpp"

extern "C" {
#include <libavutil/motion_vector.h>
#include <libavutil/pixdesc.h>
}

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>

namespace mvnav::av {

using namespace detail;

bool codec_exports_motion_vectors(std::string_view codec_name) noexcept {
  // Decoders that call FFmpeg's motion-vector export (h264 and the mpegvideo family).
  static constexpr std::array<std::string_view, 13> kExporting = {
      "h264", "mpeg1video", "mpeg2video", "mpeg4", "h263", "h263p", "h263i",
      "flv1", "msmpeg4v1", "msmpeg4v2", "msmpeg4v3", "wmv1", "wmv2"};
  for (const auto name : kExporting)
    if (name == codec_name) return true;
  return false;
}

namespace {

// The bytes behind MvSource::open_memory(), read and seeked by libavformat.
struct MemoryInput {
  std::span<const std::uint8_t> data;
  std::size_t pos = 0;
};

int read_memory(void* opaque, std::uint8_t* buf, int buf_size) {
  auto* in = static_cast<MemoryInput*>(opaque);
  const std::size_t n = std::min(in->data.size() - in->pos, static_cast<std::size_t>(std::max(buf_size, 0)));
  if (n == 0) return AVERROR_EOF;
  std::memcpy(buf, in->data.data() + in->pos, n);
  in->pos += n;
  return static_cast<int>(n);
}

std::int64_t seek_memory(void* opaque, std::int64_t offset, int whence) {
  auto* in = static_cast<MemoryInput*>(opaque);
  const auto size = static_cast<std::int64_t>(in->data.size());
  if (whence & AVSEEK_SIZE) return size;
  std::int64_t base = 0;
  switch (whence & ~AVSEEK_FORCE) {
    case SEEK_SET: base = 0; break;
    case SEEK_CUR: base = static_cast<std::int64_t>(in->pos); break;
    case SEEK_END: base = size; break;
    default: return AVERROR(EINVAL);
  }
  // Compared without forming base + offset, which a demuxer's wild offset could overflow.
  if (offset < -base || offset > size - base) return AVERROR(EINVAL);
  in->pos = static_cast<std::size_t>(base + offset);
  return base + offset;
}

int refuse_nested_open(AVFormatContext*, AVIOContext**, const char*, int, AVDictionary**) { return AVERROR(EPERM); }

void check_source_options(const SourceOptions& options) {
  if (options.threads < 1 || options.threads > 64)
    throw ConfigError(fmt::format("decoder threads must be 1..64, got {}", options.threads));
  if (options.decode_ahead_frames < 0 || options.decode_ahead_frames > 64)
    throw ConfigError(fmt::format("decode-ahead frames must be 0..64, got {}", options.decode_ahead_frames));
  if (!(options.fallback_frame_rate_hz > 0.0))
    throw ConfigError("fallback frame rate must be positive");
}

}  // namespace

struct MvSource::Impl {
  std::string url;
  MemoryInput memory;  // open_memory() only; outlives `avio`, which outlives `format`
  AvioPtr avio;
  FormatInputPtr format;
  CodecContextPtr decoder;
  FramePtr frame = make_frame();
  PacketPtr packet = make_packet();
  int stream_index = -1;
  AVRational time_base{0, 1};
  double frame_rate_hz = 25.0;
  int width_px = 0, height_px = 0;  // as opened
  std::int64_t start_pts = AV_NOPTS_VALUE;
  bool start_known = false;
  std::int64_t frames_done = 0;
  std::optional<std::int64_t> frames_total;
  std::atomic<std::int64_t> corrupt_packets = 0;  // read by progress() while a thread decodes
  std::int64_t packets_read = 0;
  bool flushing = false;
  bool finished = false;

  /// Frames decoded by a second thread (SourceOptions::decode_ahead_frames).
  struct Ahead {
    struct Slot {
      MotionField field;
      GrayImage luma;
    };
    std::mutex m;
    std::condition_variable can_put, can_take;
    std::deque<Slot> ready;
    std::vector<Slot> spare;  // buffers handed back, reused
    std::size_t capacity = 1;
    bool done = false, stop = false;
    std::exception_ptr error;
    std::atomic<std::int64_t> delivered = 0;
    std::thread worker;
  };
  std::unique_ptr<Ahead> ahead;

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl() { stop_ahead(); }

  /// Opens `url` (or the bytes behind `avio`, when set) and its decoder.
  void open(const SourceOptions& options);
  /// Decodes the next frame in this thread (what next() does without decode-ahead).
  bool decode(MotionField& out, GrayImage* luma);
  void start_ahead(int frames);
  void run_ahead();
  bool take_ahead(MotionField& out, GrayImage* luma);
  void stop_ahead() noexcept {
    if (!ahead || !ahead->worker.joinable()) return;
    {
      const std::lock_guard lock(ahead->m);
      ahead->stop = true;
    }
    ahead->can_put.notify_all();
    ahead->worker.join();
  }

  void fill(MotionField& out, GrayImage* luma) {
    const AVFrame* f = frame.get();
    double t = static_cast<double>(frames_done) / frame_rate_hz;
    const std::int64_t ts = f->best_effort_timestamp;
    if (ts != AV_NOPTS_VALUE && time_base.num > 0) {
      if (!start_known) {
        start_pts = ts;
        start_known = true;
      }
      t = static_cast<double>(ts - start_pts) * av_q2d(time_base);
    }
    out.reset(frames_done, t, picture_type(f->pict_type), f->width, f->height);
    copy_motion_vectors(f, out);
    if (luma != nullptr) {
      luma->width_px = f->width;
      luma->height_px = f->height;
      luma->pixels.resize(static_cast<std::size_t>(f->width) * static_cast<std::size_t>(f->height));
      for (int y = 0; y < f->height; ++y)
        std::memcpy(luma->pixels.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(f->width),
                    f->data[0] + static_cast<std::ptrdiff_t>(y) * f->linesize[0], static_cast<std::size_t>(f->width));
    }
    ++frames_done;
  }
};

MvSource::MvSource(std::unique_ptr<Impl> impl) noexcept : impl_(std::move(impl)) {}
MvSource::MvSource(MvSource&&) noexcept = default;
MvSource& MvSource::operator=(MvSource&&) noexcept = default;
MvSource::~MvSource() = default;

void MvSource::Impl::open(const SourceOptions& options) {
  const AVInputFormat* input_format = nullptr;
  if (!options.input_format.empty()) {
    const std::string devices = register_devices();
    input_format = av_find_input_format(options.input_format.c_str());
    if (input_format == nullptr && !devices.empty())
      throw ConfigError(fmt::format("cannot open '{}': {}", url, devices));
    if (input_format == nullptr)
      throw ConfigError(fmt::format("unknown input format '{}' for '{}'", options.input_format, url));
  }
  DictPtr demux_opts;
  for (const auto& [k, v] : options.demuxer_options) demux_opts.set(k.c_str(), v);
  AVFormatContext* fmt_ctx = nullptr;
  if (avio) {
    fmt_ctx = avformat_alloc_context();
    if (fmt_ctx == nullptr) throw std::bad_alloc();
    fmt_ctx->pb = avio.get();
    // The bytes given are the whole input: a playlist or reference inside them must not
    // make the demuxer open other files or URLs.
    fmt_ctx->io_open = refuse_nested_open;
  }
  int rc = avformat_open_input(&fmt_ctx, url.c_str(), input_format, demux_opts.out());
  if (rc < 0) {
    if (rc == AVERROR_INVALIDDATA)
      throw FormatError(fmt::format("'{}' is not a video FFmpeg can read ({})", url, error_string(rc)));
    throw IoError(fmt::format("cannot open '{}': {}", url, error_string(rc)));
  }
  format.reset(fmt_ctx);
  rc = avformat_find_stream_info(fmt_ctx, nullptr);
  if (rc < 0)
    throw DecodeError(fmt::format("'{}': cannot read stream information: {}", url, codec_error_string(rc)), rc);

  for (unsigned i = 0; i < fmt_ctx->nb_streams; ++i) {
    const AVStream* s = fmt_ctx->streams[i];
    if (s->codecpar->codec_type == AVMEDIA_TYPE_VIDEO && !(s->disposition & AV_DISPOSITION_ATTACHED_PIC)) {
      stream_index = static_cast<int>(i);
      break;
    }
  }
  if (stream_index < 0) throw FormatError(fmt::format("'{}' has no video stream", url));
  AVStream* stream = fmt_ctx->streams[stream_index];
  for (unsigned i = 0; i < fmt_ctx->nb_streams; ++i)
    if (static_cast<int>(i) != stream_index) fmt_ctx->streams[i]->discard = AVDISCARD_ALL;

  const AVCodecID codec_id = stream->codecpar->codec_id;
  const char* codec_name = avcodec_get_name(codec_id);
  if (!codec_exports_motion_vectors(codec_name))
    throw DecodeError(fmt::format("'{}': its video codec '{}' cannot export motion vectors; FFmpeg exports them "
                                  "only from h264, mpeg1video, mpeg2video, mpeg4 and h263 streams (re-encode, "
                                  "e.g. with libx264)",
                                  url, codec_name));
  const AVCodec* codec = avcodec_find_decoder(codec_id);
  if (codec == nullptr) throw DecodeError(fmt::format("'{}': no decoder for codec '{}'", url, codec_name));
  decoder.reset(avcodec_alloc_context3(codec));
  if (!decoder) throw std::bad_alloc();
  AVCodecContext* dec = decoder.get();
  rc = avcodec_parameters_to_context(dec, stream->codecpar);
  if (rc < 0) throw DecodeError(fmt::format("'{}': bad codec parameters: {}", url, error_string(rc)), rc);
  dec->pkt_timebase = stream->time_base;
  dec->thread_count = options.threads;
  dec->thread_type = FF_THREAD_SLICE;  // frame threads would delay every frame
  DictPtr dec_opts;
  dec_opts.set("flags2", "+export_mvs");
  rc = avcodec_open2(dec, codec, dec_opts.out());
  if (rc < 0)
    throw DecodeError(fmt::format("'{}': cannot open the {} decoder: {}", url, codec_name, codec_error_string(rc)), rc);

  time_base = stream->time_base;
  if (stream->start_time != AV_NOPTS_VALUE) {
    start_pts = stream->start_time;
    start_known = true;
  }
  AVRational rate = stream->avg_frame_rate;
  if (rate.num <= 0 || rate.den <= 0) rate = stream->r_frame_rate;
  frame_rate_hz = (rate.num > 0 && rate.den > 0) ? av_q2d(rate) : options.fallback_frame_rate_hz;
  if (stream->nb_frames > 0) frames_total = stream->nb_frames;
  // Read here, not from the decoder later: a decode-ahead thread may be writing to it then.
  width_px = decoder->width;
  height_px = decoder->height;
}

MvSource MvSource::open(const std::string& url, const SourceOptions& options) {
  check_source_options(options);
  auto impl = std::make_unique<Impl>();
  impl->url = url;
  impl->open(options);
  if (options.decode_ahead_frames > 0) impl->start_ahead(options.decode_ahead_frames);
  return MvSource(std::move(impl));
}

MvSource MvSource::open_memory(std::span<const std::uint8_t> data, const SourceOptions& options, std::string name) {
  check_source_options(options);
  auto impl = std::make_unique<Impl>();
  impl->url = std::move(name);
  impl->memory.data = data;
  constexpr int kBufferBytes = 4096;
  auto* buffer = static_cast<unsigned char*>(av_malloc(kBufferBytes));
  if (buffer == nullptr) throw std::bad_alloc();
  impl->avio.reset(avio_alloc_context(buffer, kBufferBytes, 0, &impl->memory, read_memory, nullptr, seek_memory));
  if (!impl->avio) {
    av_free(buffer);
    throw std::bad_alloc();
  }
  impl->open(options);
  if (options.decode_ahead_frames > 0) impl->start_ahead(options.decode_ahead_frames);
  return MvSource(std::move(impl));
}

void MvSource::Impl::start_ahead(int frames) {
  ahead = std::make_unique<Ahead>();
  ahead->capacity = static_cast<std::size_t>(frames);
  ahead->worker = std::thread([this] { run_ahead(); });
}

void MvSource::Impl::run_ahead() {
  Ahead& a = *ahead;
  while (true) {
    Ahead::Slot slot;
    {
      std::unique_lock lock(a.m);
      a.can_put.wait(lock, [&] { return a.stop || a.ready.size() < a.capacity; });
      if (a.stop) return;
      if (!a.spare.empty()) slot = std::move(a.spare.back()), a.spare.pop_back();
    }
    bool got = false;
    std::exception_ptr error;
    try {
      got = decode(slot.field, &slot.luma);
    } catch (...) {
      error = std::current_exception();
    }
    {
      const std::lock_guard lock(a.m);
      if (got) {
        a.ready.push_back(std::move(slot));
      } else {
        a.done = true;
        a.error = error;
      }
    }
    a.can_take.notify_one();
    if (!got) return;
  }
}

bool MvSource::Impl::take_ahead(MotionField& out, GrayImage* luma) {
  Ahead& a = *ahead;
  Ahead::Slot slot;
  {
    std::unique_lock lock(a.m);
    a.can_take.wait(lock, [&] { return !a.ready.empty() || a.done; });
    if (a.ready.empty()) {
      // The decoder's error surfaces after the frames before it, as without the thread.
      if (std::exception_ptr e = std::exchange(a.error, nullptr)) std::rethrow_exception(e);
      return false;
    }
    slot = std::move(a.ready.front());
    a.ready.pop_front();
  }
  std::swap(out, slot.field);
  if (luma != nullptr) std::swap(*luma, slot.luma);
  ++a.delivered;
  {
    const std::lock_guard lock(a.m);
    a.spare.push_back(std::move(slot));
  }
  a.can_put.notify_one();
  return true;
}

bool MvSource::next(MotionField& out, GrayImage* luma) {
  if (impl_->ahead) return impl_->take_ahead(out, luma);
  return impl_->decode(out, luma);
}

bool MvSource::Impl::decode(MotionField& out, GrayImage* luma) {
  Impl& s = *this;
  if (s.finished) return false;
  AVCodecContext* dec = s.decoder.get();
  while (true) {
    int rc = avcodec_receive_frame(dec, s.frame.get());
    if (rc == 0) {
      s.fill(out, luma);
      av_frame_unref(s.frame.get());
      return true;
    }
    if (rc == AVERROR_EOF) {
      s.finished = true;
      // Compare packets, not frames: a decoder may legitimately output fewer frames
      // than the container's count (e.g. MPEG-4 not-coded VOPs).
      if (s.frames_total && s.packets_read < *s.frames_total)
        throw DecodeError(fmt::format("'{}' ended after {} of its {} frames: the file is truncated or damaged",
                                      s.url, s.packets_read, *s.frames_total));
      return false;
    }
    if (rc != AVERROR(EAGAIN))
      throw DecodeError(fmt::format("'{}': cannot decode frame {}: {}", s.url, s.frames_done,
                                    codec_error_string(rc)),
                        rc);
    if (s.flushing)  // EAGAIN while draining cannot happen; guard against a hang
      throw DecodeError(fmt::format("'{}': decoder stalled while flushing", s.url));
    rc = av_read_frame(s.format.get(), s.packet.get());
    if (rc == AVERROR_EOF) {
      s.flushing = true;
      avcodec_send_packet(dec, nullptr);
      continue;
    }
    if (rc < 0)
      throw DecodeError(fmt::format("'{}': cannot read frame {}: {}", s.url, s.frames_done,
                                    codec_error_string(rc)),
                        rc);
    if (s.packet->stream_index != s.stream_index) {
      av_packet_unref(s.packet.get());
      continue;
    }
    ++s.packets_read;
    if (s.packet->flags & AV_PKT_FLAG_CORRUPT) ++s.corrupt_packets;
    rc = avcodec_send_packet(dec, s.packet.get());
    av_packet_unref(s.packet.get());
    if (rc == AVERROR_INVALIDDATA) {
      ++s.corrupt_packets;  // the decoder skips it; concealment carries on
      continue;
    }
    if (rc < 0 && rc != AVERROR(EAGAIN))
      throw DecodeError(fmt::format("'{}': cannot decode frame {}: {}", s.url, s.frames_done,
                                    codec_error_string(rc)),
                        rc);
  }
}

std::optional<MotionField> MvSource::next() {
  MotionField f;
  if (!next(f)) return std::nullopt;
  return f;
}

const std::string& MvSource::url() const noexcept { return impl_->url; }
std::string MvSource::codec_name() const { return avcodec_get_name(impl_->decoder->codec_id); }
int MvSource::width_px() const noexcept { return impl_->width_px; }
int MvSource::height_px() const noexcept { return impl_->height_px; }
double MvSource::frame_rate_hz() const noexcept { return impl_->frame_rate_hz; }
Progress MvSource::progress() const noexcept {
  return {impl_->ahead ? impl_->ahead->delivered.load() : impl_->frames_done, impl_->frames_total};
}
std::int64_t MvSource::corrupt_packets() const noexcept { return impl_->corrupt_packets; }

}  // namespace mvnav::av
