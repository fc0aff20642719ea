#include "mvnav/av/live_source.hpp"

#include "handles.hpp"
#include "polled_input.hpp"
#include "mvnav/av/mv_source.hpp"
#include "mvnav/av/v4l2_controls.hpp"
#include "mvnav/reference_interval.hpp"

extern "C" {
#include <libavutil/motion_vector.h>
#include <libavutil/pixdesc.h>
}

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <exception>
#include <filesystem>
#include <optional>
#include <thread>

namespace mvnav::av {

using namespace detail;

void LiveOptions::validate() const {
  if (width_px < 0 || height_px < 0 || width_px > 8192 || height_px > 8192 || (width_px == 0) != (height_px == 0))
    throw ConfigError(fmt::format("capture size must be both 0 (camera default) or both 1..8192 px, got {}x{}",
                                  width_px, height_px));
  if (!(frame_rate_hz >= 0.0 && frame_rate_hz <= 1000.0))
    throw ConfigError(fmt::format("capture frame rate must be 0 (camera default) or up to 1000 Hz, got {}",
                                  frame_rate_hz));
  if (!pixel_format.empty() && av_get_pix_fmt(pixel_format.c_str()) == AV_PIX_FMT_NONE &&
      avcodec_find_decoder_by_name(pixel_format.c_str()) == nullptr)
    throw ConfigError(fmt::format("pixel format '{}' is neither an FFmpeg pixel format (yuyv422, nv12, ...) nor a "
                                  "codec (mjpeg, h264)",
                                  pixel_format));
  if (queue_frames < 1 || queue_frames > 2)
    throw ConfigError(fmt::format("live queue must hold 1 or 2 frames, got {}", queue_frames));
  if (!(stall_timeout_s > 0.0 && stall_timeout_s <= 3600.0))
    throw ConfigError(fmt::format("stall timeout must be in (0, 3600] s, got {}", stall_timeout_s));
  if (!(open_timeout_s > 0.0 && open_timeout_s <= 3600.0))
    throw ConfigError(fmt::format("open timeout must be in (0, 3600] s, got {}", open_timeout_s));
  if (max_frames < 0) throw ConfigError(fmt::format("frame limit must be >= 0 (0 = none), got {}", max_frames));
  if (decoder_threads < 1 || decoder_threads > 64)
    throw ConfigError(fmt::format("decoder threads must be 1..64, got {}", decoder_threads));
}

namespace {

/// Copies an 8-bit plane into `out` (storage reused).
void copy_plane(const std::uint8_t* data, int stride, int w, int h, GrayImage& out) {
  out.width_px = w;
  out.height_px = h;
  out.pixels.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  std::uint8_t* dst = out.pixels.data();
  for (int y = 0; y < h; ++y, dst += w) std::copy_n(data + static_cast<std::ptrdiff_t>(y) * stride, w, dst);
}

/// True when plane 0 of `pf` holds 8-bit luma, one byte per pixel (planar YUV, NV12, grey).
bool has_luma_plane(AVPixelFormat pf) noexcept {
  const AVPixFmtDescriptor* d = av_pix_fmt_desc_get(pf);
  if (d == nullptr || (d->flags & (AV_PIX_FMT_FLAG_RGB | AV_PIX_FMT_FLAG_PAL | AV_PIX_FMT_FLAG_HWACCEL)) != 0)
    return false;
  return d->nb_components >= 1 && d->comp[0].plane == 0 && d->comp[0].step == 1 && d->comp[0].depth == 8 &&
         d->comp[0].shift == 0;
}

std::string rate_text(double hz) { return fmt::format("{:.4g}", hz); }

}  // namespace

struct LiveSource::Impl : std::enable_shared_from_this<LiveSource::Impl> {
  std::string input;
  LiveOptions options;
  bool camera = false;        // a device node (EOF = lost)
  bool regular_file = false;  // EOF = normal end (if complete)
  bool reencode = false;
  bool arrival_stamped = false;  // a polled input: frame times are arrival times
  bool lossless = false;         // every field is delivered (LiveOptions::lossless_files)
  std::string label;  // "camera '/dev/video0'" or "'file.mp4'"

