#pragma once
/// @file cli_common.hpp  What every mvnav-* tool shares: exit codes, the error-to-exit-code
/// wrapper, and small parsing helpers. Not installed; tools only.
#include "mvnav/error.hpp"

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace mvnav::tools {

/// Documented exit codes of every mvnav-* tool.
enum ExitCode : int {
  kExitOk = 0,
  kExitUsage = 2,       ///< bad command line or configuration value
  kExitInput = 3,       ///< input missing, unreadable, malformed or not decodable
  kExitOutput = 4,      ///< output could not be written
  kExitInternal = 70,   ///< a bug: an unexpected exception
};

/// An output file or stream that could not be written (exit code kExitOutput).
using OutputError = mvnav::OutputError;

/// Parses with `app`, then runs `body`; maps CLI11 errors and mvnav::Error kinds to the
/// exit codes above and prints one clear line "<tool>: error: ..." on stderr;
/// mvnav::Interrupted gives interrupted_exit_code() (interrupt.hpp: 130 SIGINT, 143 SIGTERM).
int run_tool(CLI::App& app, int argc, char** argv, const std::function<int()>& body);

/// What a tool's app is made from.
struct ToolInfo {
  const char* name;         ///< the app's name, and the prefix of its messages ("mvnav-cliff")
  const char* description;  ///< the --help text
  /// --config's help; nullptr: the tool reads no setup file.
  const char* config_help = nullptr;
  /// FFmpeg's own log off (the tools that decode or encode).
  bool quiet_ffmpeg = true;
};

/// A tool's app, made the same way for every tool: FFmpeg's log off, --version and (with
/// config_help) --config. main() adds its flags to app(), then returns run().
class ToolApp {
 public:
  explicit ToolApp(const ToolInfo& info);
  [[nodiscard]] CLI::App& app() noexcept { return app_; }
  /// run_tool() on the app.
  int run(int argc, char** argv, const std::function<int()>& body) { return run_tool(app_, argc, argv, body); }

 private:
  CLI::App app_;
};

/// Splits "a,b,c" at commas (no trimming of inner text beyond surrounding blanks).
[[nodiscard]] std::vector<std::string> split_commas(std::string_view text);

/// Parses a whole string as a finite double; throws mvnav::ConfigError naming `what`.
[[nodiscard]] double parse_double(std::string_view text, std::string_view what);

/// Parses a --size "WxH" (or "WXH") value: whole pixels in 16..max_px each. Throws
/// mvnav::ConfigError naming --size and the text.
[[nodiscard]] std::pair<int, int> parse_frame_size(const std::string& text, int max_px = 4096);

/// True when stderr is a terminal (progress bars only then).
[[nodiscard]] bool stderr_is_terminal() noexcept;

/// "\r[#####.....]  42/100 frames" style progress line on stderr (terminal only).
class ProgressLine {
 public:
  explicit ProgressLine(bool enabled) : enabled_(enabled) {}
  void update(long long done, long long total_or_negative);
  void finish();

 private:
  bool enabled_ = false;
  long long last_done_ = -1;
  bool drawn_ = false;
};

}  // namespace mvnav::tools
