#include "field_input.hpp"

#include "cli_common.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>

namespace mvnav::tools {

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
