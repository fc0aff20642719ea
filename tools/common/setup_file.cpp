#include "setup_file.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <memory>
#include <sstream>

namespace mvnav::tools {

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

/// The line without its `# comment` ('#' inside a quoted string is text).
std::string_view strip_comment(std::string_view line) {
  char quote = 0;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quote != 0) {
      if (c == '\\' && quote == '"') ++i;
      else if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '#') {
      return line.substr(0, i);
    }
  }
  return line;
}

bool is_bare_key(std::string_view key) {
  return !key.empty() && std::all_of(key.begin(), key.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_';
  });
}

/// A number, true/false or bare word (no blanks), a closed "string" or 'string', or an [array].
bool is_value(std::string_view v) {
  if (v.empty()) return false;
  if (v.front() == '"' || v.front() == '\'') {
    if (v.size() < 2 || v.back() != v.front()) return false;
    const std::string_view inner = v.substr(1, v.size() - 2);
    for (std::size_t i = 0; i < inner.size(); ++i) {
      if (inner[i] == '\\' && v.front() == '"') ++i;
      else if (inner[i] == v.front()) return false;
    }
    return true;
  }
  if (v.front() == '[') return v.back() == ']';
  return std::none_of(v.begin(), v.end(), [](char c) {
    return std::isspace(static_cast<unsigned char>(c)) || c == '"' || c == '\'' || c == '[' || c == ']' || c == '=';
  });
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

}  // namespace

std::string SetupFileFormat::file_name() const {
  const CLI::Option* config = app_->get_config_ptr();
  if (config == nullptr || config->results().empty()) return "?";
  return config->results().back();
}

std::vector<CLI::ConfigItem> SetupFileFormat::from_config(std::istream& input) const {
  const std::string file = file_name();
  const auto fail = [&](int line, const std::string& what) {
    return CLI::ConfigError(fmt::format("--config '{}': line {}: {}", file, line, what));
  };
  std::vector<CLI::ConfigItem> out;
  std::map<const CLI::Option*, int> seen;
  std::string text;
  int line_no = 0;
  while (std::getline(input, text)) {
    const int line = ++line_no;
    const std::string_view content = trim(strip_comment(text));
    if (content.empty()) continue;
    if (content.front() == '[')
      throw fail(line, fmt::format("'{}': sections are not used (the flags have none); expected key = value TOML",
                                   content));
    const std::size_t eq = content.find('=');
    if (eq == std::string_view::npos) throw fail(line, fmt::format("'{}': expected key = value TOML", content));
    const std::string key(trim(content.substr(0, eq)));
    std::string value(trim(content.substr(eq + 1)));
    if (!is_bare_key(key))
      throw fail(line, fmt::format("'{}': expected key = value TOML, the key a flag name without its dashes", content));
    // An array may go on over the next lines, up to its ']'.
    while (!value.empty() && value.front() == '[' && value.back() != ']' && std::getline(input, text)) {
      ++line_no;
      value += ' ';
      value += trim(strip_comment(text));
    }
    if (!is_value(value))
      throw fail(line, fmt::format("'{} = {}': expected key = value TOML, the value a number, true/false, a word, "
                                   "a \"quoted string\" or an [array]",
                                   key, value));

    CLI::Option* op = app_->get_option_no_throw("--" + key);
    if (op == nullptr && key.size() == 1) op = app_->get_option_no_throw("-" + key);
    if (op == nullptr) op = app_->get_option_no_throw(key);
    if (op == nullptr) {
      std::string best;
      std::size_t best_distance = 3;  // suggest only near misses
      for (const CLI::Option* o : app_->get_options())
        for (const std::string& name : o->get_lnames())
          if (const std::size_t d = edit_distance(key, name); o->get_configurable() && d < best_distance) {
            best = name;
            best_distance = d;
          }
      throw fail(line, fmt::format("unknown key '{}': expected a long flag name without its dashes ({}see --help)",
                                   key, best.empty() ? "" : fmt::format("did you mean '{}'? ", best)));
    }
    if (!op->get_configurable()) throw fail(line, fmt::format("'{}' cannot be set in a setup file", key));
    if (const auto [it, fresh] = seen.emplace(op, line); !fresh)
      throw fail(line, fmt::format("'{}' is set again (first on line {})", key, it->second));

    // CLI11 makes the item (quotes, arrays) from the one logical line.
    std::istringstream one(key + " = " + value);
    std::vector<CLI::ConfigItem> parsed = CLI::ConfigTOML::from_config(one);
    if (parsed.size() != 1) throw fail(line, fmt::format("'{} = {}': expected key = value TOML", key, value));
    CLI::ConfigItem& item = parsed.front();
    if (op->count() == 0) {  // the command line wins
      // As CLI11 applies a setup value, but here, where the line is known.
      try {
        if (op->get_expected_min() == 0)
          op->add_result(op->get_flag_value(item.name, to_flag(item)));
        else
          op->add_result(item.inputs);
        op->run_callback();
      } catch (const CLI::Error& e) {
        throw fail(line, fmt::format("{} = {}: {}", key, value, e.what()));
      }
      applied_["--" + key] = line;
    }
    out.push_back(std::move(item));
  }
  return out;
}

std::optional<std::string> SetupFileFormat::origin(std::string_view flag) const {
  const auto it = applied_.find(flag);
  if (it == applied_.end()) return std::nullopt;
  return fmt::format("--config '{}' line {}", file_name(), it->second);
}

void add_config_flag(CLI::App& app, const std::string& help) {
  app.set_config("--config", "", help);
  app.config_formatter(std::make_shared<SetupFileFormat>(app));
  app.allow_config_extras(false);  // a misspelt key is an error, not silently ignored
}

std::string with_setup_origin(const CLI::App& app, const std::string& message) {
  const auto format = std::dynamic_pointer_cast<const SetupFileFormat>(app.get_config_formatter());
  if (!format || message.rfind("--", 0) != 0) return message;
  const std::string flag = message.substr(0, message.find_first_of(" :=,'"));
  const auto where = format->origin(flag);
  return where ? fmt::format("{} (set by {})", message, *where) : message;
}

}  // namespace mvnav::tools
