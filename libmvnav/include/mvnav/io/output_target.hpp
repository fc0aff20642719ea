#pragma once
/// @file output_target.hpp  Where an output file's bytes go, and how they become final.
///
/// A regular file (or a path where nothing is yet) is written as "<file>.part" and renamed
/// over the file by commit(), so a reader never sees half a file. Anything else (a FIFO,
/// /dev/null or another device, a socket) is written in place: renaming over it would
/// replace the device node or strand the FIFO's reader. A symlink is followed, and its final
/// target is treated by the same rules, with the ".part" next to the target.
/// POSIX only; used by every writer in mvnav::av and by the tools.
#include "mvnav/export.hpp"

#include <cstddef>
#include <string>
#include <string_view>

namespace mvnav::io {

/// What an output path is, decided when the OutputTarget is made.
enum class OutputKind {
  kNone,        ///< no output (empty path)
  kAtomic,      ///< regular file or new path: ".part", renamed on commit()
  kInPlace,     ///< FIFO, device or socket: written through, never renamed or removed
};

class MVNAV_API OutputTarget {
 public:
  OutputTarget() = default;
  /// Resolves `path` (following symlinks). Throws mvnav::OutputError naming `path` when it
  /// is a directory, a symlink loop, or lies in a directory that does not exist.
  explicit OutputTarget(std::string path);
  ~OutputTarget();
  OutputTarget(OutputTarget&& other) noexcept;
  OutputTarget& operator=(OutputTarget&& other) noexcept;
  OutputTarget(const OutputTarget&) = delete;
  OutputTarget& operator=(const OutputTarget&) = delete;

  [[nodiscard]] OutputKind kind() const noexcept { return kind_; }
  [[nodiscard]] bool in_place() const noexcept { return kind_ == OutputKind::kInPlace; }
  /// The path as the caller gave it (for messages).
  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  /// The file to open for writing: "<target>.part" or the target itself (in place).
  [[nodiscard]] const std::string& write_path() const noexcept { return write_path_; }
  /// The resolved final file (a symlink's target).
  [[nodiscard]] const std::string& final_path() const noexcept { return final_path_; }
  [[nodiscard]] bool committed() const noexcept { return committed_; }

  /// Makes the written bytes final: renames the ".part" (atomic) or does nothing (in place).
  /// Close the file first. Throws mvnav::OutputError naming path() when the rename fails.
  void commit();
  /// Drops an uncommitted ".part" (in place: nothing to undo). Also done by the destructor.
  void discard() noexcept;

 private:
  std::string path_;
  std::string final_path_;
  std::string write_path_;
  OutputKind kind_ = OutputKind::kNone;
  bool committed_ = false;
};

/// Writes `size` bytes as the whole of `path` through an OutputTarget (atomic for a file,
/// in place for a FIFO or device). Throws mvnav::OutputError naming `path`.
MVNAV_API void write_whole_file(const std::string& path, const void* data, std::size_t size);

/// Checks, before any slow work, that an output could be written at `path`: a FIFO, or a
/// path that is not a directory and whose directory exists. Throws mvnav::OutputError
/// "<label> '<path>': is a directory" or "<label> '<path>': directory '<dir>' does not exist".
MVNAV_API void check_output_path(const std::string& path, std::string_view label);

}  // namespace mvnav::io
