#pragma once
/// @file image_io.hpp  Still images through libavcodec's own PNG codec (no extra dependency).
#include "mvnav/export.hpp"
#include "mvnav/image.hpp"

#include <string>

namespace mvnav::av {

/// Reads an image file (PNG, or anything FFmpeg's image2 demuxer decodes) as 8-bit grey.
/// Throws IoError (missing/unreadable) or FormatError (not a decodable image), naming the path.
[[nodiscard]] MVNAV_API GrayImage read_image_gray(const std::string& path);

/// Writes an 8-bit grey image as PNG. Throws IoError on failure.
MVNAV_API void write_png_gray(const std::string& path, const GrayImage& image);

}  // namespace mvnav::av