  std::unique_ptr<PolledInput> polled;  // before `format`: it must outlive the context using it
  FormatInputPtr format;
  CodecContextPtr decoder;
  int stream_index = -1;
  AVRational time_base{0, 1};
  double frame_rate_hz = 25.0;
  int width = 0, height = 0;
  std::optional<std::int64_t> frames_total;
  std::string stream_desc;
  std::string vectors_codec;  // the codec whose vectors are delivered: the stream's or the encoder's
  std::optional<MvEncoder> encoder;
  std::string encoder_name;                // kept: the encoder may be re-opened on the reader thread
  std::atomic<int> me_range{0};            // the encoder's current search range, px
  std::atomic<std::int64_t> range_raises{0};
  bool reopen_pending = false;             // reader thread: re-open before the next frame
  GrayImage previous_luma;                 // the last encoded picture's luma (to prime a re-opened encoder)
  bool have_previous = false;
  MotionField priming_field;
  SwsPtr sws;
  FramePtr frame = make_frame();
  FramePtr yuv = make_frame();
  PacketPtr packet = make_packet();
  std::vector<std::string> controls;

  LatestQueue<LiveFrame> queue;
  std::thread reader;
  std::atomic<bool> stop_requested{false};
  std::atomic<std::int64_t> deadline_ns{0};  // interrupt FFmpeg's blocking calls after this (0 = never)
  std::mutex error_mutex;
  std::exception_ptr error;
  std::atomic<std::int64_t> captured{0};
  std::int64_t delivered = 0;
  std::int64_t packets_read = 0;
  std::mutex work_mutex;  // held while the reader uses the decoder/encoder after a read
  bool encoder_closed = false;
  std::mutex done_mutex;
  std::condition_variable done_cv;
  bool done = false;

  // Reader-thread state.
  std::deque<std::pair<std::int64_t, LiveClock::time_point>> capture_times;  // (pts, captured)
  LiveClock::time_point last_capture{};
  bool pace_started = false;
  LiveClock::time_point pace_t0{};
  std::int64_t pace_ts0 = 0;
  bool have_ts0 = false;
  std::int64_t ts0 = 0;
  std::optional<LiveClock::time_point> first_arrival;
  LiveFrame work;

  // Consumer-thread state.
  LiveClock::time_point last_delivery{};  // or when opening ended, before the first frame

  Impl(std::string in, const LiveOptions& o)
      : input(std::move(in)), options(o), queue(static_cast<std::size_t>(std::max(1, o.queue_frames))) {}

  /// stop() or the caller's interrupt flag.
  [[nodiscard]] bool stopping() const noexcept {
    return stop_requested.load() || (options.interrupt != nullptr && options.interrupt->load());
  }
  [[nodiscard]] bool interrupted() const noexcept { return options.interrupt != nullptr && options.interrupt->load(); }
  static int stop_cb(void* opaque) noexcept { return static_cast<const Impl*>(opaque)->stopping() ? 1 : 0; }
  static int interrupt_cb(void* opaque) noexcept {
    const auto* s = static_cast<const Impl*>(opaque);
    if (s->stopping()) return 1;
    const std::int64_t d = s->deadline_ns.load();
    return d != 0 && LiveClock::now().time_since_epoch().count() > d ? 1 : 0;
  }
  void set_deadline(double seconds) {
    const auto d = LiveClock::now() + std::chrono::duration_cast<LiveClock::duration>(std::chrono::duration<double>(seconds));
    deadline_ns.store(d.time_since_epoch().count());
  }

