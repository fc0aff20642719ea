#pragma once
// Private: FIFOs, pipes and raw character devices read through our own poll() loop as
// libavformat custom I/O. FFmpeg's file protocol blocks in open(2) until a FIFO has a
// writer and in read(2) while the writer is silent; no interrupt callback reaches either.
extern "C" {
#include <libavformat/avio.h>
}

#include <chrono>
#include <memory>
#include <optional>
#include <string>

namespace mvnav::av::detail {

/// A file descriptor read in short poll() slices, so every wait checks an interrupt
/// callback. Never blocks in open: a FIFO is opened O_NONBLOCK. Move-only via unique_ptr.
class PolledInput {
 public:
  /// Opens `url` when it is one of ours and returns the input; nullptr for everything
  /// else. Ours: a FIFO, a "pipe:" / "pipe:N" URL (the fd is borrowed, not closed), or a
  /// character device read by a demuxer other than v4l2 (`v4l2`: it will be).
  /// Throws IoError naming the url when it is ours but cannot be opened.
  [[nodiscard]] static std::unique_ptr<PolledInput> open_if_stream(const std::string& url, bool v4l2);
  PolledInput(const PolledInput&) = delete;
  PolledInput& operator=(const PolledInput&) = delete;
  /// Frees the AVIOContext (after the format context that used it) and closes an owned fd.
  ~PolledInput();

  enum class Wait { kReady, kTimeout, kInterrupted };
  /// Waits until a byte can be read or the writer hung up, at most until `deadline`;
  /// `interrupt` (may be empty) is checked every slice.
  [[nodiscard]] Wait wait_readable(std::chrono::steady_clock::time_point deadline, AVIOInterruptCB interrupt) const;

  /// The AVIOContext for AVFormatContext::pb. Its reads wait in slices and return
  /// AVERROR_EXIT as soon as `interrupt` says so (set it before the first read).
  [[nodiscard]] AVIOContext* avio() const noexcept { return avio_; }
  void set_interrupt(AVIOInterruptCB interrupt) noexcept { interrupt_ = interrupt; }
  /// "FIFO", "pipe" or "character device".
  [[nodiscard]] const char* kind() const noexcept { return kind_; }

 private:
  PolledInput(int fd, bool owned, const char* kind);
  static int read_packet(void* opaque, std::uint8_t* buf, int size) noexcept;

  int fd_ = -1;
  bool owned_ = false;
  const char* kind_ = "";
  AVIOContext* avio_ = nullptr;
  AVIOInterruptCB interrupt_{nullptr, nullptr};
};

}  // namespace mvnav::av::detail
