#pragma once
/// @file symlink.hpp  A symlink that names a program's resource (a pty) for as long as it
/// serves it: made atomically, replaced only when what is there is a symlink (a previous
/// run's), and removed only while it is still the program's own. POSIX.
#include "mvnav/export.hpp"

#include <string>

namespace mvnav::io {

/// Points the symlink `link` at `target` through a temporary link renamed over it. Throws
/// OutputError "'LINK': ..." when something other than a symlink is at `link`, or when the
/// link cannot be made.
MVNAV_API void replace_symlink(const std::string& link, const std::string& target);

/// Removes `link` when it is still a symlink to `target`; otherwise leaves it.
MVNAV_API void remove_symlink_to(const std::string& link, const std::string& target) noexcept;

}  // namespace mvnav::io
