#include "cli_common.hpp"

#include "interrupt.hpp"
#include "setup_file.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <exception>

namespace mvnav::tools {

int run_tool(CLI::App& app, int argc, char** argv, const std::function<int()>& body) {
  const std::string name = app.get_name();
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::FileError& e) {
    // CLI11's "FILE was not readable (missing?)": only --config files are read while parsing.
    const CLI::Option* config = app.get_config_ptr();
    const std::string file = config != nullptr && !config->results().empty() ? config->results().back() : "?";
    fmt::print(stderr, "{}: error: --config '{}': cannot read the setup file (missing or unreadable)\n", name, file);
    return kExitUsage;
  } catch (const CLI::ParseError& e) {
    fmt::print(stderr, "{}: error: {}\nRun with --help for usage.\n", name, with_setup_origin(app, e.what()));
    return kExitUsage;
  } catch (const mvnav::ConfigError& e) {
    fmt::print(stderr, "{}: error: {}\n", name, with_setup_origin(app, e.what()));
    return kExitUsage;
  }
  try {
    return body();
  } catch (const mvnav::ConfigError& e) {
    fmt::print(stderr, "{}: error: {}\n", name, with_setup_origin(app, e.what()));
    return kExitUsage;
  } catch (const CLI::ParseError& e) {
    fmt::print(stderr, "{}: error: {}\n", name, with_setup_origin(app, e.what()));
    return kExitUsage;
  } catch (const OutputError& e) {
    fmt::print(stderr, "{}: error: {}\n", name, e.what());
    return kExitOutput;
  } catch (const mvnav::Interrupted& e) {
    fmt::print(stderr, "{}: interrupted ({}): {}\n", name, interrupt_signal_name(), e.what());
    return interrupted_exit_code();
  } catch (const mvnav::Error& e) {
    fmt::print(stderr, "{}: error: {}\n", name, e.what());
    return kExitInput;
  } catch (const std::exception& e) {
    fmt::print(stderr, "{}: internal error: {}\n", name, e.what());
    return kExitInternal;
  }
}

std::vector<std::string> split_commas(std::string_view text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    std::string_view part = text.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    while (!part.empty() && (part.front() == ' ' || part.front() == '\t')) part.remove_prefix(1);
    while (!part.empty() && (part.back() == ' ' || part.back() == '\t')) part.remove_suffix(1);
    out.emplace_back(part);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

double parse_double(std::string_view text, std::string_view what) {
  double v = 0.0;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (!text.empty() && *first == '+') ++first;
  const auto [ptr, ec] = std::from_chars(first, last, v);
  if (text.empty() || ec != std::errc() || ptr != last || !std::isfinite(v))
    throw mvnav::ConfigError(fmt::format("{}: expected a number, got '{}'", what, text));
  return v;
}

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
