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

FieldInput::FieldInput(const std::string& path, int threads) : FieldInput(path, FieldInputOptions{.threads = threads}) {}

FieldInput::FieldInput(const std::string& path, const FieldInputOptions& options) : path_(path), options_(options) {
  if (options.max_frames < 0) throw ConfigError(fmt::format("frame limit must be >= 0 (0 = none), got {}", options.max_frames));
  if (!(options.max_duration_s >= 0.0))
    throw ConfigError(fmt::format("duration limit must be >= 0 s (0 = none), got {}", options.max_duration_s));
  if (options.live || is_device_path(path)) {
    LiveOptions lo = options.live.value_or(LiveOptions{});
    lo.copy_luma = true;       // the odometry measures on the pictures
    lo.lossless_files = true;  // a file is read frame by frame, as without the live path
    lo.decoder_threads = options.threads;
    live_ = std::make_unique<LiveSource>(path, lo);
    width_px_ = live_->width_px();
    height_px_ = live_->height_px();
    return;
  }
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
  o.threads = options.threads;
  // A recording: decoding overlaps the analysis of the frame before (the same rows, less wall
  // time; docs/decisions.md, 2026-12-22).
  o.decode_ahead_frames = 4;
  video_.emplace(MvSource::open(path, o));
  width_px_ = video_->width_px();
  height_px_ = video_->height_px();
}

bool FieldInput::is_device_path(const std::string& path) noexcept {
  const auto starts = [&path](const char* prefix) { return path.rfind(prefix, 0) == 0; };
  return starts("/dev/") && path != "/dev/stdin" && !starts("/dev/fd/");
}

bool FieldInput::next(MotionField& out) { return next(out, nullptr); }

bool FieldInput::next(MotionField& out, GrayImage* luma) {
  if (options_.max_frames > 0 && frames_ >= options_.max_frames) return false;
  if (!next_frame(out, luma)) return false;
  if (options_.max_duration_s > 0.0 && out.time_s() >= options_.max_duration_s) return false;
  ++frames_;
  last_time_s_ = out.time_s();
  return true;
}

bool FieldInput::next_frame(MotionField& out, GrayImage* luma) {
  if (video_) return video_->next(out, luma);
  if (live_) {
    if (!live_->next(live_frame_)) return false;
    std::swap(out, live_frame_.field);
    if (luma != nullptr) std::swap(*luma, live_frame_.luma);
    return true;
  }
  if (!log_->next(out)) return false;
  width_px_ = out.width_px();
  height_px_ = out.height_px();
  return true;
}

Progress FieldInput::progress() const {
  if (video_) return video_->progress();
  return {frames_, std::nullopt};
}

std::string FieldInput::codec_name() const {
  if (video_) return video_->codec_name();
  if (live_) return live_->codec_name();
  return {};
}

std::string FieldInput::description() const {
  if (video_) return fmt::format("{} video", video_->codec_name());
  if (live_) return live_->description();
  return "motion-vector log";
}

double FieldInput::frame_rate_hz() const noexcept {
  if (video_) return video_->frame_rate_hz();
  if (live_) return live_->frame_rate_hz();
  return frames_ > 1 && last_time_s_ > 0 ? static_cast<double>(frames_ - 1) / last_time_s_ : 0.0;
}

std::int64_t FieldInput::corrupt_packets() const noexcept { return video_ ? video_->corrupt_packets() : 0; }

}  // namespace mvnav::av
