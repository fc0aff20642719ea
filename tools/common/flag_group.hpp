#pragma once
/// @file flag_group.hpp  The tools' flags, one --help group at a time. A long help text is
/// written as prose over several source lines (a raw string whose line breaks read as
/// spaces), so the source reads as --help prints it.
#include <CLI/CLI.hpp>

#include <string>
#include <string_view>

namespace mvnav::tools {

/// `text` with every line break (and the indentation after it) read as one space.
[[nodiscard]] std::string prose(std::string_view text);

/// Adds options to one group of an app's --help. The app must outlive it.
class FlagGroup {
 public:
  FlagGroup(CLI::App& app, std::string name) : app_(&app), name_(std::move(name)) {}

  /// An option; --help shows no default.
  template <typename T>
  CLI::Option* add(const std::string& names, T& value, std::string_view help) const {
    return app_->add_option(names, value, prose(help))->group(name_);
  }
  /// An option whose --help shows its default.
  template <typename T>
  CLI::Option* with_default(const std::string& names, T& value, std::string_view help) const {
    return add(names, value, help)->capture_default_str();
  }
  /// A switch.
  CLI::Option* flag(const std::string& names, bool& value, std::string_view help) const {
    return app_->add_flag(names, value, prose(help))->group(name_);
  }

 private:
  CLI::App* app_;
  std::string name_;
};

}  // namespace mvnav::tools
