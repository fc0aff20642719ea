#pragma once
/// @file live_options.hpp  Flags of the live input (mvnav::av::LiveSource) shared by
/// mvnav-cliff and mvnav-capture; settable in the --config setup file.
#include "mvnav/av/live_source.hpp"

#include <CLI/CLI.hpp>

#include <string>

namespace mvnav::tools {

struct LiveFlags {
  bool realtime = false;
  std::string size;          ///< "WxH" or empty (camera default)
  double fps = 0.0;          ///< 0 = camera default
  std::string pixel_format;  ///< camera pixel format / codec, empty = default
  std::string input_format;  ///< demuxer, empty = v4l2 for /dev/*, else probe
  double stall_timeout_s = 2.0;
  double open_timeout_s = 10.0;
  int queue_frames = 1;
  bool keep_auto_controls = false;
  std::string codec = "mpeg4";
  int quality = 0;
  int gop = 0;

  /// The library options (validated; ConfigError names the flag).
  [[nodiscard]] mvnav::av::LiveOptions to_options() const;
  /// The same, ended by SIGINT/SIGTERM: installs the tools' handlers and sets
  /// LiveOptions::interrupt to their flag (interrupt.hpp).
  [[nodiscard]] mvnav::av::LiveOptions to_interruptible_options() const;
};

/// Adds --realtime, --size, --fps, --pixel-format, --input-format, --stall-timeout-s,
/// --open-timeout-s, --queue-frames, --keep-auto-controls (group "Live input") and --codec,
/// --quality, --gop (group "Encoder for raw frames").
void add_live_flags(CLI::App& app, LiveFlags& flags);

/// Prints what the source is and the camera controls it set, one line each, on stderr.
void print_live_setup(const std::string& tool, const mvnav::av::LiveSource& live);

}  // namespace mvnav::tools
