#pragma once
/// @file batch.hpp  Many recordings at once: the jobs spread over threads, each recording's
/// truth file found next to it and scored (APE/RPE), and the summary table as CSV and
/// Markdown. What `mvnav-odom A.mp4 B.mp4 ... --jobs N --output-dir DIR` runs.
#include "mvnav/export.hpp"
#include "mvnav/io/truth_csv.hpp"
#include "mvnav/odometry_run.hpp"
#include "mvnav/pose2.hpp"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace mvnav::io {

/// Runs job(i) for i in [0, count) on `jobs` threads (>= 1; clamped to count), each index
/// once; `done(i)` is called (serialised) after each job. Every job runs even when one
/// throws; the first exception, by index, is rethrown at the end.
MVNAV_API void run_jobs(int jobs, std::size_t count, const std::function<void(std::size_t)>& job,
              const std::function<void(std::size_t)>& done = {});

/// `NAME_truth.csv` in the directory of `video` (NAME = the video's file name without its
/// extension), when that file exists.
[[nodiscard]] MVNAV_API std::optional<std::filesystem::path> truth_file_next_to(const std::filesystem::path& video);

/// An estimated path scored against the truth, evo's definitions (trajectory_metrics.hpp):
/// APE without alignment (both start at the origin), RPE over 10 cm of reference path.
struct TruthScore {
  std::size_t poses = 0;          ///< frames found in both
  double ape_rmse_m = 0.0;        ///< APE translation RMSE
  double ape_max_m = 0.0;         ///< APE translation maximum
  double rpe_mean_pct = 0.0;      ///< RPE translation mean, % of the segment's length (NaN: path too short)
  double rpe_mean_deg_per_m = 0.0;///< RPE rotation mean, deg per m (NaN: path too short)
};

/// Scores the rows against the truth rows with the same frame index. Throws FormatError
/// naming `truth_name` when fewer than two frames match.
[[nodiscard]] MVNAV_API TruthScore score_against_truth(std::span<const OdometryRow> rows, std::span<const TruthRow> truth,
                                             const std::string& truth_name);

/// One recording's line of the summary.
struct BatchEntry {
  std::string file;
  std::int64_t frames = 0;
  double distance_m = 0.0;
  double turn_rad = 0.0;
  Pose2 end_pose{};
  std::optional<TruthScore> score;  ///< when a truth file was found
  std::string error;                ///< why the recording failed; empty when it did not
};

/// The summary as CSV (header: file,frames,distance_cm,angle_deg,x_cm,y_cm,yaw_deg,
/// ape_rmse_cm,ape_max_cm,rpe_pct,rpe_deg_per_m,error; empty cells where there is no truth).
[[nodiscard]] MVNAV_API std::string batch_summary_csv(std::span<const BatchEntry> entries);
/// The same table in Markdown.
[[nodiscard]] MVNAV_API std::string batch_summary_markdown(std::span<const BatchEntry> entries);

}  // namespace mvnav::io
