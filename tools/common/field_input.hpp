#pragma once
/// @file field_input.hpp  Tools' input (mvnav::av::FieldInput: a video or a motion-vector
/// log), their input flags, and OutputFile: a file that only appears under its name once
/// complete.
#include "mvnav/av/field_input.hpp"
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

/// Motion fields from a video or a motion-vector log (the library's).
using FieldInput = mvnav::av::FieldInput;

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
