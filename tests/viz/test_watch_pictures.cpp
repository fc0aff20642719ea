// WatchPictures, a watch's pictures for one run: the outcome kept, the summary line, a run's
// problems as errors (a still past the end is the request's fault) or as warnings.
#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/viz/watch_pictures.hpp"

#include <fmt/format.h>

#include <memory>
#include <string>
#include <vector>

using namespace mvnav;
using namespace mvnav::viz;

namespace {

/// Writes nothing; names the stills it is given.
class NullSink final : public PictureSink {
 public:
  void video_frame(const RgbImage&) override {}
  std::string still(std::int64_t frame_index, const RgbImage&) override { return fmt::format("s{}", frame_index); }
  std::string finish_video() override { return ""; }
  void abandon_video() noexcept override {}
};

void offer(WatchPictures& pictures, const CliffWatch& watch, std::int64_t n) {
  MotionField field(watch.lut().setup().width_px, watch.lut().setup().height_px);
  field.reset(n, static_cast<double>(n) / 10.0, PictureType::kP, field.width_px(), field.height_px());
  GrayImage luma;
  PrecipiceReport report;
  report.frame_index = n;
  pictures.offer(field, luma, OdometryStep{}, watch, report);
}

const SnapshotWording kWording{"--snapshot", "--realtime", "run.mp4"};

}  // namespace

TEST_CASE("WatchPictures: stills of the frames asked for, the files in the summary", "[viz][watch-pictures]") {
  const CliffWatch watch(CameraSetup{}, {});
  CliffPictureParams p;
  p.snapshots = {1};
  WatchPictures pictures(p, std::make_unique<NullSink>(), watch);
  for (std::int64_t n = 0; n < 3; ++n) offer(pictures, watch, n);
  CHECK_NOTHROW(pictures.finish_or_throw(kWording));
  CHECK(pictures.finish().written == std::vector<std::string>{"s1"});
  CHECK(pictures.summary().rfind("pictures: 0 overlay frames, 1 snapshots, 0 frames left out", 0) == 0);
  CHECK(pictures.summary().find("; wrote s1") != std::string::npos);
}

TEST_CASE("WatchPictures: a still past the run's end is the request's error, or a warning", "[viz][watch-pictures]") {
  const CliffWatch watch(CameraSetup{}, {});
  CliffPictureParams p;
  p.snapshots = {5};
  {
    WatchPictures pictures(p, std::make_unique<NullSink>(), watch);
    offer(pictures, watch, 0);
    CHECK_THROWS_AS(pictures.finish_or_throw(kWording), FormatError);
  }
  WatchPictures pictures(p, std::make_unique<NullSink>(), watch);
  offer(pictures, watch, 0);
  offer(pictures, watch, 1);
  CHECK(pictures.finish_warnings(kWording) ==
        std::vector<std::string>{"--snapshot 5: 'run.mp4' has no such frame (the run's frames are 0..1)"});
}

TEST_CASE("describe: why a still is missing, in the caller's words", "[viz][watch-pictures]") {
  CHECK(describe({3, SnapshotProblem::Kind::kDropped}, 9, kWording) ==
        "--snapshot 3: frame 3 was dropped: the picture thread fell behind (ask for fewer pictures, or pace the input "
        "with --realtime)");
  CHECK(describe({4, SnapshotProblem::Kind::kNotDelivered}, 9, kWording) ==
        "--snapshot 4: frame 4 never reached the detector: the live input dropped it because processing fell behind "
        "(pace a file with --realtime)");
  CHECK(picture_summary({}, {}) ==
        "pictures: 0 overlay frames, 0 snapshots, 0 frames left out (picture thread behind), painting median 0.0 "
        "ms/frame");
}
