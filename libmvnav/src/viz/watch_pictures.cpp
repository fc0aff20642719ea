#include "mvnav/viz/watch_pictures.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <utility>

namespace mvnav::viz {

WatchPictures::WatchPictures(const CliffPictureParams& params, std::unique_ptr<PictureSink> sink,
                             const CliffWatch& watch)
    : pictures_(params, std::move(sink), watch.lut().setup(), watch.layout(), watch.eval_top_fraction()) {}

void WatchPictures::offer(const MotionField& field, GrayImage& luma, const OdometryStep& step, const CliffWatch& watch,
                          const PrecipiceReport& report) {
  pictures_.offer(field, luma, step, watch.classification(), report, watch.odometry());
}

const CliffPictureOutcome& WatchPictures::finish() {
  if (!outcome_) outcome_ = pictures_.finish();
  return *outcome_;
}

void WatchPictures::finish_or_throw(const SnapshotWording& wording) {
  const CliffPictureOutcome& out = finish();
  if (!out.error.empty()) throw OutputError(fmt::format("pictures: {}", out.error));
  for (const SnapshotProblem& p : out.problems)
    if (p.kind == SnapshotProblem::Kind::kPastEnd) throw FormatError(describe(p, out.last_frame, wording));
  if (!out.problems.empty()) throw OutputError(describe(out.problems.front(), out.last_frame, wording));
}

std::vector<std::string> WatchPictures::finish_warnings(const SnapshotWording& wording) noexcept {
  std::vector<std::string> lines;
  try {
    const CliffPictureOutcome& out = finish();
    if (!out.error.empty()) lines.push_back(fmt::format("pictures: {}", out.error));
    for (const SnapshotProblem& p : out.problems) lines.push_back(describe(p, out.last_frame, wording));
  } catch (...) {
  }
  return lines;
}

std::string describe(const SnapshotProblem& p, std::int64_t last_frame, const SnapshotWording& w) {
  using Kind = SnapshotProblem::Kind;
  if (p.kind == Kind::kPastEnd)
    return fmt::format("{} {}: '{}' has no such frame (the run's frames are 0..{})", w.request, p.frame, w.input,
                       last_frame);
  if (p.kind == Kind::kDropped)
    return fmt::format("{} {}: frame {} was dropped: the picture thread fell behind (ask for fewer pictures, or "
                       "pace the input with {})", w.request, p.frame, p.frame, w.pace);
  return fmt::format("{} {}: frame {} never reached the detector: the live input dropped it because processing fell "
                     "behind (pace a file with {})", w.request, p.frame, p.frame, w.pace);
}

std::string WatchPictures::summary() const {
  return picture_summary(pictures_.stats(), outcome_ ? outcome_->written : std::vector<std::string>{});
}

std::string picture_summary(const CliffPictureStats& stats, const std::vector<std::string>& written) {
  return fmt::format("pictures: {} overlay frames, {} snapshots, {} frames left out (picture thread behind), "
                     "painting median {:.1f} ms/frame{}",
                     stats.overlay_frames, stats.snapshots, stats.dropped, stats.paint_median_ms,
                     written.empty() ? "" : fmt::format("; wrote {}", fmt::join(written, ", ")));
}

}  // namespace mvnav::viz
