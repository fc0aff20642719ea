// bench_av: speed of the av layer and the motion-vector log, measured side by side.
//
//   build/tests/bench/mvnav_bench_av VIDEO [REPEATS]
//
// Prints medians over REPEATS (default 5) runs of:
//  - decode + vector export with MvSource (1 thread), frames/s;
//  - the same file through `ffmpeg -threads 1 -flags2 +export_mvs -i VIDEO -f null -` when
//    an ffmpeg binary is on PATH (whole-process wall time, so it includes start-up);
//  - MvEncoder at 320x240 (encode + decode-back with export), ms/frame, mpeg4 and libx264;
//  - writing and reading the motion-vector log, vectors/s.
#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/mv_encoder.hpp"
#include "mvnav/av/mv_source.hpp"
#include "mvnav/mv_log.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

mvnav::GrayImage pattern_frame(int w, int h, double sx, double sy) {
  mvnav::GrayImage img(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double u = x + 0.5 - sx, v = y + 0.5 - sy;
      const double s = std::sin(0.31 * u + 0.17 * v) + std::sin(0.11 * u - 0.43 * v + 1.0) +
                       std::sin(0.23 * u + 0.29 * v + 2.0) + std::sin(0.71 * u + 0.05 * v + 0.5);
      img.at(x, y) = static_cast<std::uint8_t>(std::clamp(128.0 + 28.0 * s, 0.0, 255.0));
    }
  return img;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    fmt::print(stderr, "usage: {} VIDEO [REPEATS]\n", argv[0]);
    return 2;
  }
  mvnav::av::set_ffmpeg_log_quiet(true);
  const std::string video = argv[1];
  const int repeats = argc > 2 ? std::max(1, std::atoi(argv[2])) : 5;

  // 1. Decode and export, ours and ffmpeg's, interleaved so both see the same machine load.
  std::vector<double> ours, theirs;
  long long frames = 0, vectors = 0;
  const bool have_ffmpeg = std::system("command -v ffmpeg >/dev/null 2>&1") == 0;
  for (int r = 0; r < repeats; ++r) {
    auto t0 = Clock::now();
    auto src = mvnav::av::MvSource::open(video);
    mvnav::MotionField f;
    frames = vectors = 0;
    while (src.next(f)) {
      ++frames;
      vectors += static_cast<long long>(f.size());
    }
    ours.push_back(seconds_since(t0));
    if (have_ffmpeg) {
      const std::string cmd = fmt::format("ffmpeg -v error -threads 1 -flags2 +export_mvs -i '{}' -f null - ", video);
      t0 = Clock::now();
      if (std::system(cmd.c_str()) != 0) fmt::print(stderr, "ffmpeg failed\n");
      theirs.push_back(seconds_since(t0));
    }
  }
  fmt::print("decode+export {}: {} frames, {} vectors\n", video, frames, vectors);
  fmt::print("  MvSource (1 thread):        {:8.1f} frames/s (median of {})\n",
             static_cast<double>(frames) / median(ours), repeats);
  if (have_ffmpeg)
    fmt::print("  ffmpeg -threads 1 -f null:  {:8.1f} frames/s (whole process)   ratio ours/ffmpeg {:.2f}\n",
               static_cast<double>(frames) / median(theirs), median(theirs) / median(ours));

  // 2. Live path at 320x240: encode + decode with export, per frame.
  for (const std::string codec : {"mpeg4", "h264"}) {
    std::vector<mvnav::GrayImage> input;
    for (int i = 0; i < 100; ++i) input.push_back(pattern_frame(320, 240, 0.37 * i, 1.9 * i));
    std::vector<double> per_frame_ms;
    for (int r = 0; r < repeats; ++r) {
      mvnav::av::EncoderOptions o;
      o.codec = codec;
      mvnav::av::MvEncoder enc(o);
      const auto t0 = Clock::now();
      for (const auto& img : input) (void)enc.encode(img.view());
      per_frame_ms.push_back(1000.0 * seconds_since(t0) / static_cast<double>(input.size()));
    }
    fmt::print("MvEncoder {:>5} 320x240: {:6.3f} ms/frame (encode + decode with export; median of {})\n", codec,
               median(per_frame_ms), repeats);
  }

  // 3. The motion-vector log.
  std::mt19937 rng(1);
  std::vector<mvnav::MotionField> fields(200);
  long long n_vec = 0;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    fields[i].reset(static_cast<std::int64_t>(i), 0.1 * static_cast<double>(i), mvnav::PictureType::kP, 1280, 720);
    for (int j = 0; j < 3600; ++j) {
      mvnav::BlockVector v;
      v.dst_x = static_cast<std::int16_t>(8 + 16 * (j % 80));
      v.dst_y = static_cast<std::int16_t>(8 + 16 * (j / 80));
      v.motion_x = static_cast<std::int32_t>(rng() % 200) - 100;
      v.motion_y = static_cast<std::int32_t>(rng() % 200) - 100;
      v.motion_scale = 4;
      fields[i].add(v);
      ++n_vec;
    }
  }
  std::vector<double> wr, rd;
  std::string text;
  for (int r = 0; r < repeats; ++r) {
    std::ostringstream out;
    auto t0 = Clock::now();
    mvnav::MvLogWriter w(out);
    for (const auto& f : fields) w.write(f);
    wr.push_back(seconds_since(t0));
    text = out.str();
    std::istringstream in(text);
    t0 = Clock::now();
    mvnav::MvLogReader reader(in, "bench");
    mvnav::MotionField f;
    long long got = 0;
    while (reader.next(f)) got += static_cast<long long>(f.size());
    rd.push_back(seconds_since(t0));
    if (got != n_vec) fmt::print(stderr, "log lost vectors\n");
  }
  fmt::print("mv log ({} vectors, {:.1f} MB): write {:.2f} M vectors/s, read {:.2f} M vectors/s (median of {})\n",
             n_vec, static_cast<double>(text.size()) / 1e6, static_cast<double>(n_vec) / median(wr) / 1e6,
             static_cast<double>(n_vec) / median(rd) / 1e6, repeats);
  return 0;
}
