#pragma once
/// @file precipice_options.hpp  The precipice detector's flags (PrecipiceParams), shared by
/// the tools and settable in the --config setup file. Unset flags take the chosen method's
/// defaults (PrecipiceParams{} / ::thesis() / ::slope()).
#include "mvnav/precipice.hpp"

#include <CLI/CLI.hpp>

#include <optional>
#include <string>

namespace mvnav::tools {

struct PrecipiceFlags {
  /// planar, held-reference, thesis or slope; empty: the odometry method's (planar for
  /// --method planar, held-reference for --method thesis).
  std::string method;
  std::optional<std::string> filter;
  std::optional<double> patch_ratio;
  std::optional<int> persistence_frames;
  std::optional<int> recovery_frames;
  std::optional<int> trend_frames;
  std::optional<double> slope_threshold_per_frame;
  std::optional<int> min_band_vectors;
  std::optional<int> max_skipped_frames;
  std::optional<double> max_frame_interval_s;
  std::optional<int> max_frame_gap_frames;
  std::optional<double> max_frame_age_s;
  std::optional<int> max_blind_frames;
  std::optional<int> forward_hold_frames;
  std::optional<int> max_mismatch_frames;
  std::optional<double> speedup_ratio;
  bool commanded_forward = false;

  /// The method's defaults with the given flags applied; validated (ConfigError names the
  /// flag). `odometry_method` ("planar" or "thesis") picks the method when none was given.
  [[nodiscard]] PrecipiceParams to_params(const std::string& odometry_method = "thesis") const;
  /// The method to_params() uses.
  [[nodiscard]] std::string resolved_method(const std::string& odometry_method) const {
    return !method.empty() ? method : odometry_method == "planar" ? "planar" : "held-reference";
  }
};

/// Adds --precipice-method, --patch-filter, --patch-ratio, --persistence-frames,
/// --recovery-frames, --trend-frames, --slope-threshold-per-frame, --min-band-vectors,
/// --max-skipped-frames, --max-frame-interval-s, --max-frame-gap-frames, --max-frame-age-s, --max-blind-frames,
/// --forward-hold-frames, --max-mismatch-frames, --commanded-forward (group "Precipice detection").
void add_precipice_flags(CLI::App& app, PrecipiceFlags& flags);

}  // namespace mvnav::tools
