#pragma once
/// @file ffmpeg_log.hpp  FFmpeg's own log output (process-wide: FFmpeg's log level is global).
#include "mvnav/export.hpp"

namespace mvnav::av {

/// quiet = true: FFmpeg prints only fatal messages (libmvnav's exceptions carry FFmpeg's
/// error text anyway); false: FFmpeg's default level. libmvnav never changes it by itself.
MVNAV_API void set_ffmpeg_log_quiet(bool quiet) noexcept;

}  // namespace mvnav::av