  [[noreturn]] void throw_open_error(int rc) {
    const std::string err = error_string(rc);
    if (rc == AVERROR_EXIT && interrupted()) throw Interrupted(fmt::format("opening {} was interrupted", label));
    if (camera) {
      if (rc == AVERROR(ENOENT) || rc == AVERROR(ENODEV) || rc == AVERROR(ENXIO))
        throw IoError(fmt::format("{}: no such device ({}); is the camera connected? (ls /dev/video*)", label, err));
      if (rc == AVERROR(EBUSY))
        throw IoError(fmt::format("{} is busy: another program is using it ({})", label, err));
      if (rc == AVERROR(EACCES) || rc == AVERROR(EPERM))
        throw IoError(fmt::format("{}: permission denied (add the user to the 'video' group) ({})", label, err));
      if (rc == AVERROR(EINVAL) || rc == AVERROR(ENOSYS) || rc == AVERROR(EIO))
        throw ConfigError(fmt::format(
            "{} does not support the requested capture mode (pixel format '{}', size {}, rate {}): {}; list its modes "
            "with: ffmpeg -f v4l2 -list_formats all -i {}",
            label, options.pixel_format.empty() ? "default" : options.pixel_format,
            options.width_px ? fmt::format("{}x{}", options.width_px, options.height_px) : "default",
            options.frame_rate_hz > 0 ? rate_text(options.frame_rate_hz) + " Hz" : "default", err, input));
      if (rc == AVERROR_EXIT)
        throw IoError(fmt::format("{}: opening timed out after {} s", label, options.open_timeout_s));
      throw IoError(fmt::format("cannot open {}: {}", label, err));
    }
    if (rc == AVERROR_EXIT) throw IoError(fmt::format("cannot open {}: timed out after {} s", label, options.open_timeout_s));
    if (rc == AVERROR_INVALIDDATA) throw FormatError(fmt::format("{} is not a video FFmpeg can read ({})", label, err));
    throw IoError(fmt::format("cannot open {}: {}", label, err));
  }

