// bench_live: frames/s and per-frame latency of the live path (mvnav::av::LiveSource).
//
//   build/tests/bench/mvnav_bench_live [TMPDIR] [FRAMES]
//
// For 320x240 and 640x480 it writes two inputs of FRAMES (default 60) frames of moving
// noise at 10 fps (the thesis' rate) into TMPDIR (default /tmp): raw video (rawvideo yuv420p in .nut, what a
// camera's raw frames are after the demuxer) and H.264 (MvEncoder with libx264). Then:
//  - live (--realtime, 10 fps, queue 1, a consumer that only takes the field): latency
//    capture -> field ready and capture -> consumer, median and p95, ms; frames dropped;
//  - throughput (no pacing, queue 2): fields per second of the reader thread.
// Raw frames go through MvEncoder (mpeg4 quarter-pel); H.264 is decoded directly.
// There is no camera on the build machine: the paced file stands in for one (the reader,
// decoder/encoder and queue are the same code; V4L2 capture itself is not measured).
#include "test_media.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/live_source.hpp"
#include "mvnav/av/mv_encoder.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <string>
#include <vector>

namespace {

double pct(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

void write_h264(const std::string& path, int w, int h, int frames) {
  mvnav::av::EncoderOptions eo;
  eo.codec = "libx264";
  eo.width_px = w;
  eo.height_px = h;
  eo.frame_rate_hz = 10;  // as write_test_video's raw files
  eo.output_path = path;
  mvnav::av::MvEncoder enc(eo);
  std::vector<std::uint8_t> noise(static_cast<std::size_t>(w + 2 * frames) * static_cast<std::size_t>(h));
  std::uint32_t r = 7;
  for (auto& p : noise) p = static_cast<std::uint8_t>((r = r * 1664525u + 1013904223u) >> 24);
  mvnav::GrayImage img(w, h);
  for (int i = 0; i < frames; ++i) {
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) img.at(x, y) = noise[static_cast<std::size_t>(y * (w + 2 * frames) + x + 2 * i)];
    (void)enc.encode(img.view());
  }
  enc.finish();
}

void run(const std::string& label, const std::string& path) {
  {
    mvnav::av::LiveOptions o;
    o.realtime = true;
    mvnav::av::LiveSource live(path, o);
    std::vector<double> ready_ms, consumer_ms;
    mvnav::av::LiveFrame f;
    while (live.next(f)) {
      consumer_ms.push_back(f.latency_ms());
      ready_ms.push_back(f.pipeline_latency_ms());
    }
    const auto st = live.stats();
    fmt::print("{:<28} live 10 fps: capture->field median {:6.2f} ms p95 {:6.2f} ms | capture->consumer median {:6.2f} "
               "ms p95 {:6.2f} ms | {} frames, {} dropped\n",
               label, pct(ready_ms, 0.5), pct(ready_ms, 0.95), pct(consumer_ms, 0.5), pct(consumer_ms, 0.95),
               st.frames_captured, st.frames_dropped);
  }
  {
    mvnav::av::LiveOptions o;
    o.queue_frames = 2;
    const auto t0 = std::chrono::steady_clock::now();
    mvnav::av::LiveSource live(path, o);
    mvnav::av::LiveFrame f;
    while (live.next(f)) {
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    fmt::print("{:<28} throughput: {:7.1f} frames/s ({:.2f} ms/frame, open included)\n", label,
               static_cast<double>(live.stats().frames_captured) / s, 1000.0 * s / static_cast<double>(live.stats().frames_captured));
  }
}

}  // namespace

int main(int argc, char** argv) {
  mvnav::av::set_ffmpeg_log_quiet(true);
  const std::string dir = argc > 1 ? argv[1] : "/tmp";
  const int frames = argc > 2 ? std::atoi(argv[2]) : 60;
  try {
    for (const auto& [w, h] : {std::pair{320, 240}, std::pair{640, 480}}) {
      const std::string raw = fmt::format("{}/bench_live_{}x{}_raw.nut", dir, w, h);
      const std::string h264 = fmt::format("{}/bench_live_{}x{}_h264.mp4", dir, w, h);
      mvnav::testing::write_test_video(raw, "rawvideo", w, h, frames);
      write_h264(h264, w, h, frames);
      run(fmt::format("{}x{} raw -> mpeg4 encoder", w, h), raw);
      run(fmt::format("{}x{} h264 decoded directly", w, h), h264);
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "bench_live: {}\n", e.what());
    return 1;
  }
  return 0;
}
