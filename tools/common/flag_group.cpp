#include "flag_group.hpp"

namespace mvnav::tools {

std::string prose(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '\n') {
      out += text[i];
      continue;
    }
    // A line break and the next line's indentation read as one space.
    out += ' ';
    while (i + 1 < text.size() && (text[i + 1] == ' ' || text[i + 1] == '\t')) ++i;
  }
  return out;
}

}  // namespace mvnav::tools
