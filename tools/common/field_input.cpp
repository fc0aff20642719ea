#include "field_input.hpp"

#include "cli_common.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>

namespace mvnav::tools {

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
  mvnav::av::SourceOptions o;
  o.threads = threads;
  video_.emplace(mvnav::av::MvSource::open(path, o));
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

mvnav::av::Progress FieldInput::progress() const {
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

void add_refine_flag(CLI::App& app, int& iterations, const std::string& after_zero) {
  app.add_option("--refine-iterations", iterations,
                 "Lucas-Kanade steps measuring each block's motion on the decoded pictures (0 = the vectors alone" +
                     after_zero)
      ->check(CLI::Range(0, 10))
      ->capture_default_str();
}

void add_threads_flag(CLI::App& app, int& threads) {
  app.add_option("--threads", threads, "decoder slice threads (1 = single-threaded)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
}

OutputFile::OutputFile(std::string path) : path_(std::move(path)), uncaught_at_start_(std::uncaught_exceptions()) {
  if (path_.empty() || path_ == "-") return;
  target_ = mvnav::io::OutputTarget(path_);
  file_ = std::make_unique<std::ofstream>(target_.write_path(), std::ios::binary | std::ios::trunc);
  if (!*file_) throw OutputError(fmt::format("cannot write '{}'", path_));
}

OutputFile::~OutputFile() {
  if (committed_ || !active()) return;
  // Unwinding after rows were written: keep them, marked, rather than lose a robot's log.
  const bool wrote = file_ && (target_.in_place() || file_->tellp() > 0);
  if (std::uncaught_exceptions() > uncaught_at_start_ && wrote) {
    try {
      commit_incomplete("the run ended early on an error (see the tool's message)");
      return;
    } catch (const std::exception&) {
    }
  }
  file_.reset();  // target_ drops the .part
}

std::ostream& OutputFile::stream() {
  if (file_) return *file_;
  return std::cout;
}

void OutputFile::commit_incomplete(std::string_view why) {
  if (!active() || committed_) return;
  stream() << "# incomplete: " << why << '\n';
  commit();
}

void OutputFile::commit() {
  if (!active() || committed_) return;
  if (!file_) {
    std::cout.flush();
    committed_ = true;
    return;
  }
  file_->flush();
  const bool ok = static_cast<bool>(*file_);
  file_->close();
  if (!ok || file_->fail()) throw OutputError(fmt::format("writing '{}' failed (disk full?)", path_));
  target_.commit();
  committed_ = true;
}

}  // namespace mvnav::tools
