#pragma once
/// @file picture_files.hpp  Where a tool's pictures go: the overlay video (mvnav::av's
/// VideoWriter, opened at the first frame's size) and PNG snapshots named by the --snapshot
/// flags (snapshot_options.hpp). The sink of the library's picture thread.
#include "snapshot_options.hpp"

#include "mvnav/av/video_writer.hpp"
#include "mvnav/viz/cliff_pictures.hpp"

#include <memory>
#include <string>

namespace mvnav::tools {

class PictureFiles final : public viz::PictureSink {
 public:
  /// `video_path` empty: no video. `frame_rate_hz` <= 0: 10 Hz.
  PictureFiles(const SnapshotFlags& flags, std::string input_path, std::string video_path, double frame_rate_hz);
  void video_frame(const viz::RgbImage& frame) override;
  std::string still(std::int64_t frame_index, const viz::RgbImage& picture) override;
  std::string finish_video() override;
  void abandon_video() noexcept override { video_.reset(); }  // deletes the partial file

 private:
  SnapshotFlags flags_;
  std::string input_path_;
  std::string video_path_;
  double frame_rate_hz_;
  std::unique_ptr<av::VideoWriter> video_;
};

}  // namespace mvnav::tools
