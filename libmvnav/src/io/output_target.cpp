#include "mvnav/io/output_target.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>
#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <utility>

namespace mvnav::io {

namespace fs = std::filesystem;

namespace {

constexpr int kMaxSymlinkHops = 40;  // as the kernel's own ELOOP limit

/// Follows `p` through symlinks to the path that would actually be opened.
fs::path resolve_symlinks(const std::string& given) {
  fs::path p(given);
  for (int hop = 0; hop < kMaxSymlinkHops; ++hop) {
    struct stat st {};
    if (::lstat(p.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) return p;
    std::error_code ec;
    fs::path target = fs::read_symlink(p, ec);
    if (ec) throw OutputError(fmt::format("'{}': cannot read the symlink: {}", given, ec.message()));
    p = target.is_absolute() ? target : p.parent_path() / target;
  }
  throw OutputError(fmt::format("'{}': too many levels of symlinks", given));
}

}  // namespace

OutputTarget::OutputTarget(std::string path) : path_(std::move(path)) {
  if (path_.empty()) return;
  const fs::path target = resolve_symlinks(path_);
  final_path_ = target.string();
  struct stat st {};
  if (::stat(final_path_.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) throw OutputError(fmt::format("'{}' is a directory; expected a file name", path_));
    if (!S_ISREG(st.st_mode)) {
      kind_ = OutputKind::kInPlace;
      write_path_ = final_path_;
      return;
    }
  } else if (errno != ENOENT) {
    throw OutputError(fmt::format("cannot write '{}': {}", path_, std::strerror(errno)));
  } else {
    const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
      throw OutputError(fmt::format("cannot write '{}': directory '{}' does not exist", path_, dir.string()));
  }
  kind_ = OutputKind::kAtomic;
  write_path_ = final_path_ + ".part";
}

OutputTarget::~OutputTarget() { discard(); }

OutputTarget::OutputTarget(OutputTarget&& other) noexcept
    : path_(std::move(other.path_)),
      final_path_(std::move(other.final_path_)),
      write_path_(std::move(other.write_path_)),
      kind_(std::exchange(other.kind_, OutputKind::kNone)),
      committed_(other.committed_) {}

OutputTarget& OutputTarget::operator=(OutputTarget&& other) noexcept {
  if (this != &other) {
    discard();
    path_ = std::move(other.path_);
    final_path_ = std::move(other.final_path_);
    write_path_ = std::move(other.write_path_);
    kind_ = std::exchange(other.kind_, OutputKind::kNone);
    committed_ = other.committed_;
  }
  return *this;
}

void OutputTarget::commit() {
  if (committed_ || kind_ == OutputKind::kNone) return;
  if (kind_ == OutputKind::kAtomic && std::rename(write_path_.c_str(), final_path_.c_str()) != 0)
    throw OutputError(fmt::format("cannot create '{}': {}", path_, std::strerror(errno)));
  committed_ = true;
}

void OutputTarget::discard() noexcept {
  if (committed_ || kind_ != OutputKind::kAtomic) return;
  std::remove(write_path_.c_str());
  kind_ = OutputKind::kNone;
}

void write_whole_file(const std::string& path, const void* data, std::size_t size) {
  OutputTarget target(path);
  {
    std::ofstream out(target.write_path(), std::ios::binary | std::ios::trunc);
    if (!out) throw OutputError(fmt::format("cannot write '{}'", path));
    out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
    out.flush();
    if (!out) throw OutputError(fmt::format("writing '{}' failed (disk full?)", path));
  }
  target.commit();
}

void check_output_path(const std::string& path, std::string_view label) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (fs::is_fifo(st)) return;
  if (fs::is_directory(st)) throw OutputError(fmt::format("{} '{}': is a directory", label, path));
  const fs::path dir = fs::path(path).parent_path();
  if (!dir.empty() && !fs::is_directory(dir, ec))
    throw OutputError(fmt::format("{} '{}': directory '{}' does not exist", label, path, dir.string()));
}

}  // namespace mvnav::io
