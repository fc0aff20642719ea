#include "mvnav/io/frame_stream.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <thread>
#include <unistd.h>

namespace mvnav::io {

FrameStream::FrameStream(std::string path) : path_(std::move(path)) {
  std::error_code ec;
  fifo_ = std::filesystem::is_fifo(path_, ec);
  service();
}

FrameStream::~FrameStream() {
  if (fd_ >= 0) ::close(fd_);
}

void FrameStream::service() {
  if (fd_ < 0 && !reader_gone_) {
    // A FIFO opens non-blocking for writing only once a reader has it open (ENXIO before).
    fd_ = ::open(path_.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC | (fifo_ ? 0 : O_CREAT | O_TRUNC), 0644);
    if (fd_ < 0 && !(fifo_ && errno == ENXIO))
      throw OutputError(fmt::format("'{}': cannot open: {}", path_, std::strerror(errno)));
  }
  push();
}

void FrameStream::write(std::span<const std::uint8_t> frame) {
  pending_.assign(frame.begin(), frame.end());
  pending_at_ = 0;
  push();
}

void FrameStream::push() {
  while (fd_ >= 0 && pending_at_ < pending_.size()) {
    const ssize_t n = ::write(fd_, pending_.data() + pending_at_, pending_.size() - pending_at_);
    if (n > 0) {
      pending_at_ += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) return;  // the reader is slow: later
    // The reader went away (EPIPE) or the file failed: stop writing for good.
    error_ = n < 0 ? std::strerror(errno) : "short write";
    ::close(fd_);
    fd_ = -1;
    reader_gone_ = true;
    pending_.clear();
    pending_at_ = 0;
  }
  if (pending_at_ >= pending_.size()) {
    pending_.clear();
    pending_at_ = 0;
  }
}

void FrameStream::close(std::chrono::milliseconds drain) {
  constexpr auto kSlice = std::chrono::milliseconds(10);
  for (auto waited = std::chrono::milliseconds(0); waited < drain && fd_ >= 0 && !pending_.empty(); waited += kSlice) {
    std::this_thread::sleep_for(kSlice);
    push();
  }
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

}  // namespace mvnav::io
