#include "cliff_pictures.hpp"

#include "flag_group.hpp"
#include "picture_files.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cstdio>

namespace mvnav::tools {

void add_cliff_picture_flags(CLI::App& app, CliffPictureFlags& f) {
  const std::string group = "Pictures";
  const FlagGroup g(app, group);
  g.add("--overlay", f.overlay, R"(write the input video with the analysis drawn on it (macroblock grid, vectors
      coloured by vote, the 3x5 patches shaded by validity with their values, the WATCHING/WARNING/PANIC bars, state
      and reason) to this file (.mp4/.mkv/.avi). Painted on a separate thread: never delays a decision; frames it
      cannot keep up with are left out and counted (add --realtime to paint every frame of a file))");
  add_snapshot_flags(app, f, group);
  g.with_default("--overlay-scale", f.overlay_scale, R"(upscale factor of overlay and snapshots (0 = auto: about 640
      px wide))")
      ->check(CLI::Range(0, 8));
}

CliffPictures::CliffPictures(const CliffPictureFlags& flags, std::string input_path)
    : flags_(flags), input_path_(std::move(input_path)) {
  check_snapshot_flags(flags_);
}

void CliffPictures::start(const CliffWatch& watch, double frame_rate_hz) {
  if (!active() || pictures_) return;
  viz::CliffPictureParams p;
  p.video = !flags_.overlay.empty();
  p.snapshots = flags_.snapshots;
  p.snapshot_every = flags_.snapshot_every;
  p.style.scale = flags_.overlay_scale;
  pictures_.emplace(p, std::make_unique<PictureFiles>(flags_, input_path_, flags_.overlay, frame_rate_hz),
                    watch.lut().setup(), watch.layout(), watch.eval_top_fraction());
}

void CliffPictures::offer(av::LiveFrame& frame, const OdometryStep& step, const CliffWatch& watch,
                          const PrecipiceReport& report) {
  if (pictures_) pictures_->offer(frame.field, frame.luma, step, watch.classification(), report, watch.odometry());
}

std::string CliffPictures::message(const viz::SnapshotProblem& p, std::int64_t last_frame) const {
  using Kind = viz::SnapshotProblem::Kind;
  if (p.kind == Kind::kPastEnd)
    return fmt::format("--snapshot {}: '{}' has no such frame (the run's frames are 0..{})", p.frame, input_path_,
                       last_frame);
  if (p.kind == Kind::kDropped)
    return fmt::format("--snapshot {}: frame {} was dropped: the picture thread fell behind (ask for fewer pictures, "
                       "or pace the input with --realtime)", p.frame, p.frame);
  return fmt::format("--snapshot {}: frame {} never reached the detector: the live input dropped it because "
                     "processing fell behind (pace a file with --realtime)", p.frame, p.frame);
}

void CliffPictures::finish() {
  if (!pictures_) return;
  const viz::CliffPictureOutcome out = pictures_->finish();
  written_ = out.written;
  if (!out.error.empty()) throw OutputError(fmt::format("pictures: {}", out.error));
  for (const viz::SnapshotProblem& p : out.problems)
    if (p.kind == viz::SnapshotProblem::Kind::kPastEnd) throw FormatError(message(p, out.last_frame));
  if (!out.problems.empty()) throw OutputError(message(out.problems.front(), out.last_frame));
}

void CliffPictures::finish_quietly() noexcept {
  if (!pictures_) return;
  try {
    const viz::CliffPictureOutcome out = pictures_->finish();
    written_ = out.written;
    if (!out.error.empty()) fmt::print(stderr, "mvnav-cliff: warning: pictures: {}\n", out.error);
    for (const viz::SnapshotProblem& p : out.problems)
      fmt::print(stderr, "mvnav-cliff: warning: {}\n", message(p, out.last_frame));
  } catch (...) {
  }
}

std::string CliffPictures::summary() const {
  if (!active()) return {};
  const viz::CliffPictureStats ps = pictures_ ? pictures_->stats() : viz::CliffPictureStats{};
  return fmt::format("pictures: {} overlay frames, {} snapshots, {} frames left out (picture thread behind), "
                     "painting median {:.1f} ms/frame{}",
                     ps.overlay_frames, ps.snapshots, ps.dropped, ps.paint_median_ms,
                     written_.empty() ? "" : fmt::format("; wrote {}", fmt::join(written_, ", ")));
}

}  // namespace mvnav::tools
