#include "cli_common.hpp"

#include "interrupt.hpp"
#include "setup_file.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/error.hpp"
#include "mvnav/text.hpp"
#include "mvnav/version.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <exception>

namespace mvnav::tools {

namespace {

/// Prints "<tool>: <what>: <message>" on stderr and gives `code`.
int report(const CLI::App& app, int code, std::string_view what, std::string_view message) {
  fmt::print(stderr, "{}: {}: {}\n", app.get_name(), what, message);
  return code;
}

/// Parses the command line (and the setup file): -1 when the tool should run, else its exit code.
int parse(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
    return -1;
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::FileError&) {
    // CLI11's "FILE was not readable (missing?)": only --config files are read while parsing.
    const CLI::Option* config = app.get_config_ptr();
    const std::string file = config != nullptr && !config->results().empty() ? config->results().back() : "?";
    return report(app, kExitUsage, "error",
                  fmt::format("--config '{}': cannot read the setup file (missing or unreadable)", file));
  } catch (const CLI::ParseError& e) {
    return report(app, kExitUsage, "error", with_setup_origin(app, e.what()) + "\nRun with --help for usage.");
  } catch (const mvnav::ConfigError& e) {
    return report(app, kExitUsage, "error", with_setup_origin(app, e.what()));
  }
}

}  // namespace

int run_tool(CLI::App& app, int argc, char** argv, const std::function<int()>& body) {
  if (const int code = parse(app, argc, argv); code >= 0) return code;
  try {
    return body();
  } catch (const mvnav::ConfigError& e) {
    return report(app, kExitUsage, "error", with_setup_origin(app, e.what()));
  } catch (const CLI::ParseError& e) {
    return report(app, kExitUsage, "error", with_setup_origin(app, e.what()));
  } catch (const OutputError& e) {
    return report(app, kExitOutput, "error", e.what());
  } catch (const mvnav::Interrupted& e) {
    return report(app, interrupted_exit_code(), fmt::format("interrupted ({})", interrupt_signal_name()), e.what());
  } catch (const mvnav::Error& e) {
    return report(app, kExitInput, "error", e.what());
  } catch (const std::exception& e) {
    return report(app, kExitInternal, "internal error", e.what());
  }
}

ToolApp::ToolApp(const ToolInfo& info) : app_(info.description, info.name) {
  if (info.quiet_ffmpeg) mvnav::av::set_ffmpeg_log_quiet(true);
  app_.set_version_flag("--version", MVNAV_VERSION_STRING);
  if (info.config_help != nullptr) add_config_flag(app_, info.config_help);
}

std::vector<std::string> split_commas(std::string_view text) { return mvnav::split_commas(text); }

double parse_double(std::string_view text, std::string_view what) { return mvnav::parse_number(text, what); }

bool stderr_is_terminal() noexcept { return ::isatty(STDERR_FILENO) == 1; }

std::pair<int, int> parse_frame_size(const std::string& text, int max_px) {
  const auto bad = [&] { return ConfigError(fmt::format("--size '{}': expected WxH in pixels, e.g. 320x240", text)); };
  const auto x = text.find_first_of("xX");
  if (x == std::string::npos) throw bad();
  double w = 0, h = 0;
  try {
    w = parse_double(text.substr(0, x), "--size width");
    h = parse_double(text.substr(x + 1), "--size height");
  } catch (const ConfigError&) {
    throw bad();
  }
  if (w != std::floor(w) || h != std::floor(h) || w < 16 || h < 16 || w > max_px || h > max_px)
    throw ConfigError(
        fmt::format("--size '{}': width and height must be whole numbers of pixels in 16..{}", text, max_px));
  return {static_cast<int>(w), static_cast<int>(h)};
}

void ProgressLine::update(long long done, long long total) {
  if (!enabled_ || done == last_done_) return;
  last_done_ = done;
  if (total > 0) {
    const int width = 30;
    const auto filled = static_cast<int>(static_cast<double>(width) * static_cast<double>(done) / static_cast<double>(total));
    fmt::print(stderr, "\r[{:<{}}] {}/{} frames", std::string(static_cast<std::size_t>(std::min(filled, width)), '#'),
               width, done, total);
  } else {
    fmt::print(stderr, "\r{} frames", done);
  }
  drawn_ = true;
}

void ProgressLine::finish() {
  if (drawn_) fmt::print(stderr, "\n");
  drawn_ = false;
}

}  // namespace mvnav::tools
