#pragma once
/// @file live_source.hpp  The live pipeline: a camera (V4L2 through libavdevice), any
/// libavformat URL, or a file -> motion fields with bounded latency.
///
/// A reader thread grabs and decodes frames. Raw frames (yuyv422, decoded mjpeg, ...) go
/// through MvEncoder (mpeg4 quarter-pel by default) and its zero-delay motion field; a
/// stream whose codec exports vectors (H.264 from a UVC camera, mpeg4 files) is decoded
/// directly, with no re-encode. Fields go into a drop-oldest queue of 1-2 frames: the
/// consumer always gets the newest, and a consumer that falls behind makes the queue drop
/// the oldest field, counted. Each field carries the time its frame was captured.
///
/// FIFOs, pipes ("pipe:N") and raw character devices are read through poll(): opening never
/// blocks waiting for a writer, every wait honours the timeouts, stop() and
/// LiveOptions::interrupt, and their frames are stamped when they arrive (their own
/// timestamps are synthetic, so a stalled writer would otherwise look like a steady stream).
///
/// Endings: a regular file that ends (complete) is the normal end (next() returns false).
/// Everything else that stops the stream -- a live stream's end, a read error, a file
/// shorter than its header says, no frame for `stall_timeout_s` -- throws StreamLost
/// naming the input: for a robot that is "stop", never "all clear".
#include "mvnav/av/mv_encoder.hpp"
#include "mvnav/error.hpp"
#include "mvnav/export.hpp"
#include "mvnav/image.hpp"
#include "mvnav/motion_field.hpp"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace mvnav::av {

using LiveClock = std::chrono::steady_clock;

/// The live input stopped mid-run (device gone, stream ended or stalled, truncated file).
class MVNAV_API StreamLost : public IoError {
 public:
  using IoError::IoError;
};

/// A bounded queue that never blocks its producer: pushing into a full queue drops the
/// oldest item and counts it. Thread-safe (one or more producers and consumers).
template <typename T>
class LatestQueue {
 public:
  enum class PopResult { kItem, kTimeout, kClosed };

  /// capacity >= 1 (ConfigError otherwise).
  explicit LatestQueue(std::size_t capacity) : capacity_(capacity) {
    if (capacity < 1) throw ConfigError("LatestQueue capacity must be at least 1");
  }

  /// Adds `value`; when full, first drops the oldest item. Returns false (and drops
  /// nothing) after close().
  bool push(T value) {
    {
      std::lock_guard lock(mutex_);
      if (closed_) return false;
      if (items_.size() >= capacity_) {
        items_.pop_front();
        ++dropped_;
      }
      items_.push_back(std::move(value));
      ++pushed_;
    }
    ready_.notify_one();
    return true;
  }

  /// Adds `value`, waiting while the queue is full (nothing is dropped): for a producer
  /// that may be held back, e.g. a file read as fast as its consumer allows. Returns false
  /// (and adds nothing) once close() was called, also while waiting.
  bool push_wait(T value) {
    {
      std::unique_lock lock(mutex_);
      space_.wait(lock, [&] { return closed_ || items_.size() < capacity_; });
      if (closed_) return false;
      items_.push_back(std::move(value));
      ++pushed_;
    }
    ready_.notify_one();
    return true;
  }

  /// Waits up to `timeout` for the oldest queued item. Items queued before close() are
  /// still delivered; kClosed only once the queue is closed and empty.
  template <typename Rep, typename Period>
  PopResult pop(T& out, std::chrono::duration<Rep, Period> timeout) {
    std::unique_lock lock(mutex_);
    if (!ready_.wait_for(lock, timeout, [&] { return !items_.empty() || closed_; })) return PopResult::kTimeout;
    if (items_.empty()) return PopResult::kClosed;
    out = std::move(items_.front());
    items_.pop_front();
    lock.unlock();
    space_.notify_one();
    return PopResult::kItem;
  }

  /// No more pushes; wakes every waiting consumer.
  void close() {
    {
      std::lock_guard lock(mutex_);
      closed_ = true;
    }
    ready_.notify_all();
    space_.notify_all();
  }

  [[nodiscard]] std::int64_t dropped() const {
    std::lock_guard lock(mutex_);
    return dropped_;
  }
  [[nodiscard]] std::int64_t pushed() const {
    std::lock_guard lock(mutex_);
    return pushed_;
  }
  [[nodiscard]] std::size_t size() const {
    std::lock_guard lock(mutex_);
    return items_.size();
  }

