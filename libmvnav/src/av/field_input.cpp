#include "mvnav/av/field_input.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <filesystem>

namespace mvnav::av {

namespace {

bool looks_like_mv_log(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::string first;
  std::getline(in, first);
  while (in && !first.empty() && first.front() == '#') std::getline(in, first);
  return is_mv_log_header(first);
}

}  // namespace

FieldInput::FieldInput(const std::string& path, int threads) : path_(path) {
  std::error_code ec;
  const bool is_file = std::filesystem::is_regular_file(path, ec);
  if (is_file && std::filesystem::file_size(path, ec) == 0)
    throw FormatError(fmt::format("'{}' is empty (0 bytes); expected a video or a motion-vector log", path));
  if (is_file && looks_like_mv_log(path)) {
    log_file_ = std::make_unique<std::ifstream>(path, std::ios::binary);
    if (!*log_file_) throw IoError(fmt::format("cannot open '{}'", path));
    log_.emplace(*log_file_, path);
    return;
  }
  SourceOptions o;
  o.threads = threads;
  video_.emplace(MvSource::open(path, o));
  width_px_ = video_->width_px();
  height_px_ = video_->height_px();
}

bool FieldInput::next(MotionField& out) { return next(out, nullptr); }

bool FieldInput::next(MotionField& out, GrayImage* luma) {
  if (video_) return video_->next(out, luma);
  if (!log_->next(out)) return false;
  ++frames_;
  width_px_ = out.width_px();
  height_px_ = out.height_px();
  last_time_s_ = out.time_s();
  return true;
}

Progress FieldInput::progress() const {
  if (video_) return video_->progress();
  return {frames_, std::nullopt};
}

std::string FieldInput::codec_name() const { return video_ ? video_->codec_name() : std::string{}; }

std::string FieldInput::description() const {
  if (video_) return fmt::format("{} video", video_->codec_name());
  return "motion-vector log";
}

double FieldInput::frame_rate_hz() const noexcept {
  if (video_) return video_->frame_rate_hz();
  return frames_ > 1 && last_time_s_ > 0 ? static_cast<double>(frames_ - 1) / last_time_s_ : 0.0;
}

std::int64_t FieldInput::corrupt_packets() const noexcept { return video_ ? video_->corrupt_packets() : 0; }

}  // namespace mvnav::av
