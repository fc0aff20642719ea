// mvnav-calibrate: the camera mount from a straight drive of known length (height, pitch,
// roll, mount yaw) and a turn in place (the rotation centre); writes a setup file every tool
// reads with --config. Flags, reading and printing only; the calibration is
// mvnav/mount_calibration.hpp.
#include "camera_options.hpp"
#include "cli_common.hpp"
#include "field_input.hpp"
#include "setup_file.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/calibration_drive.hpp"
#include "mvnav/error.hpp"
#include "mvnav/mount_calibration.hpp"
#include "mvnav/vector_refine.hpp"
#include "mvnav/version.hpp"

#include <fmt/format.h>

#include <filesystem>
#include <optional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

namespace {

using mvnav::rad_to_deg;

struct Options {
  std::string straight;
  std::string turn;
  std::string output;
  double distance_cm = 0.0;
  int threads = 1;
  /// More Lucas-Kanade steps than mvnav-odom's default: from a few px off (a turn seeded by the
  /// guessed rotation centre) 2 steps leave the measurement pulled toward the seed (a 6 cm
  /// wrong centre: the centre found 2.8 mm off, the turn 0.45 deg short); 8 converge.
  int refine_iterations = 8;
  mvnav::tools::CameraFlags camera;
};

/// One drive as read (mvnav/calibration_drive.hpp).
struct Drive {
  std::string path;
  std::string description;  ///< "mpeg4 video 320x240"
  std::vector<mvnav::MotionField> fields;
};

/// `seed`: the camera whose predictions seed the measurement (CalibrationDrive); none: the flags' setup.
Drive read_drive(const std::string& path, const Options& opt, std::optional<mvnav::CameraSetup> seed = std::nullopt) {
  mvnav::tools::FieldInput input(path, opt.threads);
  mvnav::RefineParams refine;
  refine.iterations = opt.refine_iterations;
  refine.merge_partitions = false;  // each partition's own position counts in the mount's fit
  mvnav::CalibrationDrive drive([&opt](int w, int h) { return opt.camera.to_setup(w, h); }, refine, path,
                                std::move(seed));
  mvnav::GrayImage luma;
  mvnav::MotionField raw;
  mvnav::tools::ProgressLine progress(mvnav::tools::stderr_is_terminal());
  while (input.next(raw, input.is_video() ? &luma : nullptr)) {
    drive.push(raw, input.is_video() ? &luma : nullptr);
    const auto p = input.progress();
    progress.update(p.frames_done, p.frames_total ? *p.frames_total : -1);
  }
  progress.finish();
  Drive d{path, {}, drive.fields()};
  d.description = fmt::format("{} {}x{}", input.description(), drive.setup().width_px, drive.setup().height_px);
  return d;
}

void print_mount(const Drive& d, const mvnav::MountEstimate& e) {
  fmt::print(stderr, "mvnav-calibrate: straight drive '{}': {} frames ({}), {} measured, {} moving, {} vectors\n",
             d.path, e.frames, d.description, e.frames_used, e.moving_frames, e.vectors);
  if (e.status == mvnav::CalibrationStatus::kOk || e.status == mvnav::CalibrationStatus::kNotStraight)
    fmt::print(stderr,
               "mvnav-calibrate: height {:.2f} ± {:.2f} cm, pitch {:.2f} ± {:.2f} deg, roll {:.2f} ± {:.2f} deg, "
               "yaw {:.2f} ± {:.2f} deg; residual {:.3f} px RMS over {} frames ({} of {} vectors inliers); heading "
               "change {:.3f} deg, {:.2f} cm off the straight line\n",
               e.setup.height_m * 100, e.sigma.height_m * 100, rad_to_deg(e.setup.pitch_rad()),
               rad_to_deg(e.sigma.pitch_rad), rad_to_deg(e.setup.roll_rad), rad_to_deg(e.sigma.roll_rad),
               rad_to_deg(e.setup.yaw_rad), rad_to_deg(e.sigma.yaw_rad), e.rms_px, e.frames_used, e.inliers,
               e.vectors, rad_to_deg(e.heading_change_rad), e.lateral_deviation_m * 100);
}

void print_centre(const Drive& d, const mvnav::CentreEstimate& e) {
  fmt::print(stderr, "mvnav-calibrate: turn '{}': {} frames ({}), {} measured, {} vectors\n", d.path, e.frames,
             d.description, e.frames_used, e.vectors);
  if (e.status == mvnav::CalibrationStatus::kOk || e.status == mvnav::CalibrationStatus::kNotInPlace)
    fmt::print(stderr,
               "mvnav-calibrate: rotation centre: offset {:.2f} ± {:.2f} cm, lateral offset {:.2f} ± {:.2f} cm; turn "
               "{:.1f} deg, centre drift {:.2f} cm; residual {:.3f} px RMS over {} frames ({} of {} vectors inliers)\n",
               e.setup.offset_m * 100, e.offset_sigma_m * 100, e.setup.lateral_offset_m * 100,
               e.lateral_offset_sigma_m * 100, rad_to_deg(e.turn_rad), e.centre_drift_m * 100, e.rms_px,
               e.frames_used, e.inliers, e.vectors);
}

/// A TOML string: literal ('...') unless the text holds a quote or a control character.
std::string toml_string(const std::string& s) {
  if (s.find_first_of("'\n\r") == std::string::npos) return "'" + s + "'";
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n' || c == '\r') continue;
    out += c;
  }
  return out + "\"";
}

