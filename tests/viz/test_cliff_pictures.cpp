// CliffPictures, the picture thread of a precipice watch, through a recording sink: what is
// handed over and painted, the stills asked for and the problems with them, the drop-oldest
// queue that keeps stills last, and a sink that fails.
#include "catch.hpp"

#include "mvnav/camera.hpp"
#include "mvnav/error.hpp"
#include "mvnav/precipice.hpp"
#include "mvnav/viz/cliff_pictures.hpp"

#include <condition_variable>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

using namespace mvnav;
using namespace mvnav::viz;

namespace {

/// Records what the picture thread passes on. With `gated`, the first call waits until
/// release(): the thread is then busy and the decision loop's frames pile up.
class RecordingSink final : public PictureSink {
 public:
  struct Log {
    std::mutex mutex;
    std::condition_variable cv;
    bool entered = false;
    bool released = true;
    int throw_at_frame = -1;  ///< video_frame() throws at this call (-1: never)
    std::vector<std::pair<int, int>> video_sizes;
    std::vector<std::int64_t> stills;
    bool abandoned = false;
  };

  explicit RecordingSink(Log& log) : log_(log) {}

  void video_frame(const RgbImage& frame) override {
    wait_gate();
    std::lock_guard lock(log_.mutex);
    if (static_cast<int>(log_.video_sizes.size()) == log_.throw_at_frame) throw std::runtime_error("disk full");
    log_.video_sizes.emplace_back(frame.width_px(), frame.height_px());
  }
  std::string still(std::int64_t frame_index, const RgbImage&) override {
    wait_gate();
    std::lock_guard lock(log_.mutex);
    log_.stills.push_back(frame_index);
    return "still_" + std::to_string(frame_index);
  }
  std::string finish_video() override {
    std::lock_guard lock(log_.mutex);
    return log_.video_sizes.empty() ? "" : "video";
  }
  void abandon_video() noexcept override {
    std::lock_guard lock(log_.mutex);
    log_.abandoned = true;
  }

 private:
  void wait_gate() {
    std::unique_lock lock(log_.mutex);
    log_.entered = true;
    log_.cv.notify_all();
    log_.cv.wait(lock, [&] { return log_.released; });
  }
  Log& log_;
};

struct Rig {
  CameraSetup setup{};
  PrecipiceDetector detector{setup};
  RecordingSink::Log log;

  CliffPictures start(const CliffPictureParams& p) {
    return {p, std::make_unique<RecordingSink>(log), setup, detector.layout(), 0.4};
  }
  /// Frame `n`: an empty field (a flat background) with its index.
  CliffPictureFrame frame(std::int64_t n) const {
    CliffPictureFrame f;
    f.field = MotionField(setup.width_px, setup.height_px);
    f.field.reset(n, static_cast<double>(n) / 10.0, PictureType::kP, setup.width_px, setup.height_px);
    f.report.frame_index = n;
    return f;
  }
  void offer(CliffPictures& pictures, std::int64_t n) const {
    const CliffPictureFrame f = frame(n);
    GrayImage luma(setup.width_px, setup.height_px);
    const VOdometry totals(setup);
    pictures.offer(f.field, luma, OdometryStep{}, nullptr, f.report, totals);
  }
  void hold() {
    std::lock_guard lock(log.mutex);
    log.released = false;
  }
  void wait_busy() {
    std::unique_lock lock(log.mutex);
    log.cv.wait(lock, [&] { return log.entered; });
  }
  void release() {
    {
      std::lock_guard lock(log.mutex);
      log.released = true;
    }
    log.cv.notify_all();
  }
};

}  // namespace

TEST_CASE("CliffPictures: with a video every frame is painted, and the stills asked for", "[viz][cliff-pictures]") {
  Rig rig;
  CliffPictureParams p;
  p.video = true;
  p.snapshots = {5, 2};
  p.queue_frames = 16;  // room for every frame: none dropped however slow the painting
  CliffPictures pictures = rig.start(p);
  for (std::int64_t n = 0; n < 8; ++n) {
    CHECK(pictures.wants(n));
    rig.offer(pictures, n);
  }
  const CliffPictureOutcome out = pictures.finish();
  CHECK(out.error.empty());
  CHECK(out.problems.empty());
  CHECK(out.last_frame == 7);
  CHECK(out.written == std::vector<std::string>{"still_2", "still_5", "video"});
  const CliffPictureStats st = pictures.stats();
  CHECK(st.submitted == 8);
  CHECK(st.overlay_frames == 8);
  CHECK(st.snapshots == 2);
  CHECK(st.dropped == 0);
  REQUIRE(rig.log.video_sizes.size() == 8);
  for (const auto& size : rig.log.video_sizes) CHECK(size == rig.log.video_sizes.front());
  CHECK(rig.log.video_sizes.front().first >= 640);  // auto scale: about 640 px wide
  CHECK(pictures.finish().written == out.written);  // idempotent
}

