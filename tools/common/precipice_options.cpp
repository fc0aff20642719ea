#include "precipice_options.hpp"

#include "flag_group.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

namespace mvnav::tools {

PrecipiceParams PrecipiceFlags::to_params(const std::string& odometry_method) const {
  const std::string m = resolved_method(odometry_method);
  PrecipiceParams p = m == "thesis"   ? PrecipiceParams::thesis()
                      : m == "slope"  ? PrecipiceParams::slope()
                      : m == "planar" ? PrecipiceParams::planar()
                                           : PrecipiceParams{};
  if (filter) p.filter = *filter == "mean" ? RobustFilter::kMean : RobustFilter::kMedian;
  if (patch_ratio) p.patch_ratio = *patch_ratio;
  if (persistence_frames) p.persistence_frames = *persistence_frames;
  if (recovery_frames) p.recovery_frames = *recovery_frames;
  if (trend_frames) p.trend_frames = *trend_frames;
  if (slope_threshold_per_frame) p.slope_threshold_per_frame = *slope_threshold_per_frame;
  if (min_band_vectors) p.min_vectors = *min_band_vectors;
  if (max_skipped_frames) p.max_skipped_frames = *max_skipped_frames;
  if (max_frame_interval_s) p.max_frame_interval_s = *max_frame_interval_s;
  if (max_frame_gap_frames) p.max_frame_gap_frames = *max_frame_gap_frames;
  if (max_frame_age_s) p.max_frame_age_s = *max_frame_age_s;
  if (max_blind_frames) p.max_blind_frames = *max_blind_frames;
  if (forward_hold_frames) p.forward_hold_frames = *forward_hold_frames;
  if (max_mismatch_frames) p.max_mismatch_frames = *max_mismatch_frames;
  if (speedup_ratio) p.speedup_ratio = *speedup_ratio;
  try {
    p.validate();
  } catch (const ConfigError& e) {
    throw ConfigError(fmt::format("precipice detection (--precipice-method {}): {}", m, e.what()));
  }
  return p;
}

void add_precipice_flags(CLI::App& app, PrecipiceFlags& f) {
  const FlagGroup g(app, "Precipice detection");
  g.add("--precipice-method", f.method, R"(planar (the default with --method planar: each patch judged against the
      floor motion the planar (v, w) estimate predicts there, on any path with a forward component; data lost after
      motion is PANIC, a stop is not), held-reference (the default with --method thesis: the thesis' bands and state
      machine on FORWARD frames with the reference step held while the edge is near, patch ratio 0.85; sees stair
      steps of 10 cm and more), thesis (the thesis' own rule: half of this frame's PANIC band average, mean filter),
      slope (thesis rule plus the least-squares slope trigger of Chapter VIII))")
      ->check(CLI::IsMember({"planar", "held-reference", "thesis", "slope"}));
  g.add("--patch-filter", f.filter, "patch value over its vectors: mean or median (default: the method's)")
      ->check(CLI::IsMember({"mean", "median"}));
  g.add("--patch-ratio", f.patch_ratio, R"(a patch is valid when its step is at least this fraction of the reference
      step, (0, 1] (default: the method's, thesis 0.5))");
  g.add("--persistence-frames", f.persistence_frames, "invalid frames in a row that raise a band's flag (3)");
  g.add("--recovery-frames", f.recovery_frames, "valid frames in a row that clear a raised flag (3)");
  g.add("--trend-frames", f.trend_frames, "values in each band's least-squares line, 2..64 (10)");
  g.add("--slope-threshold-per-frame", f.slope_threshold_per_frame, R"(slope method: a band is invalid when the
      slope of its value relative to the reference step is below minus this, per frame)");
  g.add("--min-band-vectors", f.min_band_vectors, R"(fewer non-zero vectors than this in the three bands while
      forward = danger (PANIC))");
  g.add("--max-skipped-frames", f.max_skipped_frames, R"(frames that may be missing between two fields while
      forward; more = danger (PANIC))");
  g.add("--max-frame-interval-s", f.max_frame_interval_s, R"(largest time between two fields while forward, s; more
      = danger (PANIC))");
  g.add("--max-frame-gap-frames", f.max_frame_gap_frames, R"(largest time between two frames while forward, in frame
      periods (3); more = danger (PANIC), raised while no frame comes, not only when the next one does)");
  g.add("--max-frame-age-s", f.max_frame_age_s, R"(oldest a frame may be (capture -> decision) while forward, s;
      older = danger (PANIC))");
  g.add("--max-blind-frames", f.max_blind_frames, R"(frames without vectors (I-frames) in a row that repeat the last
      judgement before they are danger)");
  g.add("--forward-hold-frames", f.forward_hold_frames, R"(frames a FORWARD belief outlives odometry STOP frames
      (then: too few vectors = danger))");
  g.add("--max-mismatch-frames", f.max_mismatch_frames, R"(commanded forward: frames in a row the odometry may say
      BACKWARD/LEFT/RIGHT before that is danger)");
  g.add("--speedup-ratio", f.speedup_ratio, R"(held-reference: a held reference is re-anchored when the PANIC band
      reads more than this times it and the near bands agree (the robot sped up), >= 1 (default 1.15; inf = never))");
  g.flag("--commanded-forward", f.commanded_forward, R"(the robot is commanded forward for the whole run: every
      frame is judged, and a frame that cannot be judged is danger)");
}

}  // namespace mvnav::tools
