#include "polled_input.hpp"

#include "mvnav/error.hpp"

extern "C" {
#include <libavutil/error.h>
#include <libavutil/mem.h>
}

#include <fmt/format.h>

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <new>

namespace mvnav::av::detail {
namespace {

// Each wait lasts at most this long before the interrupt callback is asked again: the
// bound on how late a stop, a deadline or a signal is noticed.
constexpr int kSliceMs = 20;
constexpr int kBufferBytes = 64 * 1024;

bool interrupted(const AVIOInterruptCB& cb) noexcept { return cb.callback != nullptr && cb.callback(cb.opaque) != 0; }

}  // namespace

std::unique_ptr<PolledInput> PolledInput::open_if_stream(const std::string& url, bool v4l2) {
  if (url.rfind("pipe:", 0) == 0) {
    int fd = 0;
    const char* first = url.data() + 5;
    const char* last = url.data() + url.size();
    if (first != last) {
      const auto [ptr, ec] = std::from_chars(first, last, fd);
      if (ec != std::errc() || ptr != last || fd < 0) return nullptr;  // not a number: FFmpeg's business
    }
    return std::unique_ptr<PolledInput>(new PolledInput(fd, false, "pipe"));
  }
  struct stat st {};
  if (::stat(url.c_str(), &st) != 0) return nullptr;
  const bool fifo = S_ISFIFO(st.st_mode);
  if (!fifo && !(S_ISCHR(st.st_mode) && !v4l2)) return nullptr;
  // O_NONBLOCK: a FIFO's open returns at once even without a writer (reads then poll).
  const int fd = ::open(url.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw IoError(fmt::format("cannot open '{}': {}", url, std::strerror(errno)));
  return std::unique_ptr<PolledInput>(new PolledInput(fd, true, fifo ? "FIFO" : "character device"));
}

PolledInput::PolledInput(int fd, bool owned, const char* kind) : fd_(fd), owned_(owned), kind_(kind) {
  auto* buffer = static_cast<unsigned char*>(av_malloc(kBufferBytes));
  if (buffer != nullptr) avio_ = avio_alloc_context(buffer, kBufferBytes, 0, this, &PolledInput::read_packet, nullptr, nullptr);
  if (avio_ == nullptr) {
    av_free(buffer);
    if (owned_) ::close(fd_);
    throw std::bad_alloc();
  }
  avio_->seekable = 0;
}

PolledInput::~PolledInput() {
  if (avio_ != nullptr) {
    av_freep(&avio_->buffer);  // the context may have replaced the buffer it was given
    avio_context_free(&avio_);
  }
  if (owned_ && fd_ >= 0) ::close(fd_);
}

PolledInput::Wait PolledInput::wait_readable(std::chrono::steady_clock::time_point deadline,
                                             AVIOInterruptCB interrupt) const {
  while (true) {
    if (interrupted(interrupt)) return Wait::kInterrupted;
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) return Wait::kTimeout;
    // A FIFO that never had a writer reports nothing (Linux): no POLLHUP before the first one.
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(std::min<long long>(left, kSliceMs)));
    if (r > 0) return Wait::kReady;  // data, hang-up or error: the read says which
    if (r < 0 && errno != EINTR) return Wait::kReady;
  }
}

int PolledInput::read_packet(void* opaque, std::uint8_t* buf, int size) noexcept {
  auto* self = static_cast<PolledInput*>(opaque);
  while (true) {
    pollfd p{self->fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, kSliceMs);
    if (r > 0) {
      // Only after poll said so: a FIFO before its first writer also reads 0 bytes.
      const ssize_t n = ::read(self->fd_, buf, static_cast<std::size_t>(size));
      if (n > 0) return static_cast<int>(n);
      if (n == 0) return AVERROR_EOF;
      if (errno != EAGAIN && errno != EINTR) return AVERROR(errno);
    } else if (r < 0 && errno != EINTR) {
      return AVERROR(errno);
    }
    if (interrupted(self->interrupt_)) return AVERROR_EXIT;
  }
}

}  // namespace mvnav::av::detail