TEST_CASE("CliffPictures: stills only, a frame never offered and one past the end are problems",
          "[viz][cliff-pictures]") {
  Rig rig;
  CliffPictureParams p;
  p.snapshots = {1, 3, 20};
  p.snapshot_every = 4;
  p.queue_frames = 16;
  CliffPictures pictures = rig.start(p);
  CHECK_FALSE(pictures.wants(2));
  CHECK(pictures.wants(1));
  CHECK(pictures.wants(8));
  for (const std::int64_t n : {0, 1, 2, 4, 5, 6, 7, 8}) rig.offer(pictures, n);  // 3 dropped by the source
  const CliffPictureOutcome out = pictures.finish();
  CHECK(out.error.empty());
  CHECK(rig.log.stills == std::vector<std::int64_t>{0, 1, 4, 8});
  CHECK(rig.log.video_sizes.empty());
  REQUIRE(out.problems.size() == 2);
  CHECK(out.problems[0].frame == 3);
  CHECK(out.problems[0].kind == SnapshotProblem::Kind::kNotDelivered);
  CHECK(out.problems[1].frame == 20);
  CHECK(out.problems[1].kind == SnapshotProblem::Kind::kPastEnd);
  CHECK(pictures.stats().submitted == 4);
}

TEST_CASE("CliffPictures: a busy picture thread drops the oldest frames, stills last", "[viz][cliff-pictures]") {
  Rig rig;
  CliffPictureParams p;
  p.video = true;
  p.snapshots = {2};
  CliffPictures pictures = rig.start(p);
  rig.hold();
  pictures.submit(rig.frame(0));
  rig.wait_busy();  // painting frame 0, held in the sink
  for (std::int64_t n = 1; n <= 6; ++n) pictures.submit(rig.frame(n));
  // The queue holds 3: frames 1, 3 and 4 made way; frame 2 (a still) stayed.
  CHECK(pictures.stats().dropped == 3);
  rig.release();
  const CliffPictureOutcome out = pictures.finish();
  CHECK(out.problems.empty());
  CHECK(pictures.stats().overlay_frames == 4);
  CHECK(rig.log.stills == std::vector<std::int64_t>{2});
}

TEST_CASE("CliffPictures: a still dropped by a busy thread is a problem", "[viz][cliff-pictures]") {
  Rig rig;
  CliffPictureParams p;
  p.snapshots = {0, 1, 2, 3, 4};
  CliffPictures pictures = rig.start(p);
  rig.hold();
  rig.offer(pictures, 0);
  rig.wait_busy();
  for (std::int64_t n = 1; n <= 4; ++n) rig.offer(pictures, n);
  rig.release();
  const CliffPictureOutcome out = pictures.finish();
  REQUIRE(out.problems.size() == 1);
  CHECK(out.problems[0].frame == 1);
  CHECK(out.problems[0].kind == SnapshotProblem::Kind::kDropped);
  CHECK(rig.log.stills == std::vector<std::int64_t>{0, 2, 3, 4});
}

TEST_CASE("CliffPictures: a failing sink ends the pictures, not the watch", "[viz][cliff-pictures]") {
  Rig rig;
  rig.log.throw_at_frame = 2;
  CliffPictureParams p;
  p.video = true;
  CliffPictures pictures = rig.start(p);
  for (std::int64_t n = 0; n < 6; ++n) CHECK_NOTHROW(rig.offer(pictures, n));
  const CliffPictureOutcome out = pictures.finish();
  CHECK(out.error == "disk full");
  CHECK(rig.log.abandoned);
  CHECK(out.written.empty());
  CHECK(rig.log.video_sizes.size() == 2);
}

TEST_CASE("CliffPictures: refuses a sink it cannot use", "[viz][cliff-pictures]") {
  Rig rig;
  CliffPictureParams p;
  p.video = true;
  CHECK_THROWS_AS(CliffPictures(p, nullptr, rig.setup, rig.detector.layout(), 0.4), ConfigError);
  p.queue_frames = 0;
  CHECK_THROWS_AS(CliffPictures(p, std::make_unique<RecordingSink>(rig.log), rig.setup, rig.detector.layout(), 0.4),
                  ConfigError);
}
