// mvnav-cliff: live precipice detection. Camera / URL / file -> motion fields
// (mvnav::av::LiveSource) -> odometry class (VOdometryEstimator) -> PrecipiceDetector,
// one CSV row per frame. Parsing and wiring only.
#include "camera_options.hpp"
#include "cli_common.hpp"
#include "cliff_pictures.hpp"
#include "field_input.hpp"
#include "live_options.hpp"
#include "odometry_options.hpp"
#include "precipice_options.hpp"
#include "robot_link.hpp"
#include "setup_file.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/live_source.hpp"
#include "mvnav/error.hpp"
#include "mvnav/precipice.hpp"
#include "mvnav/version.hpp"
#include "mvnav/vodometry.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <csignal>
#include <optional>
#include <vector>

namespace {

constexpr int kExitPanic = 10;  ///< --stop-on-panic: stopped at the first PANIC
volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void on_signal(int) { g_interrupted = 1; }

struct Options {
  std::string input;
  std::string output = "-";
  bool stop_on_panic = false;
  mvnav::tools::CameraFlags camera;
  /// The precipice detector judges the thesis classifier's FORWARD frames: thesis by default
  /// here (mvnav-odom's default is planar).
  mvnav::tools::OdometryFlags odometry{.method = "thesis"};
  mvnav::tools::PrecipiceFlags precipice;
  mvnav::tools::LiveFlags live;
  mvnav::tools::RobotFlags robot;
  mvnav::tools::CliffPictureFlags pictures;  // --overlay, --snapshot: cliff_pictures.hpp
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

int run(const Options& opt) {
  if (opt.odometry.method != "thesis")
    throw mvnav::ConfigError(fmt::format("--method {}: mvnav-cliff needs the thesis classifier (it judges FORWARD "
                                         "frames); use --method thesis", opt.odometry.method));
  const mvnav::VOdometryParams vparams = opt.odometry.to_params();
  const mvnav::PrecipiceParams pparams = opt.precipice.to_params();
  (void)opt.camera.to_setup(320, 240);  // flag errors before anything is opened
  if (!opt.robot.enabled() && (opt.robot.drive_cm_s > 0.0 || !opt.robot.wheel_log.empty()))
    throw mvnav::ConfigError("--drive-cm-s and --wheel-log need --pioneer DEV");
  mvnav::av::LiveOptions lo = opt.live.to_options();
  lo.copy_luma = opt.pictures.any();
  mvnav::tools::CliffPictures pictures(opt.pictures, opt.input);
  mvnav::tools::OutputFile out(opt.output);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  mvnav::av::LiveSource live(opt.input, lo);
  mvnav::tools::print_live_setup("mvnav-cliff", live);
  mvnav::VOdometryEstimator vo(opt.camera.to_setup(live.width_px(), live.height_px()), vparams);
  mvnav::PrecipiceDetector detector(vo.lut(), pparams);
  const double near_view_m = vo.lut().geometry().bottom_distance_m;  // nearest floor in view (camera foot point)
  mvnav::VOdometry visual(vo.lut().setup(), vparams);  // accumulated visual odometry (--wheel-log)
  mvnav::StepDebug debug;  // the vectors' votes, for the pictures
  pictures.start(vo.lut().setup(), detector.layout(), vparams.eval_top_fraction, live.frame_rate_hz());
  mvnav::tools::OutputFile wheel_log(opt.robot.wheel_log);
  if (wheel_log.active()) mvnav::tools::write_wheel_log_header(wheel_log.stream());
  std::optional<mvnav::tools::RobotLink> robot;
  if (opt.robot.enabled()) {
    robot.emplace(opt.robot);
    fmt::print(stderr, "mvnav-cliff: robot {}{}\n", robot->describe(),
               opt.robot.drive_cm_s > 0.0 ? fmt::format(", driving forward at {} cm/s once frames arrive",
                                                        opt.robot.drive_cm_s)
                                          : std::string(", not driven (stopped on PANIC)"));
  }
  std::ostream& os = out.stream();
  os << "frame,time_s,motion,watching,warning,panic,state,latency_ms\n";
  const bool tty = mvnav::tools::stderr_is_terminal();
  std::vector<double> latencies;
  std::int64_t frames = 0, panics = 0, first_panic = -1;
  mvnav::av::LiveFrame frame;
  const auto summary = [&] {
    const auto st = live.stats();
    fmt::print(stderr, "{}mvnav-cliff: {} frames, {} PANIC{}, latency capture->decision median {:.1f} ms, p95 {:.1f} ms, "
               "max {:.1f} ms, {} dropped\n", tty && frames > 0 ? "\n" : "", frames, panics,
               first_panic >= 0 ? fmt::format(" (first at frame {})", first_panic) : "", percentile(latencies, 0.5),
               percentile(latencies, 0.95), percentile(latencies, 1.0), st.frames_dropped);
  };
  while (!g_interrupted) {
    try {
      if (!live.next(frame)) break;
    } catch (const mvnav::Error&) {
      // Lost mid-run: stop the robot, the last row says PANIC, then the error and a non-zero exit.
      if (robot) robot->panic_stop(near_view_m);
      const auto& last = detector.last_report();
      os << fmt::format("{},{:.6f},LOST,{:d},{:d},1,PANIC,{:.3f}\n", frames > 0 ? frame.field.frame_index() + 1 : 0,
                        frames > 0 ? frame.field.time_s() : 0.0, last.watching, last.warning,
                        frames > 0 ? frame.latency_ms() : 0.0);
      out.commit();
      summary();
      pictures.finish_quietly();
      if (pictures.active()) fmt::print(stderr, "mvnav-cliff: {}\n", pictures.summary());
      fmt::print(stderr, "mvnav-cliff: PANIC: the input was lost mid-run\n");
      throw;
    }
    const mvnav::OdometryStep step = vo.estimate(frame.field, pictures.active() ? &debug : nullptr);
    if (robot) robot->service();  // keep-alive, wheel odometry; throws if the link is lost
    mvnav::PrecipiceContext ctx;
    ctx.commanded_forward = opt.precipice.commanded_forward || (robot && robot->commanded_forward());
    ctx.frame_age_s = frame.latency_ms() / 1000.0;
    const mvnav::PrecipiceReport& r = detector.update(frame.field, step, ctx);
    if (robot) {
      if (r.panic && robot->panic_stop(near_view_m))  // within the frame that raised PANIC
        fmt::print(stderr, "mvnav-cliff: E_STOP sent (STOP could not brake in time from {:.0f} cm/s)\n",
                   robot->state().vel_m_s * 100.0);
      else if (frames == 0 && r.state != mvnav::CliffState::kPanic) robot->start_driving();
    }
    const double latency_ms = frame.latency_ms();  // capture -> decision
    latencies.push_back(latency_ms);
    ++frames;
    if (r.panic) {
      ++panics;
      if (first_panic < 0) first_panic = frame.field.frame_index();
    }
    visual.apply(step);
    if (wheel_log.active() && robot)
      mvnav::tools::write_wheel_log_row(wheel_log.stream(), frame.field.frame_index(), frame.field.time_s(),
                                        visual.distance_m(), visual.turn_rad(), robot->state(), robot->commanded_forward());
    os << fmt::format("{},{:.6f},{},{:d},{:d},{:d},{},{:.3f}\n", frame.field.frame_index(), frame.field.time_s(),
                      mvnav::to_string(step.motion), r.watching, r.warning, r.panic, mvnav::to_string(r.state),
                      latency_ms);
    if (tty)
      fmt::print(stderr, "\rframe {:6d} {:8} {:8} {:>15} {:6.1f} ms {:4d} dropped ", frame.field.frame_index(),
                 mvnav::to_string(step.motion), mvnav::to_string(r.state),
                 r.panic ? mvnav::to_string(r.reason) : std::string_view{}, latency_ms, frame.dropped_total);
    pictures.offer(frame, step, &debug.classification, r, visual);  // after the decision; never blocks
    if (r.panic && opt.stop_on_panic) {
      live.stop();
      out.commit();
      if (wheel_log.active()) wheel_log.commit();
      summary();
      pictures.finish_quietly();
      if (pictures.active()) fmt::print(stderr, "mvnav-cliff: {}\n", pictures.summary());
      fmt::print(stderr, "mvnav-cliff: PANIC at frame {} ({:.3f} s, {}): stopping (exit {})\n",
                 frame.field.frame_index(), frame.field.time_s(), mvnav::to_string(r.reason), kExitPanic);
      return kExitPanic;
    }
  }
  out.commit();
  if (wheel_log.active()) wheel_log.commit();
  summary();
  if (frames == 0) throw mvnav::FormatError(fmt::format("'{}' delivered no frames", opt.input));
  pictures.finish();  // throws when a picture could not be written or a snapshot frame was missing
  if (pictures.active()) fmt::print(stderr, "mvnav-cliff: {}\n", pictures.summary());
  return mvnav::tools::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  mvnav::av::set_ffmpeg_log_quiet(true);
  CLI::App app{"mvnav-cliff: live precipice (floor edge) detection from encoder motion vectors.\n"
               "INPUT is a V4L2 camera (/dev/videoN), any FFmpeg URL, or a video file (--realtime paces it like a\n"
               "camera). Raw camera frames are re-encoded for their vectors; H.264 is decoded directly.\n"
               "Per-frame CSV on stdout or -o: frame,time_s,motion,watching,warning,panic,state,latency_ms\n"
               "(state CLEAR/WATCHING/WARNING/PANIC; latency = frame capture -> decision, ms). A one-line live\n"
               "status on stderr when it is a terminal. Same setup file and camera/odometry flags as mvnav-odom.\n"
               "Exit codes: 0 the input ended (no --stop-on-panic, or no PANIC), 10 --stop-on-panic stopped at the\n"
               "first PANIC, 2 usage, 3 input: missing/busy camera, unsupported format, or the input lost mid-run\n"
               "(its last CSV row is motion LOST, state PANIC), 4 output, 70 internal.\n"
               "With --pioneer DEV the robot drives forward at --drive-cm-s once frames arrive and is stopped within\n"
               "the frame that raises PANIC (it then stays stopped); it is also stopped on Ctrl-C, at the end of the\n"
               "input and on any error.",
               "mvnav-cliff"};
  app.set_version_flag("--version", MVNAV_VERSION_STRING);
  mvnav::tools::add_config_flag(app, "setup file (TOML: key = value per flag, e.g. height-cm = 31)");
  Options opt;
  app.add_option("INPUT", opt.input, "camera device (/dev/video0), FFmpeg URL, or video file")->required();
  app.add_option("-o,--output", opt.output, "per-frame CSV file ('-' = stdout)")->capture_default_str();
  app.add_flag("--stop-on-panic", opt.stop_on_panic, "exit with code 10 at the first PANIC (after writing its row)");
  mvnav::tools::add_camera_flags(app, opt.camera);
  mvnav::tools::add_odometry_flags(app, opt.odometry);
  mvnav::tools::add_precipice_flags(app, opt.precipice);
  mvnav::tools::add_live_flags(app, opt.live);
  mvnav::tools::add_robot_flags(app, opt.robot);
  mvnav::tools::add_cliff_picture_flags(app, opt.pictures);
  return mvnav::tools::run_tool(app, argc, argv, [&] { return run(opt); });
}
