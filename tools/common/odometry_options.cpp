#include "odometry_options.hpp"

#include "flag_group.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <charconv>

namespace mvnav::tools {

VOdometryParams OdometryFlags::to_params() const {
  VOdometryParams p = params;
  p.filter = filter == "median" ? RobustFilter::kMedian : RobustFilter::kMean;
  p.drop_leaving_blocks = !keep_leaving_blocks;
  p.row_weighting = row_weighting == "displacement" ? RowWeighting::kDisplacement : RowWeighting::kEqual;
  p.validate();
  return p;
}

int ReferenceIntervalFlags::fixed_interval() const {
  if (reference_interval == "auto") return 1;
  int n = 0;
  const char* b = reference_interval.data();
  const char* e = b + reference_interval.size();
  const auto [ptr, ec] = std::from_chars(b, e, n);
  if (ec != std::errc{} || ptr != e || n < 1 || n > 100000)
    throw ConfigError(fmt::format("--reference-interval {}: expected 'auto' or a whole number of frames 1..100000",
                                  reference_interval));
  return n;
}

void ReferenceIntervalFlags::validate() const {
  (void)fixed_interval();
  if (automatic()) ReferenceIntervalParams{.max_interval = max_interval}.validate();
}

std::optional<av::IntervalEncoderOptions> ReferenceIntervalFlags::encoder_options() const {
  if (!reencodes()) return std::nullopt;
  av::IntervalEncoderOptions e;
  e.automatic = automatic();
  e.fixed_interval = fixed_interval();
  e.controller = ReferenceIntervalParams{.max_interval = max_interval};
  e.me_range_px = me_range_px;
  return e;
}

void add_reference_interval_flags(CLI::App& app, ReferenceIntervalFlags& f) {
  const FlagGroup group(app, "Reference interval and search range");
  group.with_default("--reference-interval", f.reference_interval, R"(camera frames between the pictures the encoder
      compares: 1 = every frame (the input's own vectors), N = every N-th frame, auto = chosen per step from the
      measured motion (a slow robot gets longer steps: quarter-pel rounding shrinks relative to them). Other than 1,
      the input's pictures are decoded and re-encoded with mpeg4 (quarter-pel); the CSV then has one row per encoded
      frame)");
  group.with_default("--max-interval", f.max_interval, "longest interval of --reference-interval auto, frames")
      ->check(CLI::Range(1, 100000));
  group.with_default("--me-range-px", f.me_range_px, R"(motion search range of the re-encoder, px (0 = codec
      default; > 0 re-encodes even at interval 1). With --reference-interval auto the range is doubled (up to 64) when
      steps at interval 1 exceed half of it)")
      ->check(CLI::Range(0, 64));
  group.with_default("--search-range-px", f.search_range_px, R"(the input's encoder search range (an absolute limit
      on a vector), px, for the warning when more than 20 % of the steps approach it (0 = by codec: h263 16; FFmpeg's
      mpeg4/mpeg1/2 search is limited only by the frame and f_code, libx264's merange is around the predictor: no
      limit))")
      ->check(CLI::Range(0.0, 1024.0));
}

void add_odometry_flags(CLI::App& app, OdometryFlags& f) {
  const FlagGroup group(app, "Odometry method");
  group.with_default("--method", f.method, R"(estimation method: planar (robust rigid floor-motion fit per frame:
      forward and turn together, so arcs; no calibration biases; a covariance per step) or thesis (virtual-square
      vote, LUT translation, one motion per frame, biases))")
      ->check(CLI::IsMember({"thesis", "planar"}));
  group.with_default("--fw-bias", f.params.fw_bias, "FORWARD distance calibration factor (thesis rig: 0.97)")
      ->check(CLI::PositiveNumber);
  group.with_default("--bw-bias", f.params.bw_bias, "BACKWARD distance calibration factor (thesis rig: 1.00)")
      ->check(CLI::PositiveNumber);
  group.with_default("--turn-bias", f.params.turn_bias, "LEFT/RIGHT angle calibration factor (thesis rig: 0.75)")
      ->check(CLI::PositiveNumber);
  group.with_default("--threshold-px", f.params.threshold_px, R"(outlier gate half-width around the mean hit point,
      px)")
      ->check(CLI::PositiveNumber);
  group.with_default("--min-valid-blocks", f.params.min_valid_blocks, R"(fewer valid macroblocks than this make the
      frame STOP)")
      ->check(CLI::Range(1, 100000));
  group.with_default("--eval-top-fraction", f.params.eval_top_fraction, R"(evaluated area starts at this fraction of
      the image height (0.5 = lower half))")
      ->check(CLI::Range(0.0, 0.99));
  group.with_default("--filter", f.filter, "per-row and over-rows filter: mean or median")
      ->check(CLI::IsMember({"mean", "median"}));
  group.with_default("--row-weighting", f.row_weighting, R"(mean filter over MB rows: equal (thesis) or displacement
      (rows weighted by their mean vector length, px: evens out the codec's sub-pel rounding))")
      ->check(CLI::IsMember({"equal", "displacement"}));
  group.with_default("--leaving-tolerance-px", f.params.leaving_tolerance_px, R"(a reference block may overhang the
      frame by this many px and still be used)")
      ->check(CLI::Range(0.0, 64.0));
  group.with_default("--value-gate-sigma", f.params.value_gate_sigma, R"(drop vectors whose own estimate is this
      many robust sigmas from the frame's median (0 = off, the thesis' behaviour))")
      ->check(CLI::Range(0.0, 1000.0));
  group.flag("--keep-leaving-blocks", f.keep_leaving_blocks, R"(also use vectors whose reference block leaves the
      frame (the thesis' behaviour; encoders clip them))");
}

}  // namespace mvnav::tools