  void open() {
    options.validate();
    namespace fs = std::filesystem;
    std::error_code ec;
    std::string demuxer = options.input_format;
    const bool dev_path = input.rfind("/dev/", 0) == 0;
    if (demuxer.empty() && dev_path) demuxer = "v4l2";
    camera = dev_path || demuxer == "v4l2" || demuxer == "video4linux2";
    regular_file = !camera && fs::is_regular_file(input, ec);
    lossless = regular_file && options.lossless_files && !options.realtime;
    label = camera ? fmt::format("camera '{}'", input) : fmt::format("'{}'", input);
    if (camera && !fs::exists(input, ec))
      throw IoError(fmt::format("{} does not exist: no such device; is the camera connected? (ls /dev/video*)", label));
    if (regular_file && fs::file_size(input, ec) == 0)
      throw FormatError(fmt::format("{} is empty (0 bytes); expected a video", label));

    const AVInputFormat* in_fmt = nullptr;
    if (!demuxer.empty()) {
      const std::string devices = register_devices();
      in_fmt = av_find_input_format(demuxer.c_str());
      if (in_fmt == nullptr && !devices.empty()) throw ConfigError(fmt::format("cannot open {}: {}", label, devices));
      if (in_fmt == nullptr)
        throw ConfigError(fmt::format("unknown input format '{}' for {} (this FFmpeg lacks it)", demuxer, label));
    }
    DictPtr dopts;
    if (options.width_px > 0) dopts.set("video_size", fmt::format("{}x{}", options.width_px, options.height_px));
    if (options.frame_rate_hz > 0) dopts.set("framerate", rate_text(options.frame_rate_hz));
    if (!options.pixel_format.empty()) dopts.set(camera ? "input_format" : "pixel_format", options.pixel_format);

    AVFormatContext* ctx = avformat_alloc_context();
    if (ctx == nullptr) throw std::bad_alloc();
    ctx->interrupt_callback.callback = &Impl::interrupt_cb;
    ctx->interrupt_callback.opaque = this;
    if (camera) ctx->flags |= AVFMT_FLAG_NONBLOCK;  // reads return EAGAIN: a dead camera cannot hang us
    set_deadline(options.open_timeout_s);
    polled = PolledInput::open_if_stream(input, demuxer == "v4l2" || demuxer == "video4linux2");
    if (polled) {
      // Wait for the first byte here: FFmpeg's probe would otherwise wait inside a read
      // with no better message than a timeout.
      polled->set_interrupt({&Impl::interrupt_cb, this});
      const auto deadline = LiveClock::now() + std::chrono::duration_cast<LiveClock::duration>(
                                                   std::chrono::duration<double>(options.open_timeout_s));
      const auto w = polled->wait_readable(deadline, {&Impl::stop_cb, this});
      if (w != PolledInput::Wait::kReady) {
        avformat_free_context(ctx);
        if (interrupted()) throw Interrupted(fmt::format("opening {} was interrupted", label));
        if (w == PolledInput::Wait::kInterrupted) throw IoError(fmt::format("opening {} was stopped", label));
        throw IoError(fmt::format("cannot open {}: nothing arrived within {} s (is anything writing to the {}?)", label,
                                  options.open_timeout_s, polled->kind()));
      }
      ctx->pb = polled->avio();
      ctx->flags |= AVFMT_FLAG_CUSTOM_IO;
      arrival_stamped = true;
    }
    if (!camera && !regular_file) {  // a live stream: probe little, start at once
      ctx->probesize = 64 * 1024;
      ctx->format_probesize = 64 * 1024;
      ctx->max_analyze_duration = AV_TIME_BASE / 2;
    }
    set_deadline(options.open_timeout_s);
    int rc = avformat_open_input(&ctx, input.c_str(), in_fmt, dopts.out());  // frees ctx on failure
    if (rc < 0) throw_open_error(rc);
    format.reset(ctx);
    if (!camera) {  // a camera's header says it all; probing would spin on EAGAIN
      rc = avformat_find_stream_info(ctx, nullptr);
      if (rc < 0) {
        if (rc == AVERROR_EXIT && interrupted()) throw Interrupted(fmt::format("opening {} was interrupted", label));
        if (rc == AVERROR_EXIT) throw IoError(fmt::format("{}: no stream information within {} s", label, options.open_timeout_s));
        throw DecodeError(fmt::format("{}: cannot read stream information: {}", label, codec_error_string(rc)), rc);
      }
    }
    deadline_ns.store(0);

    for (unsigned i = 0; i < ctx->nb_streams; ++i) {
      const AVStream* s = ctx->streams[i];
      if (s->codecpar->codec_type == AVMEDIA_TYPE_VIDEO && !(s->disposition & AV_DISPOSITION_ATTACHED_PIC)) {
        stream_index = static_cast<int>(i);
        break;
      }
    }
    if (stream_index < 0) throw FormatError(fmt::format("{} has no video stream", label));
    for (unsigned i = 0; i < ctx->nb_streams; ++i)
      if (static_cast<int>(i) != stream_index) ctx->streams[i]->discard = AVDISCARD_ALL;
    AVStream* st = ctx->streams[stream_index];
    time_base = st->time_base;
    if (st->nb_frames > 0) frames_total = st->nb_frames;
    AVRational rate = st->avg_frame_rate;
    if (rate.num <= 0 || rate.den <= 0) rate = st->r_frame_rate;
    frame_rate_hz = (rate.num > 0 && rate.den > 0) ? av_q2d(rate) : 0.0;
    if (!(frame_rate_hz > 0.0 && frame_rate_hz <= 1000.0))
      frame_rate_hz = options.frame_rate_hz > 0 ? options.frame_rate_hz : 25.0;

    const AVCodecID codec_id = st->codecpar->codec_id;
    const char* codec_name = avcodec_get_name(codec_id);
    reencode = options.force_reencode || !codec_exports_motion_vectors(codec_name);
    vectors_codec = reencode ? options.encoder.codec : codec_name;
    const AVCodec* codec = avcodec_find_decoder(codec_id);
    if (codec == nullptr) throw DecodeError(fmt::format("{}: no decoder for its codec '{}'", label, codec_name));
    decoder.reset(avcodec_alloc_context3(codec));
    if (!decoder) throw std::bad_alloc();
    AVCodecContext* dec = decoder.get();
    rc = avcodec_parameters_to_context(dec, st->codecpar);
    if (rc < 0) throw DecodeError(fmt::format("{}: bad codec parameters: {}", label, error_string(rc)), rc);
    dec->pkt_timebase = st->time_base;
    dec->thread_count = options.decoder_threads;
    dec->thread_type = FF_THREAD_SLICE;
    DictPtr copts;
    if (!reencode) copts.set("flags2", "+export_mvs");
    rc = avcodec_open2(dec, codec, copts.out());
    if (rc < 0)
      throw DecodeError(fmt::format("{}: cannot open the {} decoder: {}", label, codec_name,
                                    codec_error_string(rc)),
                        rc);
    width = st->codecpar->width;
    height = st->codecpar->height;
    if (width < 16 || height < 16)
      throw FormatError(fmt::format("{}: frame size {}x{} is too small or unknown (at least 16x16)", label, width, height));
    const char* pix = av_get_pix_fmt_name(static_cast<AVPixelFormat>(st->codecpar->format));
    stream_desc = fmt::format("{}{}{} {}x{} at {} Hz", codec_name, pix ? " " : "", pix ? pix : "", width, height,
                              rate_text(frame_rate_hz));

    if (reencode) {
      EncoderOptions eo = options.encoder;
      eo.width_px = width & ~1;
      eo.height_px = height & ~1;
      eo.frame_rate_hz = frame_rate_hz;
      encoder.emplace(eo);
      encoder_name = encoder->encoder_name();
      me_range.store(eo.me_range_px);
      yuv->format = AV_PIX_FMT_YUV420P;
      yuv->width = eo.width_px;
      yuv->height = eo.height_px;
      if (av_frame_get_buffer(yuv.get(), 0) < 0) throw std::bad_alloc();
    }

    if (camera && options.lock_controls && (demuxer == "v4l2" || demuxer == "video4linux2")) {
      try {
        auto dev = open_v4l2_controls(input);
        controls = lock_auto_controls(*dev);
      } catch (const Error& e) {
        controls.push_back(fmt::format("controls not locked: {}", e.what()));
      }
    }
    last_delivery = LiveClock::now();
    reader = std::thread([self = shared_from_this()] { self->run(); });
  }

