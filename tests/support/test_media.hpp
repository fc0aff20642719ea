#pragma once
// Test-only helpers that write small videos with any FFmpeg encoder (HEVC, MJPEG, ...),
// for inputs the library must refuse. Uses FFmpeg directly; never part of the library.
#include "mvnav/image.hpp"

#include <string>
#include <utility>
#include <vector>

namespace mvnav::testing {

/// Writes `frames` frames of a moving random-noise pattern, w x h, with FFmpeg encoder
/// `encoder` ("libx265", "mjpeg", "mpeg4", ...) into `path` (container by extension).
void write_test_video(const std::string& path, const std::string& encoder, int w, int h, int frames);

/// Encodes grey pictures (all the same size, even sides) with FFmpeg encoder `encoder` at
/// `fps` into `path` (container by extension), with encoder options such as {"bf", "2"} or
/// {"preset", "medium"} as an ordinary ffmpeg command line would set them.
void write_gray_video(const std::string& path, const std::string& encoder, const std::vector<GrayImage>& frames,
                      int fps, const std::vector<std::pair<std::string, std::string>>& options = {});

/// Copies the first `fraction` of `from` to `to`.
void write_truncated_copy(const std::string& from, const std::string& to, double fraction);

/// Copies the AVI `from` to `to` with the first 4 bytes of video frame `frame` (0-based, in
/// file order) set to 0xff: a damaged picture start code, which FFmpeg's h263 decoder
/// rejects with a bare -1 rather than an AVERROR code.
void write_damaged_avi_copy(const std::string& from, const std::string& to, int frame);

}  // namespace mvnav::testing
