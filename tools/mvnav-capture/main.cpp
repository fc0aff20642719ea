// mvnav-capture: records a camera (or a URL / file) to a video encoded for clean motion
// fields plus its motion-vector log, for later offline analysis (the thesis' SAVE function).
// Flags, wiring and printing; the recording is mvnav::av::record over a LiveSource.
#include "cli_common.hpp"
#include "field_input.hpp"
#include "interrupt.hpp"
#include "live_options.hpp"
#include "setup_file.hpp"

#include "mvnav/av/live_source.hpp"
#include "mvnav/av/record.hpp"
#include "mvnav/error.hpp"
#include "mvnav/mv_log.hpp"

#include <fmt/format.h>

#include <chrono>
#include <filesystem>
#include <optional>

namespace {

struct Options {
  std::string input;
  std::string output;
  std::string mv_log;
  double seconds = 0.0;
  std::int64_t frames = 0;
  mvnav::tools::LiveFlags live;
};

int run(const Options& opt) {
  if (!(opt.seconds >= 0.0)) throw mvnav::ConfigError(fmt::format("--seconds {}: expected a duration >= 0 s", opt.seconds));
  if (opt.output == "-") throw mvnav::ConfigError("-o -: the video cannot go to stdout; give a file name");
  {
    std::error_code ec;
    const auto dir = std::filesystem::path(opt.output).parent_path();
    if (!dir.empty() && !std::filesystem::is_directory(dir, ec))
      throw mvnav::tools::OutputError(fmt::format("-o '{}': directory '{}' does not exist", opt.output, dir.string()));
  }
  mvnav::av::LiveOptions lo = opt.live.to_options();
  lo.force_reencode = true;  // the recording is always encoded for motion fields
  lo.encoder.output_path = opt.output;
  lo.max_frames = opt.frames;
  lo.queue_frames = 2;  // the log writer is fast; keep every frame it can get
  mvnav::tools::OutputFile log_file(opt.mv_log);
  std::optional<mvnav::MvLogWriter> log;
  if (log_file.active()) log.emplace(log_file.stream());
  mvnav::tools::install_interrupt_handlers();
  lo.interrupt = mvnav::tools::interrupt_flag();

  mvnav::av::LiveSource live(opt.input, lo);
  mvnav::tools::print_live_setup("mvnav-capture", live);
  const bool tty = mvnav::tools::stderr_is_terminal();
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  auto last_status = t0;
  const auto status = [&](const char* end) {
    const auto st = live.stats();
    const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
    fmt::print(stderr, "{}mvnav-capture: {} frames, {:.1f} frames/s, {} dropped, {:.1f} s{}", tty ? "\r" : "",
               st.frames_captured, secs > 0 ? static_cast<double>(st.frames_captured) / secs : 0.0, st.frames_dropped,
               secs, end);
  };
  const mvnav::av::RecordResult rec =
      mvnav::av::record(live, {opt.seconds, mvnav::tools::interrupt_flag()}, [&](const mvnav::av::LiveFrame& frame) {
        if (log) log->write(frame.field);
        const auto now = Clock::now();
        if (now - last_status > (tty ? std::chrono::milliseconds(250) : std::chrono::milliseconds(10000))) {
          status(tty ? "   " : "\n");
          last_status = now;
        }
      });
  log_file.commit();
  status("\n");
  if (mvnav::tools::interrupted()) fmt::print(stderr, "mvnav-capture: interrupted; '{}' is complete\n", opt.output);
  if (!rec.lost.empty())
    throw mvnav::av::StreamLost(fmt::format("{} (the {} frames recorded before are in '{}')", rec.lost,
                                            live.stats().frames_captured, opt.output));
  return mvnav::tools::kExitOk;
}

void add_flags(CLI::App& app, Options& opt) {
  app.add_option("INPUT", opt.input, "camera device (/dev/video0), FFmpeg URL, or video file")->required();
  app.add_option("-o,--output", opt.output, "recorded video (container from the extension: .mp4, .mkv, .avi, .ts)")
      ->required();
  app.add_option("--mv-log", opt.mv_log, "also write the motion vectors of every frame delivered (mv_log.hpp format; "
                                         "'-' = stdout)");
  app.add_option("--seconds", opt.seconds, "stop after this much stream time, s (0 = until the end or Ctrl-C)")
      ->capture_default_str();
  app.add_option("--frames", opt.frames, "stop after this many frames (0 = no limit)")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  mvnav::tools::add_live_flags(app, opt.live);
}

constexpr const char* kHelp = R"(mvnav-capture: records a camera to a video encoded for clean motion fields (P-frames only, one
reference, quarter-pel mpeg4 by default) plus its motion-vector log, for offline analysis
with mvnav-odom / mvnav-cliff. INPUT is a V4L2 camera (/dev/videoN), any FFmpeg URL, or a file
(--realtime paces it like a camera). Camera auto exposure, gain and white balance are switched
off (reported). Frames/s and dropped frames are shown while it runs. Ctrl-C (SIGINT/SIGTERM)
stops it with a complete file. Output files appear under their name only when complete.
Exit codes: 0 ok (also after Ctrl-C), 2 usage, 3 input (missing/busy camera, unsupported
format, nothing from a FIFO within --open-timeout-s, stream lost mid-run: what was recorded
before is kept), 4 output, 70 internal, 130/143 SIGINT/SIGTERM before the recording started.)";

}  // namespace

int main(int argc, char** argv) {
  mvnav::tools::ToolApp tool({"mvnav-capture", kHelp, "setup file (TOML: key = value per flag, e.g. size = \"640x480\")"});
  Options opt;
  add_flags(tool.app(), opt);
  return tool.run(argc, argv, [&] { return run(opt); });
}