  // ---- reader thread ----

  void run() noexcept {
    try {
      read_loop();
    } catch (...) {
      std::lock_guard lock(error_mutex);
      if (!stopping()) error = std::current_exception();
    }
    queue.close();
    {
      std::lock_guard lock(done_mutex);
      done = true;
    }
    done_cv.notify_all();
  }

  /// Sleeps until `t` in short steps (stop() stays responsive).
  void sleep_until(LiveClock::time_point t) {
    while (!stopping()) {
      const auto now = LiveClock::now();
      if (now >= t) return;
      std::this_thread::sleep_for(std::min<LiveClock::duration>(t - now, std::chrono::milliseconds(20)));
    }
  }

  void read_loop() {
    AVCodecContext* dec = decoder.get();
    const double stall = options.stall_timeout_s;
    auto last_data = LiveClock::now();
    bool first = true;
    while (!stopping()) {
      set_deadline(first ? options.open_timeout_s : stall);
      int rc = av_read_frame(format.get(), packet.get());
      if (rc == AVERROR(EAGAIN)) {
        const double waited = std::chrono::duration<double>(LiveClock::now() - last_data).count();
        if (waited > (first ? options.open_timeout_s : stall))
          throw StreamLost(fmt::format("{}: no frame for {:.1f} s after {} frames: the stream stopped", label, waited,
                                       captured.load()));
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        continue;
      }
      std::unique_lock work_lock(work_mutex);
      if (stopping() || encoder_closed) break;
      if (rc == AVERROR_EOF) {
        drain(dec);
        end_of_stream();
        return;
      }
      if (rc == AVERROR_EXIT)
        throw StreamLost(fmt::format("{}: no data for {} s after {} frames: the stream stopped", label,
                                     first ? options.open_timeout_s : stall, captured.load()));
      if (rc < 0)
        throw StreamLost(fmt::format("{}: cannot read frame {}: {}", label, captured.load(), codec_error_string(rc)));
      last_data = LiveClock::now();
      if (packet->stream_index != stream_index) {
        av_packet_unref(packet.get());
        continue;
      }
      first = false;
      ++packets_read;
      LiveClock::time_point cap = LiveClock::now();
      const std::int64_t ts = packet->dts != AV_NOPTS_VALUE ? packet->dts : packet->pts;
      if (options.realtime) cap = pace(ts);
      capture_times.emplace_back(packet->pts, cap);
      if (capture_times.size() > 64) capture_times.pop_front();
      last_capture = cap;
      rc = avcodec_send_packet(dec, packet.get());
      av_packet_unref(packet.get());
      if (rc < 0 && rc != AVERROR(EAGAIN) && rc != AVERROR_INVALIDDATA)
        throw StreamLost(fmt::format("{}: cannot decode frame {}: {}", label, captured.load(), codec_error_string(rc)));
      receive(dec);
      if (options.max_frames > 0 && captured.load() >= options.max_frames) return;
    }
  }

