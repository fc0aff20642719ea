#include "cliff_pictures.hpp"

#include "cli_common.hpp"

#include "mvnav/av/video_writer.hpp"
#include "mvnav/error.hpp"
#include "mvnav/geometry.hpp"
#include "mvnav/viz/cliff_overlay.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <filesystem>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#ifdef __linux__
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

namespace mvnav::tools {

namespace {

av::RgbView view_of(const viz::RgbImage& img) {
  return av::RgbView{img.width_px(), img.height_px(), img.data(), img.stride_bytes()};
}

/// Frames waiting for the picture thread; more means older pictures, not more safety.
constexpr std::size_t kQueueFrames = 3;

}  // namespace

void add_cliff_picture_flags(CLI::App& app, CliffPictureFlags& f) {
  const std::string g = "Pictures";
  app.add_option("--overlay", f.overlay,
                 "write the input video with the analysis drawn on it (macroblock grid, vectors coloured by vote, "
                 "the 3x5 patches shaded by validity with their values, the WATCHING/WARNING/PANIC bars, state and "
                 "reason) to this file (.mp4/.mkv/.avi). Painted on a separate thread: never delays a decision; "
                 "frames it cannot keep up with are left out and counted (add --realtime to paint every frame of a file)")
      ->group(g);
  add_snapshot_flags(app, f, g);
  app.add_option("--overlay-scale", f.overlay_scale,
                 "upscale factor of overlay and snapshots (0 = auto: about 640 px wide)")
      ->check(CLI::Range(0, 8))
      ->capture_default_str()
      ->group(g);
}

struct CliffPictures::Worker {
  struct Item {
    CliffPictureFrame frame;
    bool snapshot = false;
  };

  CliffPictureFlags flags;
  std::string input_path;
  std::set<std::int64_t> requested;  // explicit --snapshot frames (read-only after construction)
  std::optional<viz::CliffOverlay> overlay;
  double frame_rate_hz = 10.0;

  std::mutex mutex;
  std::condition_variable ready;
  std::deque<Item> queue;
  bool closed = false;
  std::string error;                 // first write failure (the thread then discards frames)
  std::set<std::int64_t> dropped_snapshots;
  std::set<std::int64_t> done_snapshots;
  CliffPictureStats stats;
  std::vector<double> paint_ms;  // per painted frame: render + convert + queue/encode + PNG
  std::vector<std::string> written;

  std::unique_ptr<av::VideoWriter> video;
  viz::RgbImage canvas;
  std::thread thread;

  [[nodiscard]] bool is_snapshot(std::int64_t n) const noexcept {
    return requested.count(n) > 0 || (flags.snapshot_every > 0 && n % flags.snapshot_every == 0);
  }

  std::string snapshot_path(std::int64_t frame) const { return tools::snapshot_path(flags, input_path, frame); }

  void push(CliffPictureFrame&& f) {
    {
      std::lock_guard lock(mutex);
      ++stats.submitted;
      if (closed || !error.empty()) return;
      if (queue.size() >= kQueueFrames) {
        auto victim = queue.begin();  // the oldest frame that is not a snapshot, else the oldest
        for (auto it = queue.begin(); it != queue.end(); ++it)
          if (!it->snapshot) {
            victim = it;
            break;
          }
        if (victim->snapshot) dropped_snapshots.insert(victim->frame.field.frame_index());
        queue.erase(victim);
        ++stats.dropped;
      }
      const bool snap = is_snapshot(f.field.frame_index());
      queue.push_back(Item{std::move(f), snap});
    }
    ready.notify_one();
  }

  void paint(const Item& item) {
    const auto t0 = std::chrono::steady_clock::now();
    const CliffPictureFrame& f = item.frame;
    overlay->render(f.luma, f.field, &f.classification, f.text, f.report, canvas);
    if (!flags.overlay.empty()) {
      if (!video) {
        av::VideoWriterOptions o;
        o.frame_rate_hz = frame_rate_hz > 0 ? frame_rate_hz : 10.0;
        o.threads = 1;
        o.background = true;
        video = std::make_unique<av::VideoWriter>(flags.overlay, canvas.width_px(), canvas.height_px(), o);
      }
      video->write(view_of(canvas));
      std::lock_guard lock(mutex);
      ++stats.overlay_frames;
    }
    if (item.snapshot) {
      const std::int64_t n = f.field.frame_index();
      const std::string path = snapshot_path(n);
      av::write_png_rgb(path, view_of(canvas));
      std::lock_guard lock(mutex);
      ++stats.snapshots;
      done_snapshots.insert(n);
      written.push_back(path);
    }
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::lock_guard lock(mutex);
    paint_ms.push_back(ms);
  }

  void run() noexcept {
#ifdef __linux__
    // Below the frame loop: on a busy CPU the decisions come first. Linux nice values are
    // per thread, and the video encoder's thread (started from here) inherits it.
    (void)setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 10);
#endif
    for (;;) {
      Item item;
      {
        std::unique_lock lock(mutex);
        ready.wait(lock, [&] { return closed || !queue.empty(); });
        if (queue.empty()) return;
        item = std::move(queue.front());
        queue.pop_front();
      }
      try {
        paint(item);
      } catch (const std::exception& e) {
        std::lock_guard lock(mutex);
        error = e.what();
        queue.clear();
        video.reset();  // deletes the partial file
        return;
      }
    }
  }

