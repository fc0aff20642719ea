// libFuzzer target: a --config setup file (any bytes) read the way the tools read it: CLI11's
// TOML reader on an App carrying the tools' shared flags (tools/common), then every flag
// struct turned into its validated library parameters. A bad file must end in CLI::ParseError
// or mvnav::Error (exit code 2 or 3 in a tool); anything else escapes and libFuzzer reports it
// (a tool would exit 70, "internal error").
#include "camera_options.hpp"
#include "live_options.hpp"
#include "odometry_options.hpp"
#include "precipice_options.hpp"
#include "snapshot_options.hpp"

#include "mvnav/error.hpp"
#include "mvnav/reference_interval.hpp"

#include <CLI/CLI.hpp>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>

namespace {

// CLI11 reads a setup only from a file name, as the tools give it: one file per process
// (in memory when /dev/shm exists: a disk file's truncate costs more than the parse),
// removed at exit.
struct SetupFile {
  std::string path = std::string(access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp") + "/mvnav_fuzz_setup_" +
                     std::to_string(getpid()) + ".toml";
  ~SetupFile() { std::remove(path.c_str()); }
};

const std::string& setup_path() {
  static const SetupFile file;
  return file.path;
}

struct Flags {
  std::string input;
  std::string output = "-";
  bool stop_on_panic = false;
  int threads = 1;
  mvnav::tools::CameraFlags camera;
  mvnav::tools::OdometryFlags odometry;
  mvnav::tools::ReferenceIntervalFlags interval;
  mvnav::tools::PrecipiceFlags precipice;
  mvnav::tools::LiveFlags live;
  mvnav::tools::SnapshotFlags snapshots;
};

// The App is built once (building it costs several times the parse) and parsed again for
// every input, as CLI11 allows: parse() clears the previous results, and the bound flags are
// reset to their defaults first.
struct Harness {
  Flags f;
  CLI::App app{"fuzz", "mvnav-fuzz"};

  Harness() {
    app.set_config("--config", "", "setup file");
    app.allow_config_extras(false);  // as the tools: a misspelt key is an error
    app.add_option("INPUT", f.input)->required();
    app.add_option("-o,--output", f.output);
    app.add_flag("--stop-on-panic", f.stop_on_panic);
    app.add_option("--threads", f.threads)->check(CLI::Range(1, 64));
    mvnav::tools::add_camera_flags(app, f.camera);
    mvnav::tools::add_odometry_flags(app, f.odometry);
    mvnav::tools::add_reference_interval_flags(app, f.interval);
    mvnav::tools::add_precipice_flags(app, f.precipice);
    mvnav::tools::add_live_flags(app, f.live);
    mvnav::tools::add_snapshot_flags(app, f.snapshots, "Pictures");
  }
};

void parse_and_apply(const std::string& path) {
  static Harness h;
  Flags& f = h.f;
  f = Flags{};
  const char* argv[] = {"mvnav-fuzz", "run.mp4", "--config", path.c_str()};
  h.app.parse(4, argv);

  (void)f.odometry.to_params();
  (void)f.camera.to_setup(320, 240);
  (void)f.interval.fixed_interval();
  if (f.interval.automatic()) mvnav::ReferenceIntervalParams{.max_interval = f.interval.max_interval}.validate();
  (void)f.precipice.to_params();
  (void)f.live.to_options();
  mvnav::tools::check_snapshot_flags(f.snapshots);
  (void)mvnav::tools::snapshot_path(f.snapshots, f.input, 7);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = setup_path();
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    parse_and_apply(path);
  } catch (const CLI::ParseError&) {
  } catch (const mvnav::Error&) {
  }
  return 0;
}
