#pragma once
/// @file frame_stream.hpp  Raw frames to a FIFO or a file, never blocking the caller: a
/// real-time producer (a simulated camera) keeps its clock while a reader is slow or gone.
/// A FIFO is opened once a reader has it open (before that, frames cannot be taken); a frame
/// is written over as many service() calls as the reader needs, and the next one is taken
/// only once it is out. A reader that goes away (EPIPE) ends the writing for good; the
/// producer goes on. Ignore SIGPIPE in a program that writes to a FIFO. POSIX; not
/// thread-safe.
#include "mvnav/export.hpp"

#include <chrono>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace mvnav::io {

class MVNAV_API FrameStream {
 public:
  /// A FIFO at `path` (opened without blocking once a reader is there) or a regular file,
  /// created or truncated now. Throws OutputError "'PATH': cannot open: ..." when it cannot
  /// be opened (other than a FIFO without a reader).
  explicit FrameStream(std::string path);
  ~FrameStream();
  FrameStream(const FrameStream&) = delete;
  FrameStream& operator=(const FrameStream&) = delete;

  /// Opens a FIFO whose reader has come, then writes what the reader takes of the pending
  /// frame. Never blocks; throws as the constructor.
  void service();
  /// Open with no frame pending: write() may take a frame now.
  [[nodiscard]] bool ready() const noexcept { return fd_ >= 0 && pending_.empty(); }
  /// Takes `frame` (copied) and writes what it can. Precondition: ready().
  void write(std::span<const std::uint8_t> frame);
  /// Gives a slow reader up to `drain` for the pending frame, then closes (EOF for the reader).
  void close(std::chrono::milliseconds drain = std::chrono::milliseconds(1000));

  [[nodiscard]] bool is_fifo() const noexcept { return fifo_; }
  /// Why writing stopped early ("" while it did not), e.g. "Broken pipe".
  [[nodiscard]] const std::string& error() const noexcept { return error_; }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

 private:
  void push();
  std::string path_;
  bool fifo_ = false;
  int fd_ = -1;
  bool reader_gone_ = false;
  std::vector<std::uint8_t> pending_;  // the rest of the frame being written
  std::size_t pending_at_ = 0;
  std::string error_;
};

}  // namespace mvnav::io