  /// Stops the thread after the queued frames and completes the video; returns the error.
  std::string close() {
    {
      std::lock_guard lock(mutex);
      closed = true;
    }
    ready.notify_all();
    if (thread.joinable()) thread.join();
    if (error.empty() && video) {
      try {
        video->finish();
        written.push_back(flags.overlay);
      } catch (const std::exception& e) {
        error = e.what();
        video.reset();
      }
    }
    return error;
  }

  /// Problems with the requested snapshots, first the kind of FormatError ones.
  std::vector<std::pair<bool, std::string>> snapshot_problems(std::int64_t last_frame) const {
    std::vector<std::pair<bool, std::string>> out;
    for (const std::int64_t n : requested) {
      if (done_snapshots.count(n) > 0) continue;
      if (n > last_frame)
        out.emplace_back(true, fmt::format("--snapshot {}: '{}' has no such frame (the run's frames are 0..{})", n,
                                           input_path, last_frame));
      else if (dropped_snapshots.count(n) > 0)
        out.emplace_back(false, fmt::format("--snapshot {}: frame {} was dropped: the picture thread fell behind "
                                            "(ask for fewer pictures, or pace the input with --realtime)",
                                            n, n));
      else
        out.emplace_back(false, fmt::format("--snapshot {}: frame {} never reached the detector: the live input "
                                            "dropped it because processing fell behind (pace a file with --realtime)",
                                            n, n));
    }
    return out;
  }
};

CliffPictures::CliffPictures(const CliffPictureFlags& flags, const std::string& input_path)
    : flags_(flags), input_path_(input_path) {
  check_snapshot_flags(flags_);
}

CliffPictures::~CliffPictures() {
  if (worker_) (void)worker_->close();
}

void CliffPictures::start(const CameraSetup& setup, const PrecipiceLayout& layout, double eval_top_fraction,
                          double frame_rate_hz) {
  if (!active() || worker_) return;
  auto w = std::make_unique<Worker>();
  w->flags = flags_;
  w->input_path = input_path_;
  w->requested.insert(flags_.snapshots.begin(), flags_.snapshots.end());
  w->frame_rate_hz = frame_rate_hz;
  viz::OverlayStyle style;
  style.scale = flags_.overlay_scale;
  w->overlay.emplace(derive_geometry(setup), layout, style, eval_top_fraction);
  Worker* raw = w.get();
  w->thread = std::thread([raw] { raw->run(); });
  worker_ = std::move(w);
}

bool CliffPictures::wants(std::int64_t index) const noexcept {
  return worker_ && (!flags_.overlay.empty() || worker_->is_snapshot(index));
}

void CliffPictures::submit(CliffPictureFrame&& frame) {
  if (worker_) worker_->push(std::move(frame));
}

void CliffPictures::offer(av::LiveFrame& frame, const OdometryStep& step, const Classification* classification,
                          const PrecipiceReport& report, const VOdometry& totals) {
  last_frame_ = frame.field.frame_index();
  if (!wants(last_frame_)) return;
  const Pose2& pose = totals.pose();
  viz::OdometryOverlayText text{last_frame_,         frame.field.time_s(), frame.field.type(), step.status,
                                step.motion,         step.valid_blocks,    step.forward_m,     step.yaw_rad,
                                totals.distance_m(), totals.turn_rad(),    pose.x_m,           pose.y_m,
                                pose.yaw_rad};
  submit({frame.field, std::move(frame.luma), classification != nullptr ? *classification : Classification{}, text,
          report});
}

std::string CliffPictures::summary() const {
  if (!active()) return {};
  const CliffPictureStats ps = stats();
  return fmt::format("pictures: {} overlay frames, {} snapshots, {} frames left out (picture thread behind), "
                     "painting median {:.1f} ms/frame{}",
                     ps.overlay_frames, ps.snapshots, ps.dropped, ps.paint_median_ms,
                     written_.empty() ? "" : fmt::format("; wrote {}", fmt::join(written_, ", ")));
}

void CliffPictures::finish() {
  const std::int64_t last_frame = last_frame_;
  if (!worker_) {
    if (!flags_.snapshots.empty())
      throw FormatError(fmt::format("--snapshot {}: '{}' delivered no frames", flags_.snapshots.front(), input_path_));
    return;
  }
  const std::string err = worker_->close();
  written_ = worker_->written;
  if (!err.empty()) throw OutputError(fmt::format("pictures: {}", err));
  const auto problems = worker_->snapshot_problems(last_frame);
  for (const auto& [format, msg] : problems)
    if (format) throw FormatError(msg);
  if (!problems.empty()) throw OutputError(problems.front().second);
}

void CliffPictures::finish_quietly() noexcept {
  const std::int64_t last_frame = last_frame_;
  if (!worker_) return;
  try {
    const std::string err = worker_->close();
    written_ = worker_->written;
    if (!err.empty()) fmt::print(stderr, "mvnav-cliff: warning: pictures: {}\n", err);
    for (const auto& [format, msg] : worker_->snapshot_problems(last_frame))
      fmt::print(stderr, "mvnav-cliff: warning: {}\n", msg);
  } catch (...) {
  }
}

CliffPictureStats CliffPictures::stats() const {
  if (!worker_) return {};
  std::lock_guard lock(worker_->mutex);
  CliffPictureStats st = worker_->stats;
  std::vector<double> ms = worker_->paint_ms;
  if (!ms.empty()) {
    std::nth_element(ms.begin(), ms.begin() + static_cast<std::ptrdiff_t>(ms.size() / 2), ms.end());
    st.paint_median_ms = ms[ms.size() / 2];
  }
  return st;
}

}  // namespace mvnav::tools
