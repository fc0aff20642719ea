#pragma once
/// @file snapshot_options.hpp  The --snapshot flags mvnav-odom and mvnav-cliff share, their
/// checks, and the snapshot file names.
#include <CLI/CLI.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace mvnav::tools {

struct SnapshotFlags {
  std::vector<std::int64_t> snapshots;  ///< --snapshot N (repeatable)
  std::int64_t snapshot_every = 0;      ///< --snapshot-every K (0 = off)
  std::string snapshot_dir = ".";       ///< --snapshot-dir DIR
  std::string snapshot_name = "{stem}_frame{frame}.png";  ///< --snapshot-name PATTERN

  [[nodiscard]] bool wants_snapshots() const noexcept { return !snapshots.empty() || snapshot_every > 0; }
};

/// Adds --snapshot, --snapshot-every, --snapshot-dir, --snapshot-name to `group`.
void add_snapshot_flags(CLI::App& app, SnapshotFlags& flags, const std::string& group);

/// Refuses a name without {frame} when several snapshots are asked for (ConfigError) and a
/// snapshot directory that does not exist (OutputError).
void check_snapshot_flags(const SnapshotFlags& flags);

/// DIR/NAME with {stem} = the input's file name without extension, {frame} = 6 digits.
[[nodiscard]] std::string snapshot_path(const SnapshotFlags& flags, const std::string& input_path,
                                        std::int64_t frame);

}  // namespace mvnav::tools
