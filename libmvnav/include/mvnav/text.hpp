#pragma once
/// @file text.hpp  Numbers and lists as a person types them (command lines, setup files):
/// exact parsing with errors that quote the text. Pure.
#include "mvnav/export.hpp"

#include <string>
#include <string_view>
#include <vector>

namespace mvnav {

/// Splits "a, b,c" at commas; blanks (space, tab) around each part are dropped, empty
/// parts kept ("a,,b" gives three).
[[nodiscard]] MVNAV_API std::vector<std::string> split_commas(std::string_view text);

/// The whole of `text` as a finite number (a leading '+' allowed). Throws ConfigError
/// "<what>: expected a number, got '<text>'".
[[nodiscard]] MVNAV_API double parse_number(std::string_view text, std::string_view what);

}  // namespace mvnav
