#pragma once
/// @file truth_csv.hpp  Reads the simulator's truth CSV (header "frame,time_s,x_cm,y_cm,yaw_deg"
/// plus optional further columns, see mvnav/sim/simulator.hpp truth_csv_header), e.g. to draw
/// or score an estimated path against it.
#include "mvnav/export.hpp"
#include "mvnav/pose2.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace mvnav::io {

/// One truth row: the rotation centre's pose (m, rad) at a frame.
struct TruthRow {
  std::int64_t frame = 0;
  double time_s = 0.0;
  Pose2 pose{};
};

/// Reads the whole file. Columns are found by name (frame, time_s, x_cm, y_cm, yaw_deg;
/// others ignored). Throws IoError (cannot open) or FormatError naming the file, line and
/// column (missing column, non-numeric or non-finite value, no rows, frames not increasing).
[[nodiscard]] MVNAV_API std::vector<TruthRow> read_truth_csv(const std::string& path);
/// The poses of read_truth_csv(path), in its order (e.g. to draw the true path).
[[nodiscard]] MVNAV_API std::vector<Pose2> read_truth_poses(const std::string& path);

}  // namespace mvnav::io
