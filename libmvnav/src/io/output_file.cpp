#include "mvnav/io/output_file.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <exception>
#include <iostream>

namespace mvnav::io {

OutputFile::OutputFile(std::string path) : path_(std::move(path)), uncaught_at_start_(std::uncaught_exceptions()) {
  if (path_.empty() || path_ == "-") return;
  target_ = OutputTarget(path_);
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

void write_text_file(const std::string& path, std::string_view text) {
  OutputFile out(path);
  out.stream() << text;
  out.commit();
}

}  // namespace mvnav::io
