#pragma once
/// @file odometry_options.hpp  The odometry method's flags (VOdometryParams), shared by the
/// tools and settable in the --config setup file.
#include "mvnav/av/interval_encoder.hpp"
#include "mvnav/vodometry.hpp"

#include <CLI/CLI.hpp>

#include <optional>
#include <string>

namespace mvnav::tools {

struct OdometryFlags {
  std::string method = "planar";
  VOdometryParams params{};
  std::string filter = "mean";
  std::string row_weighting = "equal";
  bool keep_leaving_blocks = false;

  /// The params with the string-valued flags applied; validated (ConfigError names the flag).
  [[nodiscard]] VOdometryParams to_params() const;
};

/// mvnav-odom's frame selection and re-encoding (ReferenceIntervalController): which
/// camera frames the encoder compares, and the encoder's search range.
struct ReferenceIntervalFlags {
  /// "auto" (ReferenceIntervalController) or a fixed interval N >= 1 (1 = every frame: the
  /// input's own vectors are used, nothing is re-encoded).
  std::string reference_interval = "1";
  /// Longest interval of "auto", camera frames.
  int max_interval = 60;
  /// Motion search range of the re-encoder, px (0 = the codec's default).
  int me_range_px = 0;
  /// The input's encoder search range, px, for the at-limit warning (0 = by codec, see
  /// known_search_range_px()).
  double search_range_px = 0.0;

  /// True when pictures are re-encoded (auto, N > 1, or a re-encoder search range given).
  [[nodiscard]] bool reencodes() const { return reference_interval != "1" || me_range_px > 0; }
  [[nodiscard]] bool automatic() const { return reference_interval == "auto"; }
  /// The fixed interval (1 for auto). Throws ConfigError naming --reference-interval.
  [[nodiscard]] int fixed_interval() const;
  /// Checks the interval and, for auto, the controller's params (ConfigError).
  void validate() const;
  /// The re-encoder's options; nullopt when nothing is re-encoded.
  [[nodiscard]] std::optional<av::IntervalEncoderOptions> encoder_options() const;
};

/// Adds --reference-interval, --max-interval, --me-range-px, --search-range-px
/// (group "Reference interval and search range").
void add_reference_interval_flags(CLI::App& app, ReferenceIntervalFlags& flags);

/// Adds --method, --fw-bias, --bw-bias, --turn-bias, --threshold-px, --min-valid-blocks,
/// --eval-top-fraction, --filter, --keep-leaving-blocks (group "Odometry method").
void add_odometry_flags(CLI::App& app, OdometryFlags& flags);

}  // namespace mvnav::tools
