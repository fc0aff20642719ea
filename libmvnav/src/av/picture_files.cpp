#include "mvnav/av/picture_files.hpp"

#include "mvnav/error.hpp"

#include <utility>

namespace mvnav::av {

namespace {

/// Runs `f`, turning the library's write failures into OutputError.
template <class F>
void as_output(F&& f) {
  try {
    f();
  } catch (const OutputError&) {
    throw;
  } catch (const IoError& e) {
    throw OutputError(e.what());
  } catch (const DecodeError& e) {
    throw OutputError(e.what());
  }
}

}  // namespace

PictureFiles::PictureFiles(std::string video_path) : video_path_(std::move(video_path)) {}

PictureFiles::~PictureFiles() = default;

void PictureFiles::add_video_frame(const RgbView& frame, double frame_rate_hz) {
  as_output([&] {
    if (!video_) {
      VideoWriterOptions o;
      o.frame_rate_hz = frame_rate_hz > 0 ? frame_rate_hz : 10.0;
      o.threads = 2;
      video_ = std::make_unique<VideoWriter>(video_path_, frame.width_px, frame.height_px, o);
    }
    video_->write(frame);
  });
}

void PictureFiles::write_still(const std::string& path, const RgbView& image) {
  as_output([&] { write_png_rgb(path, image); });
}

void PictureFiles::finish() {
  if (video_) as_output([&] { video_->finish(); });
}

}  // namespace mvnav::av
