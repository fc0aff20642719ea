#include "odometry_options.hpp"

namespace mvnav::tools {

VOdometryParams OdometryFlags::to_params() const {
  VOdometryParams p = params;
  p.filter = filter == "median" ? RobustFilter::kMedian : RobustFilter::kMean;
  p.drop_leaving_blocks = !keep_leaving_blocks;
  p.row_weighting = row_weighting == "displacement" ? RowWeighting::kDisplacement : RowWeighting::kEqual;
  p.validate();
  return p;
}

void add_odometry_flags(CLI::App& app, OdometryFlags& f) {
  const char* group = "Odometry method";
  app.add_option("--method", f.method,
                 "estimation method: thesis (virtual-square vote, LUT translation, one motion per frame) or "
                 "planar (EXPERIMENTAL: robust rigid floor-motion fit, forward, lateral and turn together, no biases; "
                 "not yet tuned on encoder fields, see the README)")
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
