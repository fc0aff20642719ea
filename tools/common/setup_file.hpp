#pragma once
/// @file setup_file.hpp  The tools' --config SETUP.toml: one `key = value` line per long
/// flag (height-cm = 31, method = "thesis"), read so that every error names the file, the
/// line and the key. Not installed; tools only.
#include <CLI/CLI.hpp>

#include <istream>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace mvnav::tools {

/// CLI11's TOML reader behind a stricter front: each line must be blank, a `# comment` or
/// `key = value` (a number, true/false, a bare word, a "string" or an [array], which may
/// span lines); sections are refused, as no tool has any. Keys must name a flag of the app
/// and appear once. Values are applied here, one line at a time, so a conversion or range
/// error carries its line. Flags given on the command line win over the file.
/// Errors are CLI::ConfigError "--config 'FILE': line N: ..." (exit code 2).
class SetupFileFormat : public CLI::ConfigTOML {
 public:
  /// `app` must outlive the format; its --config option names the file in messages.
  explicit SetupFileFormat(CLI::App& app) : app_(&app) {}

  std::vector<CLI::ConfigItem> from_config(std::istream& input) const override;

  /// "--config 'FILE' line N" when the file set the long flag `flag` ("--height-cm").
  [[nodiscard]] std::optional<std::string> origin(std::string_view flag) const;

 private:
  [[nodiscard]] std::string file_name() const;
  CLI::App* app_;
  mutable std::map<std::string, int, std::less<>> applied_{};  ///< long flag -> line
};

/// Adds --config to `app` with SetupFileFormat, refusing unknown keys.
void add_config_flag(CLI::App& app, const std::string& help);

/// Appends "(set by --config 'FILE' line N)" to a message that starts with a flag the
/// setup file set; otherwise returns it unchanged.
[[nodiscard]] std::string with_setup_origin(const CLI::App& app, const std::string& message);

}  // namespace mvnav::tools