 private:
  std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::condition_variable space_;  // push_wait(): an item was taken or the queue closed
  std::deque<T> items_;
  std::int64_t dropped_ = 0;
  std::int64_t pushed_ = 0;
  bool closed_ = false;
};

/// How to open a live input.
struct MVNAV_API LiveOptions {
  /// Demuxer by name; empty = "v4l2" for /dev/video* (and other /dev/ nodes), else probe.
  std::string input_format{};
  /// Capture size to ask a camera for (both 0 = the camera's default).
  int width_px = 0;
  int height_px = 0;
  /// Frame rate to ask a camera for, Hz (0 = the camera's default).
  double frame_rate_hz = 0.0;
  /// The camera's pixel format or codec ("yuyv422", "mjpeg", "h264", ...; empty = default).
  std::string pixel_format{};
  /// Pace the input at its frame rate (a file then behaves like a camera).
  bool realtime = false;
  /// A regular file read without `realtime` delivers every field: the reader waits for the
  /// consumer instead of dropping the oldest, so a file is analysed frame by frame, as fast
  /// as the consumer goes, and two runs see the same frames (LiveSource::lossless() tells
  /// whether it applies). Cameras, URLs, FIFOs and paced files keep drop-oldest.
  bool lossless_files = false;
  /// Switch a V4L2 camera's automatic exposure, gain and white balance off.
  bool lock_controls = true;
  /// Fields held for the consumer, 1..2; more would be stale.
  int queue_frames = 1;
  /// No frame for this long after the first = StreamLost, s.
  double stall_timeout_s = 2.0;
  /// Opening (and the first frame) may take this long, s.
  double open_timeout_s = 10.0;
  /// The caller's cancel flag (nullptr = none), e.g. set by a SIGINT/SIGTERM handler (a
  /// lock-free atomic store is async-signal-safe). Once true, opening throws
  /// mvnav::Interrupted, next() returns false and the reader stops; every wait checks it
  /// at least every 20 ms. Must outlive the source.
  const std::atomic<bool>* interrupt = nullptr;
  /// Re-encode even a stream whose codec exports vectors (mvnav-capture: a file tuned
  /// for motion fields whatever the camera sends).
  bool force_reencode = false;
  /// Encoder for raw frames: codec, quality, GOP, search range, output file, threads.
  /// Its size and frame rate are taken from the input (sizes cropped to even).
  EncoderOptions encoder{};
  /// Raw-frame path with a set search range (encoder.me_range_px > 0) and no output file:
  /// when a field's median |motion| exceeds half the range, or more than 20 % of its
  /// evaluated area (rows below 0.4 H) is near it (mvnav::search_limit_share), the encoder is
  /// re-opened with double the range (at most 64 px) before the next frame, which is then
  /// an I-frame (odometry repeats the previous step over it). Counted in LiveStats. With an
  /// output file the range stays (the file must stay one stream).
  bool raise_search_range = true;
  /// Decoder threads (slice threads only).
  int decoder_threads = 1;
  /// End normally after this many frames (0 = no limit).
  std::int64_t max_frames = 0;
  /// Also deliver each frame's luma (LiveFrame::luma): one copy of the Y plane per frame
  /// on the reader thread. Off by default, so the live path stays cheap (for overlays).
  bool copy_luma = false;

  /// Throws ConfigError naming the field.
  void validate() const;
};

/// One delivered frame.
struct MVNAV_API LiveFrame {
  /// Its motion field: frame_index = capture sequence number from 0 (a gap = frames
  /// dropped before the consumer), time_s = stream time from the first frame; for
  /// arrival-stamped inputs (LiveSource::arrival_stamped()) the arrival time since the
  /// first frame's arrival, so a stall shows as a time gap.
  MotionField field;
  /// When the frame was captured: read from the device (FIFOs, pipes: when its last byte
  /// arrived; for --realtime files: when its paced arrival time came).
  LiveClock::time_point captured{};
  /// When its motion field was ready for the consumer.
  LiveClock::time_point ready{};
  /// Fields dropped before the consumer so far (the whole run).
  std::int64_t dropped_total = 0;
  /// With LiveOptions::copy_luma: the frame's luma, the field's size (the picture the
  /// vectors were computed on; empty when the decoded format has no 8-bit luma plane).
  /// Empty otherwise.
  GrayImage luma;

