#pragma once
/// @file output_file.hpp  A text output (CSV, TUM, logs, summaries) that only appears under
/// its name once complete: what the tools and the library's runs (av/odometry_job.hpp) write.
#include "mvnav/export.hpp"
#include "mvnav/io/output_target.hpp"

#include <fstream>
#include <memory>
#include <ostream>
#include <string>
#include <string_view>

namespace mvnav::io {

/// A regular file appears under its name only when complete (OutputTarget: "<path>.part",
/// renamed); a FIFO or device is written in place. "-" means stdout; an empty path means no
/// output. A run that ends on an exception after writing keeps its rows: they are committed
/// with a last "# incomplete: ..." line. Not thread-safe.
class MVNAV_API OutputFile {
 public:
  /// Throws OutputError naming `path` when it cannot be opened.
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
  OutputTarget target_;
  std::unique_ptr<std::ofstream> file_;
  bool committed_ = false;
  int uncaught_at_start_ = 0;
};

/// Writes `text` as the whole of `path` through an OutputFile.
MVNAV_API void write_text_file(const std::string& path, std::string_view text);

}  // namespace mvnav::io