  LiveClock::time_point pace(std::int64_t ts) {
    const auto now = LiveClock::now();
    if (!pace_started) {
      pace_started = true;
      pace_t0 = now;
      pace_ts0 = ts == AV_NOPTS_VALUE ? 0 : ts;
      return now;
    }
    const double offset_s = ts != AV_NOPTS_VALUE && time_base.num > 0
                                ? static_cast<double>(ts - pace_ts0) * av_q2d(time_base)
                                : static_cast<double>(packets_read - 1) / frame_rate_hz;
    const auto release = pace_t0 + std::chrono::duration_cast<LiveClock::duration>(std::chrono::duration<double>(offset_s));
    sleep_until(release);
    return std::max(release, now);
  }

  void receive(AVCodecContext* dec) {
    while (true) {
      const int rc = avcodec_receive_frame(dec, frame.get());
      if (rc == AVERROR(EAGAIN) || rc == AVERROR_EOF) return;
      if (rc < 0)
        throw StreamLost(fmt::format("{}: cannot decode frame {}: {}", label, captured.load(), codec_error_string(rc)));
      process(frame.get());
      av_frame_unref(frame.get());
    }
  }

  void drain(AVCodecContext* dec) {
    avcodec_send_packet(dec, nullptr);
    receive(dec);
  }

  void end_of_stream() {
    if (!regular_file)
      throw StreamLost(fmt::format("{}: the stream ended after {} frames", label, captured.load()));
    if (frames_total && packets_read < *frames_total)
      throw StreamLost(fmt::format("{} ended after {} of its {} frames: the file is truncated or damaged", label,
                                   packets_read, *frames_total));
  }

  LiveClock::time_point capture_time_of(std::int64_t pts) {
    if (pts != AV_NOPTS_VALUE)
      for (auto it = capture_times.rbegin(); it != capture_times.rend(); ++it)
        if (it->first == pts) return it->second;
    return last_capture;
  }

