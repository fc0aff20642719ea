#pragma once
/// @file field_input.hpp  Tools' input: a video (through mvnav::av::MvSource) or a
/// motion-vector log, told apart by the log's header line. And OutputFile: a file that
/// only appears under its name once complete.
#include "mvnav/av/mv_source.hpp"
#include "mvnav/io/output_target.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/mv_log.hpp"

#include <CLI/CLI.hpp>

#include <fstream>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>

namespace mvnav::tools {

/// Motion fields from a video or a motion-vector log.
class FieldInput {
 public:
  /// Throws mvnav::Error kinds naming `path` when it cannot be read.
  FieldInput(const std::string& path, int threads);
  bool next(MotionField& out);
  /// Same; for a video, `luma` (when given) also receives the frame's luma plane. A log
  /// has no pictures: `luma` is left untouched.
  bool next(MotionField& out, GrayImage* luma);
  /// True when the input is a video (it has pictures), false for a motion-vector log.
  [[nodiscard]] bool is_video() const noexcept { return video_.has_value(); }
  [[nodiscard]] mvnav::av::Progress progress() const;
  /// FFmpeg's codec name of a video ("mpeg4", "h264", ...); empty for a motion-vector log.
  [[nodiscard]] std::string codec_name() const;
  /// "mpeg4 video" or "motion-vector log".
  [[nodiscard]] std::string description() const;
  [[nodiscard]] int width_px() const noexcept { return width_px_; }
  [[nodiscard]] int height_px() const noexcept { return height_px_; }
  [[nodiscard]] double frame_rate_hz() const noexcept;

 private:
  std::string path_;
  std::optional<mvnav::av::MvSource> video_;
  std::unique_ptr<std::ifstream> log_file_;
  std::optional<MvLogReader> log_;
  std::int64_t frames_ = 0;
  int width_px_ = 0;
  int height_px_ = 0;
  double last_time_s_ = 0.0;
};

/// Adds --threads, the slice threads of a video input's decoder (1..64, default shown).
void add_threads_flag(CLI::App& app, int& threads);

/// Adds --refine-iterations, the Lucas-Kanade steps that measure each block's motion on the
/// decoded pictures (0..10, default shown); `after_zero` ends the help's "(0 = the vectors
/// alone" with the tool's own words and the closing parenthesis.
void add_refine_flag(CLI::App& app, int& iterations, const std::string& after_zero);

/// A tool's text output (CSV, TUM, logs). A regular file appears under its name only when
/// complete (mvnav::io::OutputTarget: "<path>.part", renamed); a FIFO or device is written in
/// place. "-" means stdout; an empty path means no output. A run that ends on an exception
/// after writing keeps its rows: they are committed with a last "# incomplete: ..." line.
class OutputFile {
 public:
  explicit OutputFile(std::string path);
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  [[nodiscard]] bool active() const noexcept { return !path_.empty(); }
  [[nodiscard]] std::ostream& stream();
  /// Flushes, checks for write errors (throws OutputError naming the file) and commits.
  void commit();
  /// Appends "# incomplete: <why>" and commits: what was written stays, marked as partial.
  void commit_incomplete(std::string_view why);

 private:
  std::string path_;
  mvnav::io::OutputTarget target_;
  std::unique_ptr<std::ofstream> file_;
  bool committed_ = false;
  int uncaught_at_start_ = 0;
};

}  // namespace mvnav::tools
