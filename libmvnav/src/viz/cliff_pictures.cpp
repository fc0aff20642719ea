#include "mvnav/viz/cliff_pictures.hpp"

#include "mvnav/error.hpp"
#include "mvnav/geometry.hpp"
#include "mvnav/viz/cliff_overlay.hpp"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#ifdef __linux__
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

namespace mvnav::viz {

struct CliffPictures::Worker {
  struct Item {
    CliffPictureFrame frame;
    bool snapshot = false;
  };

  CliffPictureParams params;
  std::unique_ptr<PictureSink> sink;
  std::set<std::int64_t> requested;  // explicit snapshot frames (read-only after construction)
  std::optional<CliffOverlay> overlay;

  std::mutex mutex;
  std::condition_variable ready;
  std::deque<Item> queue;
  bool closed = false;
  bool finished = false;
  std::string error;  // first sink failure (the thread then discards frames)
  std::set<std::int64_t> dropped_snapshots;
  std::set<std::int64_t> done_snapshots;
  CliffPictureStats stats;
  std::vector<double> paint_ms;  // per painted frame: render + the sink's calls
  std::vector<std::string> written;
  std::int64_t last_frame = -1;  // decision loop only

  RgbImage canvas;
  std::thread thread;

  [[nodiscard]] bool is_snapshot(std::int64_t n) const noexcept {
    return requested.count(n) > 0 || (params.snapshot_every > 0 && n % params.snapshot_every == 0);
  }

  void push(CliffPictureFrame&& f) {
    {
      std::lock_guard lock(mutex);
      ++stats.submitted;
      if (closed || !error.empty()) return;
      if (queue.size() >= params.queue_frames) {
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
    if (params.video) {
      sink->video_frame(canvas);
      std::lock_guard lock(mutex);
      ++stats.overlay_frames;
    }
    if (item.snapshot) {
      const std::int64_t n = f.field.frame_index();
      const std::string path = sink->still(n, canvas);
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
    // Below the decision loop: on a busy CPU the decisions come first. Linux nice values
    // are per thread, and threads started from here (an encoder's) inherit it.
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
        sink->abandon_video();
        return;
      }
    }
  }

  /// Stops the thread after the queued frames and completes the video.
  void close() {
    {
      std::lock_guard lock(mutex);
      closed = true;
    }
    ready.notify_all();
    if (thread.joinable()) thread.join();
    if (finished) return;
    finished = true;
    if (!error.empty()) return;
    try {
      const std::string video = sink->finish_video();
      if (!video.empty()) written.push_back(video);
    } catch (const std::exception& e) {
      error = e.what();
      sink->abandon_video();
    }
  }

  [[nodiscard]] std::vector<SnapshotProblem> snapshot_problems() const {
    std::vector<SnapshotProblem> out;
    for (const std::int64_t n : requested) {
      if (done_snapshots.count(n) > 0) continue;
      const auto kind = n > last_frame                     ? SnapshotProblem::Kind::kPastEnd
                        : dropped_snapshots.count(n) > 0 ? SnapshotProblem::Kind::kDropped
                                                         : SnapshotProblem::Kind::kNotDelivered;
      out.push_back({n, kind});
    }
    return out;
  }
};

CliffPictures::CliffPictures(const CliffPictureParams& params, std::unique_ptr<PictureSink> sink,
                             const CameraSetup& setup, const PrecipiceLayout& layout, double eval_top_fraction)
    : worker_(std::make_unique<Worker>()) {
  if (params.queue_frames < 1) throw ConfigError("cliff pictures: queue_frames must be at least 1");
  if (!sink) throw ConfigError("cliff pictures: no picture sink");
  Worker& w = *worker_;
  w.params = params;
  w.sink = std::move(sink);
  w.requested.insert(params.snapshots.begin(), params.snapshots.end());
  w.overlay.emplace(derive_geometry(setup), layout, params.style, eval_top_fraction);
  Worker* raw = worker_.get();
  w.thread = std::thread([raw] { raw->run(); });
}

CliffPictures::~CliffPictures() {
  if (!worker_) return;
  try {
    worker_->close();
  } catch (...) {
  }
}

bool CliffPictures::wants(std::int64_t index) const noexcept {
  return worker_->params.video || worker_->is_snapshot(index);
}

void CliffPictures::submit(CliffPictureFrame&& frame) { worker_->push(std::move(frame)); }

void CliffPictures::offer(const MotionField& field, GrayImage& luma, const OdometryStep& step,
                          const Classification* classification, const PrecipiceReport& report,
                          const VOdometry& totals) {
  const std::int64_t n = field.frame_index();
  worker_->last_frame = n;
  if (!wants(n)) return;
  const Pose2& pose = totals.pose();
  const OdometryOverlayText text{n,           field.time_s(),      field.type(),       step.status,
                                 step.motion, step.valid_blocks,   step.forward_m,     step.yaw_rad,
                                 totals.distance_m(), totals.turn_rad(), pose.x_m, pose.y_m, pose.yaw_rad};
  submit({field, std::move(luma), classification != nullptr ? *classification : Classification{}, text, report});
}

CliffPictureOutcome CliffPictures::finish() {
  Worker& w = *worker_;
  w.close();
  return {w.error, w.snapshot_problems(), w.written, w.last_frame};
}

CliffPictureStats CliffPictures::stats() const {
  std::lock_guard lock(worker_->mutex);
  CliffPictureStats st = worker_->stats;
  std::vector<double> ms = worker_->paint_ms;
  if (!ms.empty()) {
    std::nth_element(ms.begin(), ms.begin() + static_cast<std::ptrdiff_t>(ms.size() / 2), ms.end());
    st.paint_median_ms = ms[ms.size() / 2];
  }
  return st;
}

}  // namespace mvnav::viz