  void process(const AVFrame* f) {
    const std::int64_t index = captured.load();
    if (options.max_frames > 0 && index >= options.max_frames) return;  // the limit was reached in this packet
    const std::int64_t ts = f->best_effort_timestamp;
    double t = static_cast<double>(index) / frame_rate_hz;
    if (ts != AV_NOPTS_VALUE && time_base.num > 0) {
      if (!have_ts0) {
        have_ts0 = true;
        ts0 = ts;
      }
      t = static_cast<double>(ts - ts0) * av_q2d(time_base);
    }
    LiveFrame& out = work;
    out.captured = capture_time_of(f->pts != AV_NOPTS_VALUE ? f->pts : ts);
    if (arrival_stamped) {
      if (!first_arrival) first_arrival = out.captured;
      t = std::chrono::duration<double>(out.captured - *first_arrival).count();
    }
    if (f->width != width || f->height != height)
      throw StreamLost(fmt::format("{}: frame {} is {}x{}, the stream started at {}x{}", label, index, f->width,
                                   f->height, width, height));
    if (reencode) {
      const ImageView view = to_yuv420(f);
      if (reopen_pending) {
        EncoderOptions eo = encoder->options();
        eo.me_range_px = me_range.load();
        encoder.reset();
        encoder.emplace(eo);
        // A new encoder starts with an I-frame: give it the previous picture first, so the
        // step to this frame is still measured (and not repeated from the truncated one).
        if (have_previous) encoder->encode(previous_luma.view(), priming_field);
        reopen_pending = false;
      }
      encoder->encode(view, out.field);
      if (options.raise_search_range && me_range.load() > 0 && options.encoder.output_path.empty()) {
        copy_plane(view.data[0], view.stride[0], view.width_px, view.height_px, previous_luma);
        have_previous = true;
      }
      out.field.set_frame_index(index);
      out.field.set_time_s(t);
      check_search_range(out.field);
      if (options.copy_luma) copy_plane(view.data[0], view.stride[0], view.width_px, view.height_px, out.luma);
    } else {
      out.field.reset(index, t, picture_type(f->pict_type), f->width, f->height);
      copy_motion_vectors(f, out.field);
      if (options.copy_luma) {
        if (has_luma_plane(static_cast<AVPixelFormat>(f->format)))
          copy_plane(f->data[0], f->linesize[0], f->width, f->height, out.luma);
        else
          out.luma = GrayImage{};
      }
    }
    out.ready = LiveClock::now();
    captured.store(index + 1);
    if (lossless)
      queue.push_wait(out);  // false once stopped: the reader then ends at its next check
    else
      queue.push(out);
  }

  /// Doubles the raw-frame encoder's search range (re-opened before the next frame) when
  /// `field` is near it (LiveOptions::raise_search_range).
  void check_search_range(const MotionField& field) {
    constexpr int kMaxRangePx = 64;
    const int range = me_range.load();
    if (!options.raise_search_range || range <= 0 || range >= kMaxRangePx || !options.encoder.output_path.empty() ||
        field.type() != PictureType::kP)
      return;
    if (near_search_range(field, median_motion_px(field), range, 0.4)) {
      me_range.store(std::min(2 * range, kMaxRangePx));
      range_raises.fetch_add(1);
      reopen_pending = true;
    }
  }

  ImageView to_yuv420(const AVFrame* f) {
    ImageView v;
    v.width_px = yuv->width;
    v.height_px = yuv->height;
    v.format = PixelFormat::kYuv420p;
    const auto pf = static_cast<AVPixelFormat>(f->format);
    if ((pf == AV_PIX_FMT_YUV420P || pf == AV_PIX_FMT_YUVJ420P) && f->width == yuv->width && f->height == yuv->height) {
      for (int p = 0; p < 3; ++p) {
        v.data[p] = f->data[p];
        v.stride[p] = f->linesize[p];
      }
      return v;
    }
    sws.reset(sws_getCachedContext(sws.release(), f->width, f->height, pf, yuv->width, yuv->height, AV_PIX_FMT_YUV420P,
                                   SWS_BILINEAR, nullptr, nullptr, nullptr));
    if (!sws)
      throw FormatError(fmt::format("{}: cannot convert its pixel format '{}' to yuv420p", label,
                                    av_get_pix_fmt_name(pf) ? av_get_pix_fmt_name(pf) : "?"));
    if (av_frame_make_writable(yuv.get()) < 0) throw std::bad_alloc();
    sws_scale(sws.get(), f->data, f->linesize, 0, f->height, yuv->data, yuv->linesize);
    for (int p = 0; p < 3; ++p) {
      v.data[p] = yuv->data[p];
      v.stride[p] = yuv->linesize[p];
    }
    return v;
  }

  /// Waits up to `timeout_s` for the reader to end; joins it then. False: still blocked.
  bool wait_reader(double timeout_s) {
    std::unique_lock lock(done_mutex);
    const bool ended = done_cv.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return done; });
    lock.unlock();
    if (ended && reader.joinable()) reader.join();
    return ended;
  }
};

LiveSource::LiveSource(const std::string& input, const LiveOptions& options)
    : impl_(std::make_shared<Impl>(input, options)) {
  impl_->open();
}