/// The setup file: the flag names with the calibrated values, the lens copied from the start.
void write_setup(std::ostream& os, const CLI::App& app, const Options& opt, const mvnav::MountCalibration& cal,
                 const Drive& straight) {
  const mvnav::MountEstimate& m = cal.mount;
  const mvnav::CameraSetup& s = cal.setup;
  const CLI::Option* config = app.get_config_ptr();
  const bool has_config = config != nullptr && !config->results().empty();
  os << fmt::format("# Camera setup calibrated by mvnav-calibrate {}.\n", MVNAV_VERSION_STRING);
  os << fmt::format("# Straight drive '{}' of {:.1f} cm: {} frames, residual {:.3f} px RMS.\n", straight.path,
                    opt.distance_cm, m.frames_used, m.rms_px);
  os << fmt::format("# 1 sigma: height {:.2f} cm, pitch {:.3f} deg, roll {:.3f} deg, yaw {:.3f} deg.\n",
                    m.sigma.height_m * 100, rad_to_deg(m.sigma.pitch_rad), rad_to_deg(m.sigma.roll_rad),
                    rad_to_deg(m.sigma.yaw_rad));
  if (cal.centre)
    os << fmt::format("# Turn in place '{}' of {:.1f} deg: offsets 1 sigma {:.2f} cm, {:.2f} cm.\n", opt.turn,
                      rad_to_deg(cal.centre->turn_rad), cal.centre->offset_sigma_m * 100,
                      cal.centre->lateral_offset_sigma_m * 100);
  else
    os << "# No turn given: offset-cm and lateral-offset-cm are the starting setup's, not calibrated.\n";
  os << fmt::format("# Starting guess: {}.\n", has_config ? "--config '" + config->results().back() + "'"
                                                          : std::string("the default setup and flags"));
  os << "# Use: mvnav-odom --config THIS_FILE VIDEO (every mvnav tool's --config reads it).\n";
  os << fmt::format("height-cm = {:.4f}\n", s.height_m * 100);
  os << fmt::format("pitch-deg = {:.4f}\n", rad_to_deg(s.pitch_rad()));
  os << fmt::format("roll-deg = {:.4f}\n", rad_to_deg(s.roll_rad));
  os << fmt::format("yaw-deg = {:.4f}\n", rad_to_deg(s.yaw_rad));
  os << fmt::format("offset-cm = {:.4f}\n", s.offset_m * 100);
  os << fmt::format("lateral-offset-cm = {:.4f}\n", s.lateral_offset_m * 100);
  // The lens as it was given: a calibration file (which excludes the view angles), else the angles.
  if (!opt.camera.camera_info.empty()) {
    // Absolute, so that the file works from any directory.
    os << fmt::format("camera-info = {}\n",
                      toml_string(std::filesystem::absolute(opt.camera.camera_info).lexically_normal().string()));
  } else {
    os << fmt::format("hfov-deg = {}\n", opt.camera.hfov_deg);
    os << fmt::format("vfov-deg = {}\n", opt.camera.vfov_deg);
  }
}

