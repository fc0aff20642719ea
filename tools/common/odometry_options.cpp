#include "odometry_options.hpp"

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

void add_reference_interval_flags(CLI::App& app, ReferenceIntervalFlags& f) {
  const char* group = "Reference interval and search range";
  app.add_option("--reference-interval", f.reference_interval,
                 "camera frames between the pictures the encoder compares: 1 = every frame (the input's own "
                 "vectors), N = every N-th frame, auto = chosen per step from the measured motion (a slow robot "
                 "gets longer steps: quarter-pel rounding shrinks relative to them). Other than 1, the input's "
                 "pictures are decoded and re-encoded with mpeg4 (quarter-pel); the CSV then has one row per "
                 "encoded frame")
      ->group(group)->capture_default_str();
  app.add_option("--max-interval", f.max_interval, "longest interval of --reference-interval auto, frames")
      ->check(CLI::Range(1, 100000))->group(group)->capture_default_str();
  app.add_option("--me-range-px", f.me_range_px,
                 "motion search range of the re-encoder, px (0 = codec default; > 0 re-encodes even at interval 1). "
                 "With --reference-interval auto the range is doubled (up to 64) when steps at interval 1 exceed "
                 "half of it")
      ->check(CLI::Range(0, 64))->group(group)->capture_default_str();
  app.add_option("--search-range-px", f.search_range_px,
                 "the input's encoder search range (an absolute limit on a vector), px, for the warning when more "
                 "than 20 % of the steps approach it (0 = by codec: h263 16; FFmpeg's mpeg4/mpeg1/2 search is "
                 "limited only by the frame and f_code, libx264's merange is around the predictor: no limit)")
      ->check(CLI::Range(0.0, 1024.0))->group(group)->capture_default_str();
}

void add_odometry_flags(CLI::App& app, OdometryFlags& f) {
  const char* group = "Odometry method";
  app.add_option("--method", f.method,
                 "estimation method: planar (robust rigid floor-motion fit per frame: forward and turn together, "
                 "so arcs; no calibration biases; a covariance per step) or thesis (virtual-square vote, LUT "
                 "translation, one motion per frame, biases)")
      ->check(CLI::IsMember({"thesis", "planar"}))
      ->group(group)->capture_default_str();
  app.add_option("--fw-bias", f.params.fw_bias, "FORWARD distance calibration factor (thesis rig: 0.97)")
      ->check(CLI::PositiveNumber)->group(group)->capture_default_str();
  app.add_option("--bw-bias", f.params.bw_bias, "BACKWARD distance calibration factor (thesis rig: 1.00)")
      ->check(CLI::PositiveNumber)->group(group)->capture_default_str();
  app.add_option("--turn-bias", f.params.turn_bias, "LEFT/RIGHT angle calibration factor (thesis rig: 0.75)")
      ->check(CLI::PositiveNumber)->group(group)->capture_default_str();
  app.add_option("--threshold-px", f.params.threshold_px, "outlier gate half-width around the mean hit point, px")
      ->check(CLI::PositiveNumber)->group(group)->capture_default_str();
  app.add_option("--min-valid-blocks", f.params.min_valid_blocks,
                 "fewer valid macroblocks than this make the frame STOP")
      ->check(CLI::Range(1, 100000))->group(group)->capture_default_str();
  app.add_option("--eval-top-fraction", f.params.eval_top_fraction,
                 "evaluated area starts at this fraction of the image height (0.5 = lower half)")
      ->check(CLI::Range(0.0, 0.99))->group(group)->capture_default_str();
  app.add_option("--filter", f.filter, "per-row and over-rows filter: mean or median")
      ->check(CLI::IsMember({"mean", "median"}))->group(group)->capture_default_str();
  app.add_option("--row-weighting", f.row_weighting,
                 "mean filter over MB rows: equal (thesis) or displacement (rows weighted by their mean vector "
                 "length, px: evens out the codec's sub-pel rounding)")
      ->check(CLI::IsMember({"equal", "displacement"}))->group(group)->capture_default_str();
  app.add_option("--leaving-tolerance-px", f.params.leaving_tolerance_px,
                 "a reference block may overhang the frame by this many px and still be used")
      ->check(CLI::Range(0.0, 64.0))->group(group)->capture_default_str();
  app.add_option("--value-gate-sigma", f.params.value_gate_sigma,
                 "drop vectors whose own estimate is this many robust sigmas from the frame's median "
                 "(0 = off, the thesis' behaviour)")
      ->check(CLI::Range(0.0, 1000.0))->group(group)->capture_default_str();
  app.add_flag("--keep-leaving-blocks", f.keep_leaving_blocks,
               "also use vectors whose reference block leaves the frame (the thesis' behaviour; "
               "encoders clip them)")
      ->group(group);
}

}  // namespace mvnav::tools
