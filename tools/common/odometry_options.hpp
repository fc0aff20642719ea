#pragma once
/// @file odometry_options.hpp  The odometry method's flags (VOdometryParams), shared by the
/// tools and settable in the --config setup file.
#include "mvnav/vodometry.hpp"

#include <CLI/CLI.hpp>

#include <string>

namespace mvnav::tools {

struct OdometryFlags {
  std::string method = "thesis";
  VOdometryParams params{};
  std::string filter = "mean";
  std::string row_weighting = "equal";
  bool keep_leaving_blocks = false;

  /// The params with the string-valued flags applied; validated (ConfigError names the flag).
  [[nodiscard]] VOdometryParams to_params() const;
};

/// Adds --method, --fw-bias, --bw-bias, --turn-bias, --threshold-px, --min-valid-blocks,
/// --eval-top-fraction, --filter, --keep-leaving-blocks (group "Odometry method").
void add_odometry_flags(CLI::App& app, OdometryFlags& flags);

}  // namespace mvnav::tools