int run(const CLI::App& app, const Options& opt) {
  opt.camera.validate();  // flag and lens-file errors before any input is read
  // Opened first so that an unwritable path fails at once; written only once calibrated.
  mvnav::tools::OutputFile out(opt.output);
  const Drive straight = read_drive(opt.straight, opt);
  const mvnav::MotionField& first = straight.fields.front();
  const mvnav::CameraSetup initial = opt.camera.to_setup(first.width_px(), first.height_px());
  const double distance_m = opt.distance_cm / 100.0;
  std::optional<Drive> turn;
  if (!opt.turn.empty()) {
    // The turn is measured with the straight drive's mount (when it has one) seeding the flow.
    const mvnav::MountEstimate mount = mvnav::calibrate_mount_straight(straight.fields, initial, distance_m);
    turn = read_drive(opt.turn, opt,
                      mount.status == mvnav::CalibrationStatus::kOk ? std::optional(mount.setup) : std::nullopt);
    if (turn->fields.front().width_px() != first.width_px() || turn->fields.front().height_px() != first.height_px())
      throw mvnav::FormatError(fmt::format("'{}' is {}, the straight drive '{}' {}: the same camera must film both",
                                           turn->path, turn->description, straight.path, straight.description));
  }
  const std::vector<mvnav::MotionField> none;
  const mvnav::MountCalibration cal =
      mvnav::calibrate_mount(straight.fields, turn ? turn->fields : none, initial, distance_m);
  print_mount(straight, cal.mount);
  if (cal.mount.status != mvnav::CalibrationStatus::kOk)
    throw mvnav::FormatError(
        fmt::format("'{}': cannot calibrate the mount from this drive: {}", straight.path, cal.mount.detail));
  if (cal.centre) {
    print_centre(*turn, *cal.centre);
    if (cal.centre->status != mvnav::CalibrationStatus::kOk)
      throw mvnav::FormatError(
          fmt::format("'{}': cannot find the rotation centre from this turn: {}", turn->path, cal.centre->detail));
  }
  write_setup(out.stream(), app, opt, cal, straight);
  out.commit();
  if (out.active() && opt.output != "-") fmt::print(stderr, "mvnav-calibrate: wrote '{}'\n", opt.output);
  return mvnav::tools::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  constexpr const char* kHelp = R"(mvnav-calibrate: the camera mount from two drives over a flat floor.
From a straight drive of known length (--straight, --distance-cm): the camera's height, pitch, roll and mount yaw; from a turn in place (--turn, any angle): the rotation centre, i.e. the camera's forward and lateral offset. Each estimate is printed with its uncertainty (1 sigma) and the fit's residual; -o writes them as a setup file every mvnav tool reads with --config.
The camera flags (or --config) are the starting guess and give the lens. A drive that cannot determine the mount (too short, not straight, turning while driving) is refused, saying why.
Example: mvnav-calibrate --straight fwd.mp4 --distance-cm 100 --turn turn.mp4 -o setup.toml)";
  mvnav::tools::ToolApp tool(
      {"mvnav-calibrate", kHelp, "starting setup file (TOML: key = value per flag, e.g. height-cm = 31)"});
  CLI::App& app = tool.app();
  Options opt;
  app.add_option("--straight", opt.straight,
                 "video or motion-vector log of a straight drive over the floor (constant heading)")
      ->required();
  app.add_option("--distance-cm", opt.distance_cm, "distance driven in the straight drive, start to end, cm")
      ->required()
      ->check(CLI::PositiveNumber);
  app.add_option("--turn", opt.turn, "video or motion-vector log of a turn in place (any angle, 30 degrees or more)");
  app.add_option("-o,--output", opt.output,
                 "setup file to write ('-' = stdout); written only when the calibration succeeds");
  mvnav::tools::add_refine_flag(app, opt.refine_iterations,
                                "; more than mvnav-odom's default, so the measurement converges whatever the "
                                "starting guess)");
  mvnav::tools::add_threads_flag(app, opt.threads);
  mvnav::tools::add_camera_flags(app, opt.camera);
  return tool.run(argc, argv, [&] { return run(app, opt); });
}
