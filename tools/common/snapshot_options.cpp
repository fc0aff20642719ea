#include "snapshot_options.hpp"

#include "cli_common.hpp"
#include "flag_group.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <filesystem>
#include <system_error>

namespace mvnav::tools {

void add_snapshot_flags(CLI::App& app, SnapshotFlags& f, const std::string& group) {
  const FlagGroup g(app, group);
  g.add("--snapshot", f.snapshots, "write the overlay of frame N (display order, from 0) as PNG; repeatable")
      ->check(CLI::NonNegativeNumber);
  g.add("--snapshot-every", f.snapshot_every, "write the overlay of every K-th frame (0, K, 2K, ...) as PNG")
      ->check(CLI::PositiveNumber);
  g.with_default("--snapshot-dir", f.snapshot_dir, "directory for the snapshots (must exist)");
  g.with_default("--snapshot-name", f.snapshot_name, R"(snapshot file name; {stem} = input file name without
      extension, {frame} = frame number (6 digits))");
}

void check_snapshot_flags(const SnapshotFlags& f) {
  if (f.snapshot_name.find("{frame}") == std::string::npos && (f.snapshot_every > 0 || f.snapshots.size() > 1))
    throw ConfigError(fmt::format("--snapshot-name '{}' has no {{frame}}: several snapshots would overwrite each other",
                                  f.snapshot_name));
  if (f.wants_snapshots()) {
    std::error_code ec;
    if (!std::filesystem::is_directory(f.snapshot_dir, ec))
      throw OutputError(fmt::format("--snapshot-dir '{}' is not an existing directory", f.snapshot_dir));
  }
}

std::string snapshot_path(const SnapshotFlags& f, const std::string& input_path, std::int64_t frame) {
  // One left-to-right pass: text substituted in (a stem that itself reads "{stem}") is never
  // searched again.
  const std::string& in = f.snapshot_name;
  const std::string stem = std::filesystem::path(input_path).stem().string();
  std::string name;
  for (std::size_t i = 0; i < in.size();) {
    if (in.compare(i, 6, "{stem}") == 0) {
      name += stem, i += 6;
    } else if (in.compare(i, 7, "{frame}") == 0) {
      name += fmt::format("{:06d}", frame), i += 7;
    } else {
      name += in[i++];
    }
  }
  return (std::filesystem::path(f.snapshot_dir) / name).string();
}

}  // namespace mvnav::tools
