#include "live_options.hpp"

#include "cli_common.hpp"
#include "flag_group.hpp"
#include "interrupt.hpp"

#include <tuple>

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdio>

namespace mvnav::tools {

mvnav::av::LiveOptions LiveFlags::to_options() const {
  mvnav::av::LiveOptions o;
  if (!size.empty()) {
    std::tie(o.width_px, o.height_px) = parse_frame_size(size, 8192);
  }
  const auto named = [](const char* flag, const auto& value, auto&& fn) {
    try {
      fn();
    } catch (const ConfigError& e) {
      throw ConfigError(fmt::format("{} {}: {}", flag, value, e.what()));
    }
  };
  o.frame_rate_hz = fps;
  o.pixel_format = pixel_format;
  o.input_format = input_format;
  o.realtime = realtime;
  o.lock_controls = !keep_auto_controls;
  o.queue_frames = queue_frames;
  o.stall_timeout_s = stall_timeout_s;
  o.open_timeout_s = open_timeout_s;
  o.encoder.codec = codec;
  o.encoder.quality = quality;
  o.encoder.gop_frames = gop;
  named("--fps", fps, [&] { if (!(fps >= 0.0 && fps <= 1000.0)) throw ConfigError("expected 0 (camera default) or a rate up to 1000 Hz"); });
  named("--pixel-format", pixel_format, [&] { mvnav::av::LiveOptions t; t.pixel_format = pixel_format; t.validate(); });
  named("--stall-timeout-s", stall_timeout_s, [&] { mvnav::av::LiveOptions t; t.stall_timeout_s = stall_timeout_s; t.validate(); });
  named("--open-timeout-s", open_timeout_s, [&] { mvnav::av::LiveOptions t; t.open_timeout_s = open_timeout_s; t.validate(); });
  named("--codec/--quality/--gop", codec, [&] { o.encoder.validate(); });
  o.validate();
  return o;
}

mvnav::av::LiveOptions LiveFlags::to_interruptible_options() const {
  mvnav::av::LiveOptions o = to_options();
  install_interrupt_handlers();
  o.interrupt = interrupt_flag();
  return o;
}

void add_live_flags(CLI::App& app, LiveFlags& f) {
  const FlagGroup group(app, "Live input");
  group.flag("--realtime", f.realtime, R"(pace a file at its frame rate, so it runs exactly like a camera (the live
      code path without one))");
  group.add("--size", f.size, "capture size to ask the camera for, WxH pixels (default: the camera's)")
      ->type_name("WxH");
  group.with_default("--fps", f.fps, "frame rate to ask the camera for, Hz (0 = the camera's default)");
  group.add("--pixel-format", f.pixel_format, R"(camera pixel format or codec: yuyv422, mjpeg, h264, ... (default:
      the camera's); raw and mjpeg frames are re-encoded for their motion vectors, h264 is decoded directly)");
  group.add("--input-format", f.input_format, "FFmpeg demuxer (default: v4l2 for /dev/*, else probed)");
  group.with_default("--stall-timeout-s", f.stall_timeout_s, R"(no frame for this long = the stream is lost (PANIC /
      error), s)");
  group.with_default("--open-timeout-s", f.open_timeout_s, "opening and the first frame may take this long, s");
  group.with_default("--queue-frames", f.queue_frames, R"(frames held for the processing, 1 or 2; when it falls
      behind the oldest is dropped (counted))")
      ->check(CLI::Range(1, 2));
  group.flag("--keep-auto-controls", f.keep_auto_controls, R"(leave the camera's automatic exposure, gain and white
      balance on (default: switched off, since auto brightness creates false motion))");
  const FlagGroup enc(app, "Encoder for raw frames");
  enc.with_default("--codec", f.codec, R"(encoder for raw camera frames: mpeg4 (quarter-pel), h264 = libx264,
      mpeg2video, h263)")
      ->check(CLI::IsMember({"mpeg4", "h264", "libx264", "mpeg2video", "h263"}));
  enc.with_default("--quality", f.quality, R"(quantiser: 0 = codec default; mpeg4/mpeg2video/h263 qscale 1..31,
      libx264 crf)")
      ->check(CLI::Range(0, 51));
  enc.with_default("--gop", f.gop, "frames between I-frames (0 = one I-frame at the start only)")
      ->check(CLI::Range(0, 100000));
}

void print_live_setup(const std::string& tool, const mvnav::av::LiveSource& live) {
  fmt::print(stderr, "{}: {}\n", tool, live.description());
  for (const auto& line : live.control_report()) fmt::print(stderr, "{}: camera control {}\n", tool, line);
}

}  // namespace mvnav::tools