  /// Capture -> field ready, ms.
  [[nodiscard]] double pipeline_latency_ms() const noexcept {
    return std::chrono::duration<double, std::milli>(ready - captured).count();
  }
  /// Capture -> `now`, ms (e.g. when a decision was made).
  [[nodiscard]] double latency_ms(LiveClock::time_point now = LiveClock::now()) const noexcept {
    return std::chrono::duration<double, std::milli>(now - captured).count();
  }
};

/// Counters of a running source.
struct LiveStats {
  std::int64_t frames_captured = 0;   ///< frames turned into fields by the reader
  std::int64_t frames_delivered = 0;  ///< fields handed to the consumer
  std::int64_t frames_dropped = 0;    ///< fields dropped because the consumer was behind
  /// The raw-frame encoder's current search range, px (0 = codec default or no re-encode).
  int me_range_px = 0;
  /// Times the encoder was re-opened with a doubled range (LiveOptions::raise_search_range).
  std::int64_t search_range_raises = 0;
};

/// Camera / URL / file -> motion fields, newest first. Not copyable or movable (owns a
/// thread); next() and finish() from one consumer thread, stop() from any thread.
class MVNAV_API LiveSource {
 public:
  /// Opens `input` and starts the reader thread. Throws IoError (missing or busy device,
  /// cannot open), ConfigError (bad options, unsupported pixel format or size),
  /// DecodeError (no decoder), each naming the input.
  LiveSource(const std::string& input, const LiveOptions& options = {});
  LiveSource(const LiveSource&) = delete;
  LiveSource& operator=(const LiveSource&) = delete;
  /// Stops the reader; an unfinished encoder output file is deleted. Never hangs: a
  /// reader blocked in a read that cannot be interrupted (a stalled pipe) is left to end
  /// on its own after `stall_timeout_s` (it owns its share of the state).
  ~LiveSource();

  /// Waits for the newest field. true: `out` holds it. false: the input ended normally
  /// (a complete file, or after stop() or LiveOptions::interrupt). Throws StreamLost when
  /// the stream stopped mid-run (see the file comment), other mvnav::Error kinds for
  /// decode failures.
  bool next(LiveFrame& out);
  /// What next_until() got.
  enum class Next { kFrame, kEnd, kTimeout };
  /// next() that waits only until `deadline`: kFrame (`out` holds it), kEnd (as next()
  /// returning false) or kTimeout (no frame by then; the stream is not lost yet). Throws
  /// as next(); StreamLost comes `stall_timeout_s` after the last delivered frame
  /// (`open_timeout_s` after opening, before the first), however the waits are cut up.
  /// For a consumer that must act while the input is silent.
  Next next_until(LiveFrame& out, LiveClock::time_point deadline);
  /// Asks the reader to stop; next() then returns false. Thread-safe, idempotent.
  void stop() noexcept;
  /// Stops the reader (waiting up to `stall_timeout_s`), and completes the encoder's
  /// output file (renamed from ".part"). Throws IoError when the file cannot be finished.
  void finish();

  [[nodiscard]] const std::string& input() const noexcept;
  /// e.g. "v4l2 camera '/dev/video0': rawvideo yuyv422 640x480 at 30 Hz, re-encoded with mpeg4".
  [[nodiscard]] std::string description() const;
  /// One line per automatic camera control (empty for files and URLs).
  [[nodiscard]] const std::vector<std::string>& control_report() const noexcept;
  /// FFmpeg's name of the codec whose vectors are delivered: the stream's, or the encoder's
  /// when raw frames are re-encoded ("mpeg4", "h264", ...).
  [[nodiscard]] std::string codec_name() const;
  [[nodiscard]] bool is_camera() const noexcept;
  /// True when raw frames go through the encoder (false: vectors decoded directly).
  [[nodiscard]] bool reencodes() const noexcept;
  /// True when frame times are arrival times (FIFOs, pipes, raw character devices).
  [[nodiscard]] bool arrival_stamped() const noexcept;
  /// True when every field is delivered (LiveOptions::lossless_files on a regular file read
  /// without pacing): frame ages and gaps between deliveries then say nothing about the scene.
  [[nodiscard]] bool lossless() const noexcept;
  [[nodiscard]] int width_px() const noexcept;
  [[nodiscard]] int height_px() const noexcept;
  [[nodiscard]] double frame_rate_hz() const noexcept;
  [[nodiscard]] LiveStats stats() const;

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;  // shared with the reader thread
};

}  // namespace mvnav::av
