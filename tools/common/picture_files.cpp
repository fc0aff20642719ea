#include "picture_files.hpp"

namespace mvnav::tools {
namespace {

av::RgbView view_of(const viz::RgbImage& img) {
  return av::RgbView{img.width_px(), img.height_px(), img.data(), img.stride_bytes()};
}

}  // namespace

PictureFiles::PictureFiles(const SnapshotFlags& flags, std::string input_path, std::string video_path,
                           double frame_rate_hz)
    : flags_(flags), input_path_(std::move(input_path)), video_path_(std::move(video_path)),
      frame_rate_hz_(frame_rate_hz) {}

void PictureFiles::video_frame(const viz::RgbImage& frame) {
  if (!video_) {
    av::VideoWriterOptions o;
    o.frame_rate_hz = frame_rate_hz_ > 0 ? frame_rate_hz_ : 10.0;
    o.threads = 1;
    o.background = true;
    video_ = std::make_unique<av::VideoWriter>(video_path_, frame.width_px(), frame.height_px(), o);
  }
  video_->write(view_of(frame));
}

std::string PictureFiles::still(std::int64_t frame_index, const viz::RgbImage& picture) {
  const std::string path = snapshot_path(flags_, input_path_, frame_index);
  av::write_png_rgb(path, view_of(picture));
  return path;
}

std::string PictureFiles::finish_video() {
  if (!video_) return {};
  video_->finish();
  return video_path_;
}

}  // namespace mvnav::tools
