#include "mvnav/av/mv_encoder.hpp"
#include "mvnav/texture_centroid.hpp"

#include "handles.hpp"
#include "mvnav/error.hpp"
#include "mvnav/io/output_target.hpp"

extern "C" {
#include <libavutil/motion_vector.h>
#include <libavutil/opt.h>
}

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace mvnav::av {

using namespace detail;

namespace {

bool is_standard_h263_size(int w, int h) noexcept {
  return (w == 128 && h == 96) || (w == 176 && h == 144) || (w == 352 && h == 288) || (w == 704 && h == 576) ||
         (w == 1408 && h == 1152);
}

bool is_mpegvideo_family(const std::string& enc) noexcept {
  return enc == "mpeg4" || enc == "mpeg1video" || enc == "mpeg2video" || enc == "h263" || enc == "h263p";
}

std::string resolve_encoder(const EncoderOptions& o) {
  if (o.codec == "h264" || o.codec == "libx264") return "libx264";
  if (o.codec == "h263") return is_standard_h263_size(o.width_px, o.height_px) ? "h263" : "h263p";
  if (o.codec == "h263p" || o.codec == "mpeg4" || o.codec == "mpeg2video") return o.codec;
  if (o.codec == "mpeg1video")
    throw ConfigError("codec 'mpeg1video' cannot encode with zero frame delay (MPEG-1 has no low-delay mode); use "
                      "mpeg2video, mpeg4, h264 or h263 (mpeg1video files are still read)");
  throw ConfigError(fmt::format("codec '{}' is not supported; expected one of mpeg4, h264 (libx264), mpeg2video, h263",
                                o.codec));
}

}  // namespace

void EncoderOptions::validate() const {
  (void)resolve_encoder(*this);
  if (width_px < 16 || height_px < 16 || width_px > 4096 || height_px > 4096 || width_px % 2 != 0 || height_px % 2 != 0)
    throw ConfigError(fmt::format("encoder frame size must be even and 16..4096 px each way, got {}x{}", width_px,
                                  height_px));
  if (!(frame_rate_hz > 0.0 && frame_rate_hz <= 1000.0))
    throw ConfigError(fmt::format("encoder frame rate must be in (0, 1000] Hz, got {}", frame_rate_hz));
  const bool x264 = resolve_encoder(*this) == "libx264";
  if (x264 ? (quality < 0 || quality > 51) : (quality < 0 || quality > 31))
    throw ConfigError(fmt::format("encoder quality for {} must be 0 (default) or {}, got {}", codec,
                                  x264 ? "1..51 (crf)" : "1..31 (qscale)", quality));
  if (gop_frames < 0) throw ConfigError(fmt::format("GOP length must be >= 0 frames, got {}", gop_frames));
  if (me_range_px < 0 || me_range_px > 1024)
    throw ConfigError(fmt::format("motion search range must be 0..1024 px, got {}", me_range_px));
  if (threads < 1 || threads > 64) throw ConfigError(fmt::format("encoder threads must be 1..64, got {}", threads));
  if (!(texture_centroids_top_fraction >= 0.0 && texture_centroids_top_fraction < 1.0))
    throw ConfigError(fmt::format("encoder texture_centroids_top_fraction must be in [0, 1), got {}",
                                  texture_centroids_top_fraction));
  if (motion_search != MotionSearch::kSad && motion_search != MotionSearch::kSatd)
    throw ConfigError(fmt::format("encoder motion_search must be kSad or kSatd, got {}", static_cast<int>(motion_search)));
}

/// Default qscale of the mpegvideo family: the motion search minimises SAD + lambda * (vector
/// bits), lambda proportional to qscale, so a coarse quantiser pulls vectors towards their
/// predictor on low-texture floors (docs/decisions.md, "Encoder settings").
constexpr int kMotionQscale = 2;

struct MvEncoder::Impl {
  EncoderOptions options;
  std::string encoder_name;
  CodecContextPtr encoder;
  CodecContextPtr decoder;
  FormatOutputPtr muxer;
  AVStream* out_stream = nullptr;
  mvnav::io::OutputTarget target;
  FramePtr in_frame = make_frame();
  FramePtr out_frame = make_frame();
  PacketPtr packet = make_packet();
  MotionField field;
  std::int64_t frames = 0;
  std::int64_t bytes = 0;
  bool finished = false;

  void open() {
    options.validate();
    encoder_name = resolve_encoder(options);
    const AVCodec* enc = avcodec_find_encoder_by_name(encoder_name.c_str());
    if (enc == nullptr) throw DecodeError(fmt::format("encoder '{}' is not available in this FFmpeg", encoder_name));
    encoder.reset(avcodec_alloc_context3(enc));
    if (!encoder) throw std::bad_alloc();
    const AVRational rate = av_d2q(options.frame_rate_hz, 100000);
    configure_encoder(rate);
    DictPtr opts;  // freed on every path, the throws included
    if (is_mpegvideo_family(encoder_name))
      mpegvideo_options(opts);
    else
      x264_options(opts);
    add_codec_options(opts);
    if (!options.output_path.empty()) create_muxer();
    open_encoder(enc, opts);
    open_decoder();
    in_frame->format = AV_PIX_FMT_YUV420P;
    in_frame->width = encoder->width;
    in_frame->height = encoder->height;
    if (av_frame_get_buffer(in_frame.get(), 0) < 0) throw std::bad_alloc();
    if (muxer) start_output(rate);
  }

  void configure_encoder(AVRational rate) {
    AVCodecContext* e = encoder.get();
    e->width = options.width_px;
    e->height = options.height_px;
    e->pix_fmt = AV_PIX_FMT_YUV420P;
    e->time_base = av_inv_q(rate);
    e->framerate = rate;
    e->max_b_frames = 0;
    e->refs = 1;
    e->thread_count = options.threads;
    e->thread_type = FF_THREAD_SLICE;
    const bool unlimited_gop = options.gop_frames == 0;
    e->gop_size = unlimited_gop ? (1 << 30) : options.gop_frames;
    // AVCodecContext::me_range is in the codec's motion-vector units for FFmpeg's own encoders
    // (motion_est.c get_limits(): full-pel range = me_range >> (1 + qpel)), in pixels for libx264.
    if (options.me_range_px > 0)
      e->me_range = options.me_range_px * (!is_mpegvideo_family(encoder_name) ? 1 : encoder_name == "mpeg4" ? 4 : 2);
  }

  /// The mpegvideo family tuned for motion vectors (docs/decisions.md has the measurements).
  void mpegvideo_options(DictPtr& opts) {
    AVCodecContext* e = encoder.get();
    // Experimental compliance lifts mpegvideo's 600-frame GOP cap and allows the
    // unofficial MPEG-1/2 frame rates (5, 10, 12, 15 Hz) the thesis rig uses.
    e->strict_std_compliance = FF_COMPLIANCE_EXPERIMENTAL;
    if (encoder_name == "mpeg4") e->flags |= AV_CODEC_FLAG_QPEL;
    if (encoder_name == "mpeg2video") e->flags |= AV_CODEC_FLAG_LOW_DELAY;  // no reorder delay
    e->flags |= AV_CODEC_FLAG_QSCALE;
    e->global_quality = FF_QP2LAMBDA * (options.quality == 0 ? kMotionQscale : options.quality);
    e->mb_decision = FF_MB_DECISION_SIMPLE;
    opts.set("sc_threshold", "1000000000");
    opts.set("mpv_flags", "+strict_gop");
    // subq: quarter-pel candidates compared around the full-pel minimum; 8 is the maximum.
    opts.set("subq", "8");
    // A wider diamond and the last frame's vectors as extra predictors: fewer blocks stuck in
    // a local minimum of low-texture floors. SATD needs cmp == subcmp (qpel scores with cmp).
    if (options.motion_search == MotionSearch::kSatd) {
      opts.set("cmp", "satd");
      opts.set("subcmp", "satd");
      opts.set("dia_size", "4");
    } else {
      opts.set("dia_size", "2");
    }
    opts.set("last_pred", "2");
    opts.set("mepre", "2");
  }

  void x264_options(DictPtr& opts) const {
    opts.set("preset", "medium");
    opts.set("tune", "zerolatency");
    opts.set("crf", fmt::format("{}", options.quality == 0 ? 23 : options.quality));
    opts.set("x264-params", "scenecut=0:bframes=0:ref=1:rc-lookahead=0:sync-lookahead=0");
    if (options.threads == 1) opts.set("threads", "1");
  }

  /// EncoderOptions::codec_options (key=value:...) on top of ours.
  void add_codec_options(DictPtr& opts) const {
    if (options.codec_options.empty()) return;
    DictPtr extra;
    if (av_dict_parse_string(extra.out(), options.codec_options.c_str(), "=", ":", 0) < 0)
      throw ConfigError(fmt::format("codec options '{}': expected key=value pairs separated by ':'",
                                    options.codec_options));
    // FFmpeg 5.1's mpegvideo encoders index a table of 8 quarter-pel candidates with subq
    // unchecked (subq 9 crashes the process).
    if (const AVDictionaryEntry* sq = av_dict_get(extra.get(), "subq", nullptr, 0); sq != nullptr) {
      char* end = nullptr;
      const long v = std::strtol(sq->value, &end, 10);
      if (end == sq->value || *end != '\0' || v < 0 || v > 8)
        throw ConfigError(fmt::format("codec options '{}': subq must be 0..8, got '{}'", options.codec_options,
                                      sq->value));
    }
    if (av_dict_copy(opts.out(), extra.get(), 0) < 0) throw std::bad_alloc();
  }

  void create_muxer() {
    const AVOutputFormat* of = av_guess_format(nullptr, options.output_path.c_str(), nullptr);
    if (of == nullptr)
      throw ConfigError(fmt::format("cannot tell the container of '{}' from its extension (use .mp4, .avi, .mkv, "
                                    ".264, .m4v, .mpg)",
                                    options.output_path));
    AVFormatContext* oc = nullptr;
    const int rc = avformat_alloc_output_context2(&oc, of, nullptr, options.output_path.c_str());
    if (rc < 0 || oc == nullptr)
      throw IoError(fmt::format("cannot create '{}': {}", options.output_path, error_string(rc)));
    muxer.reset(oc);
    if (oc->oformat->flags & AVFMT_GLOBALHEADER) encoder->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  }

  void open_encoder(const AVCodec* enc, DictPtr& opts) {
    const int rc = avcodec_open2(encoder.get(), enc, opts.out());
    if (rc >= 0 && av_dict_count(opts.get()) > 0) {
      const AVDictionaryEntry* unknown = av_dict_get(opts.get(), "", nullptr, AV_DICT_IGNORE_SUFFIX);
      throw ConfigError(fmt::format("the {} encoder has no option '{}' (codec options '{}')", encoder_name,
                                    unknown != nullptr ? unknown->key : "?", options.codec_options));
    }
    if (rc < 0) {
      const std::string what = fmt::format("cannot open the {} encoder at {}x{}, {} Hz: {}", encoder_name,
                                           options.width_px, options.height_px, options.frame_rate_hz,
                                           codec_error_string(rc));
      // EINVAL: the encoder refused these settings (h263 at a size it has no format for): a bad option.
      if (rc == AVERROR(EINVAL)) throw ConfigError(what);
      throw DecodeError(what, rc);
    }
  }

  /// The decoder of our own packets, exporting their motion vectors.
  void open_decoder() {
    const AVCodecContext* e = encoder.get();
    const AVCodec* dec = avcodec_find_decoder(e->codec_id);
    if (dec == nullptr) throw DecodeError(fmt::format("no decoder for {}", encoder_name));
    decoder.reset(avcodec_alloc_context3(dec));
    if (!decoder) throw std::bad_alloc();
    AVCodecContext* d = decoder.get();
    d->width = e->width;
    d->height = e->height;
    d->thread_count = 1;
    d->flags |= AV_CODEC_FLAG_LOW_DELAY;
    if (e->extradata_size > 0) {
      d->extradata = static_cast<std::uint8_t*>(
          av_mallocz(static_cast<std::size_t>(e->extradata_size) + AV_INPUT_BUFFER_PADDING_SIZE));
      if (d->extradata == nullptr) throw std::bad_alloc();
      std::memcpy(d->extradata, e->extradata, static_cast<std::size_t>(e->extradata_size));
      d->extradata_size = e->extradata_size;
    }
    DictPtr dopts;
    dopts.set("flags2", "+export_mvs");
    const int rc = avcodec_open2(d, dec, dopts.out());
    if (rc < 0)
      throw DecodeError(fmt::format("cannot open the decoder for {}: {}", encoder_name, codec_error_string(rc)), rc);
  }

  /// The output stream, its file (under a temporary name until finished) and its header.
  void start_output(AVRational rate) {
    out_stream = avformat_new_stream(muxer.get(), nullptr);
    if (out_stream == nullptr) throw std::bad_alloc();
    int rc = avcodec_parameters_from_context(out_stream->codecpar, encoder.get());
    if (rc < 0) throw DecodeError(fmt::format("'{}': {}", options.output_path, error_string(rc)), rc);
    out_stream->time_base = encoder->time_base;
    out_stream->avg_frame_rate = rate;
    target = mvnav::io::OutputTarget(options.output_path);
    if (!(muxer->oformat->flags & AVFMT_NOFILE)) {
      rc = avio_open(&muxer->pb, target.write_path().c_str(), AVIO_FLAG_WRITE);
      if (rc < 0) throw OutputError(fmt::format("cannot write '{}': {}", options.output_path, error_string(rc)));
    }
    rc = avformat_write_header(muxer.get(), nullptr);
    if (rc < 0) throw IoError(fmt::format("cannot write the header of '{}': {}", options.output_path, error_string(rc)));
  }

  void copy_frame(const ImageView& img) {
    if (img.width_px != options.width_px || img.height_px != options.height_px)
      throw ConfigError(fmt::format("frame is {}x{}, the encoder was opened for {}x{}", img.width_px, img.height_px,
                                    options.width_px, options.height_px));
    int rc = av_frame_make_writable(in_frame.get());
    if (rc < 0) throw std::bad_alloc();
    const auto w = static_cast<std::size_t>(img.width_px);
    for (int y = 0; y < img.height_px; ++y)
      std::memcpy(in_frame->data[0] + static_cast<std::ptrdiff_t>(y) * in_frame->linesize[0],
                  img.data[0] + static_cast<std::ptrdiff_t>(y) * img.stride[0], w);
    const int cw = img.width_px / 2;
    const int ch = img.height_px / 2;
    for (int p = 1; p <= 2; ++p)
      for (int y = 0; y < ch; ++y) {
        std::uint8_t* dst = in_frame->data[p] + static_cast<std::ptrdiff_t>(y) * in_frame->linesize[p];
        if (img.format == PixelFormat::kYuv420p)
          std::memcpy(dst, img.data[p] + static_cast<std::ptrdiff_t>(y) * img.stride[p], static_cast<std::size_t>(cw));
        else
          std::memset(dst, 128, static_cast<std::size_t>(cw));
      }
  }

  void decode_packet(MotionField& out) {
    int rc = avcodec_send_packet(decoder.get(), packet.get());
    if (rc < 0)
      throw DecodeError(fmt::format("decoding our own {} packet failed: {}", encoder_name, codec_error_string(rc)), rc);
    rc = avcodec_receive_frame(decoder.get(), out_frame.get());
    if (rc == AVERROR(EAGAIN))
      throw DecodeError(fmt::format("the {} decoder delayed frame {}: zero-delay settings not honoured", encoder_name,
                                    frames));
    if (rc < 0) throw DecodeError(fmt::format("decoding frame {} failed: {}", frames, codec_error_string(rc)), rc);
    const AVFrame* f = out_frame.get();
    out.reset(frames, static_cast<double>(frames) / options.frame_rate_hz, picture_type(f->pict_type), f->width,
              f->height);
    copy_motion_vectors(f, out);
    av_frame_unref(out_frame.get());
  }

  void write_packet() {
    bytes += packet->size;
    if (!muxer) return;
    av_packet_rescale_ts(packet.get(), encoder->time_base, out_stream->time_base);
    packet->stream_index = out_stream->index;
    const int rc = av_interleaved_write_frame(muxer.get(), packet.get());  // takes the reference
    if (rc < 0) throw IoError(fmt::format("writing '{}' failed: {}", options.output_path, error_string(rc)));
  }

  void encode(const ImageView& img, MotionField& out) {
    if (finished) throw ConfigError("MvEncoder::encode called after finish()");
    copy_frame(img);
    in_frame->pts = frames;
    if (is_mpegvideo_family(encoder_name)) in_frame->quality = encoder->global_quality;
    int rc = avcodec_send_frame(encoder.get(), in_frame.get());
    if (rc < 0) throw DecodeError(fmt::format("encoding frame {} failed: {}", frames, codec_error_string(rc)), rc);
    rc = avcodec_receive_packet(encoder.get(), packet.get());
    if (rc == AVERROR(EAGAIN))
      throw DecodeError(fmt::format("the {} encoder delayed frame {}: zero-delay settings not honoured", encoder_name,
                                    frames));
    if (rc < 0) throw DecodeError(fmt::format("encoding frame {} failed: {}", frames, codec_error_string(rc)), rc);
    decode_packet(out);
    if (options.texture_centroids && out.width_px() == img.width_px && out.height_px() == img.height_px)
      compute_texture_centroids(img, out,
                                static_cast<int>(options.texture_centroids_top_fraction * out.height_px()));
    write_packet();
    av_packet_unref(packet.get());
    // An encoder with zero delay emits exactly one packet per frame.
    ++frames;
  }

  void finish() {
    if (finished) return;
    finished = true;
    avcodec_send_frame(encoder.get(), nullptr);
    while (avcodec_receive_packet(encoder.get(), packet.get()) == 0) {
      write_packet();
      av_packet_unref(packet.get());
    }
    if (muxer) {
      int rc = av_write_trailer(muxer.get());
      if (rc < 0) throw IoError(fmt::format("finishing '{}' failed: {}", options.output_path, error_string(rc)));
      if (muxer->pb != nullptr) avio_closep(&muxer->pb);
      muxer.reset();
      target.commit();
    }
  }

  void discard() noexcept {
    muxer.reset();
    target.discard();
  }
};

MvEncoder::MvEncoder(const EncoderOptions& options) : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  run_or_discard(*impl_, &Impl::open);
}
MvEncoder::MvEncoder(MvEncoder&&) noexcept = default;
MvEncoder& MvEncoder::operator=(MvEncoder&&) noexcept = default;
MvEncoder::~MvEncoder() {
  if (impl_ && !impl_->finished) impl_->discard();
}

const MotionField& MvEncoder::encode(const ImageView& frame) {
  impl_->encode(frame, impl_->field);
  return impl_->field;
}
void MvEncoder::encode(const ImageView& frame, MotionField& out) { impl_->encode(frame, out); }
void MvEncoder::finish() { run_or_discard(*impl_, &Impl::finish); }
std::int64_t MvEncoder::frames_encoded() const noexcept { return impl_->frames; }
std::int64_t MvEncoder::bytes_encoded() const noexcept { return impl_->bytes; }
std::string MvEncoder::encoder_name() const { return impl_->encoder_name; }
const EncoderOptions& MvEncoder::options() const noexcept { return impl_->options; }

}  // namespace mvnav::av
