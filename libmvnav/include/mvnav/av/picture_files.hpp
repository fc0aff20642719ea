#pragma once
/// @file picture_files.hpp  The picture files of a run: an overlay video, opened at its first
/// frame's size, and PNG stills. Every write failure is an OutputError naming the file, so a
/// caller reports all of them as output problems. Not thread-safe.
#include "mvnav/av/video_writer.hpp"
#include "mvnav/export.hpp"

#include <memory>
#include <string>

namespace mvnav::av {

class MVNAV_API PictureFiles {
 public:
  /// `video_path` empty: no video.
  explicit PictureFiles(std::string video_path);
  ~PictureFiles();
  PictureFiles(const PictureFiles&) = delete;
  PictureFiles& operator=(const PictureFiles&) = delete;

  [[nodiscard]] bool has_video() const noexcept { return !video_path_.empty(); }
  /// Appends a frame to the video, opening it with the first one (`frame_rate_hz` <= 0: 10).
  void add_video_frame(const RgbView& frame, double frame_rate_hz);
  /// Writes `image` as the PNG `path`.
  void write_still(const std::string& path, const RgbView& image);
  /// Completes the video (when one was opened). Idempotent.
  void finish();

 private:
  std::string video_path_;
  std::unique_ptr<VideoWriter> video_;
};

}  // namespace mvnav::av