LiveSource::~LiveSource() {
  stop();
  if (!impl_->wait_reader(impl_->options.stall_timeout_s + 0.5) && impl_->reader.joinable()) {
    std::lock_guard lock(impl_->work_mutex);  // it is blocked in a read: it will not touch the codecs again
    impl_->encoder_closed = true;
    impl_->reader.detach();
  }
}

bool LiveSource::next(LiveFrame& out) { return next_until(out, LiveClock::time_point::max()) == Next::kFrame; }

LiveSource::Next LiveSource::next_until(LiveFrame& out, LiveClock::time_point deadline) {
  Impl& s = *impl_;
  const double wait_s = s.delivered == 0 ? s.options.open_timeout_s : s.options.stall_timeout_s;
  const auto lost_at =
      s.last_delivery + std::chrono::duration_cast<LiveClock::duration>(std::chrono::duration<double>(wait_s));
  while (true) {
    if (s.interrupted()) {
      stop();
      return Next::kEnd;
    }
    // Short slices: the interrupt flag cannot wake the queue (a signal handler may not notify).
    const auto now = LiveClock::now();
    const auto until = std::min({deadline, lost_at, now + std::chrono::milliseconds(20)});
    const auto r = s.queue.pop(out, std::max(LiveClock::duration::zero(), until - now));
    if (r == LatestQueue<LiveFrame>::PopResult::kItem) {
      out.dropped_total = s.queue.dropped();
      ++s.delivered;
      s.last_delivery = LiveClock::now();
      return Next::kFrame;
    }
    if (s.stop_requested.load()) return Next::kEnd;
    if (r == LatestQueue<LiveFrame>::PopResult::kClosed) {
      s.wait_reader(s.options.stall_timeout_s);
      std::lock_guard lock(s.error_mutex);
      if (s.error) std::rethrow_exception(s.error);
      return Next::kEnd;
    }
    const auto after = LiveClock::now();
    if (after >= lost_at)
      throw StreamLost(fmt::format("{}: no frame for {} s after {} frames: the stream stopped", s.label, wait_s,
                                   s.delivered));
    if (after >= deadline) return Next::kTimeout;
  }
}

void LiveSource::stop() noexcept {
  impl_->stop_requested.store(true);
  impl_->queue.close();
}

void LiveSource::finish() {
  stop();
  impl_->wait_reader(impl_->options.stall_timeout_s + 0.5);
  std::lock_guard lock(impl_->work_mutex);  // a reader still blocked in a read stops before the encoder
  impl_->encoder_closed = true;
  if (impl_->encoder) impl_->encoder->finish();
}

const std::string& LiveSource::input() const noexcept { return impl_->input; }
std::string LiveSource::codec_name() const { return impl_->vectors_codec; }

std::string LiveSource::description() const {
  const Impl& s = *impl_;
  return fmt::format("{}{}: {}, {}", s.camera ? "v4l2 " : "", s.label, s.stream_desc,
                     s.reencode ? fmt::format("re-encoded with {}", s.encoder_name)
                                : std::string("vectors decoded directly"));
}
const std::vector<std::string>& LiveSource::control_report() const noexcept { return impl_->controls; }
bool LiveSource::is_camera() const noexcept { return impl_->camera; }
bool LiveSource::reencodes() const noexcept { return impl_->reencode; }
bool LiveSource::arrival_stamped() const noexcept { return impl_->arrival_stamped; }
bool LiveSource::lossless() const noexcept { return impl_->lossless; }
int LiveSource::width_px() const noexcept { return impl_->reencode ? impl_->width & ~1 : impl_->width; }
int LiveSource::height_px() const noexcept { return impl_->reencode ? impl_->height & ~1 : impl_->height; }
double LiveSource::frame_rate_hz() const noexcept { return impl_->frame_rate_hz; }
LiveStats LiveSource::stats() const {
  return {impl_->captured.load(), impl_->delivered, impl_->queue.dropped(), impl_->reencode ? impl_->me_range.load() : 0,
          impl_->range_raises.load()};
}

}  // namespace mvnav::av
