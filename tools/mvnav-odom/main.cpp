// mvnav-odom: offline analysis of a recorded video or motion-vector log.
// This version reads motion fields and writes the motion-vector log (--dump-mvs);
// the odometry itself comes with the VOdometry issue.
#include "cli_common.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/mv_source.hpp"
#include "mvnav/error.hpp"
#include "mvnav/mv_log.hpp"
#include "mvnav/version.hpp"
#include "field_input.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>

namespace {

struct Options {
  std::string input;
  std::string dump_mvs;
  int threads = 1;
};

int run(const Options& opt) {
  mvnav::tools::FieldInput input(opt.input, opt.threads);
  mvnav::tools::OutputFile dump(opt.dump_mvs);
  std::optional<mvnav::MvLogWriter> writer;
  if (dump.active()) writer.emplace(dump.stream());

  mvnav::tools::ProgressLine progress(mvnav::tools::stderr_is_terminal());
  mvnav::MotionField field;
  long long frames = 0;
  long long vectors = 0;
  long long intra = 0;
  const auto t0 = std::chrono::steady_clock::now();
  while (input.next(field)) {
    ++frames;
    vectors += static_cast<long long>(field.size());
    if (field.empty()) ++intra;
    if (writer) writer->write(field);
    const auto p = input.progress();
    progress.update(p.frames_done, p.frames_total ? *p.frames_total : -1);
  }
  progress.finish();
  dump.commit();
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  fmt::print(stderr, "{}: {} frames ({} without vectors), {} vectors, {} {}x{}, {:.0f} frames/s{}\n", opt.input, frames,
             intra, vectors, input.description(), input.width_px(), input.height_px(),
             secs > 0 ? static_cast<double>(frames) / secs : 0.0,
             dump.active() ? fmt::format("; motion-vector log written to {}", opt.dump_mvs) : std::string());
  return mvnav::tools::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  mvnav::av::set_ffmpeg_log_quiet(true);
  CLI::App app{"mvnav-odom: visual odometry from the motion vectors of a recorded video.\n"
               "INPUT is a video (any file or URL FFmpeg opens whose codec exports motion vectors:\n"
               "h264, mpeg4, mpeg1/2video, h263) or a motion-vector log written by --dump-mvs.",
               "mvnav-odom"};
  app.set_version_flag("--version", MVNAV_VERSION_STRING);
  Options opt;
  app.add_option("INPUT", opt.input, "video file, URL or motion-vector log (.csv)")->required();
  app.add_option("--dump-mvs", opt.dump_mvs,
                 "write every frame's motion vectors to this CSV log ('-' = stdout); format: see mv_log.hpp");
  app.add_option("--threads", opt.threads, "decoder slice threads (1 = single-threaded)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  return mvnav::tools::run_tool(app, argc, argv, [&] { return run(opt); });
}
