#pragma once
/// @file odometry_job.hpp  The odometry of one input from end to end, and of a batch of
/// recordings: the input opened (FieldInput: a video, a vector log or a camera), the session
/// run over every frame (odometry_session.hpp), the trajectory and the vector log written
/// and committed (io::OutputFile), the totals summarised. What mvnav-odom runs; a robot
/// program that logs a camera's trajectory runs the same. Not thread-safe (one job per thread).
#include "mvnav/av/field_input.hpp"
#include "mvnav/av/odometry_session.hpp"
#include "mvnav/export.hpp"
#include "mvnav/image.hpp"
#include "mvnav/io/batch.hpp"
#include "mvnav/io/trajectory_writer.hpp"
#include "mvnav/odometry_run.hpp"

#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace mvnav::av {

/// What a job reads and writes.
struct OdometryJobParams {
  FieldInputOptions input{};
  OdometrySessionParams session{};
  /// The trajectory file ("-" = stdout, empty = none).
  std::string output = "-";
  io::TrajectoryFormat format = io::TrajectoryFormat::kCsv;
  /// The motion-vector log of every frame as decoded ("-" = stdout, empty = none).
  std::string dump_mvs{};
  /// Write the log as version 2, with texture centroids (mv_log.hpp).
  bool dump_texture_centroids = false;
  /// Keep every row (rows()), e.g. to score the run against a truth file.
  bool keep_rows = false;
  /// Called with the opened input before any output is opened: the caller's chance to refuse
  /// what the input cannot serve (e.g. pictures from a log) without leaving files behind.
  std::function<void(const FieldInput&)> check_input{};
};

class MVNAV_API OdometryJob {
 public:
  /// Each recorded frame after its rows are written, with its picture (empty for a log).
  using FrameHook = std::function<void(const OdometryRunFrame&, const GrayImage& picture)>;
  /// After each input frame.
  using ProgressHook = std::function<void(const Progress&)>;

  /// Opens `input`, makes the camera for its frame size when known (so a lens calibrated
  /// for another size fails before any output), runs check_input, opens the outputs and the
  /// session. Throws the mvnav::Error kinds of FieldInput, `camera`, io::OutputFile and
  /// OdometrySession.
  OdometryJob(const std::string& input, CameraForSize camera, OdometryJobParams params);
  ~OdometryJob();
  OdometryJob(const OdometryJob&) = delete;
  OdometryJob& operator=(const OdometryJob&) = delete;

  /// Reads the input to its end (or its frame, duration or interrupt limit) and finishes the
  /// session. A live input's rows are flushed frame by frame; one interrupted before its
  /// first frame throws Interrupted. Throws as FieldInput::next and OdometrySession; what was written is then kept,
  /// marked incomplete, when the job is destroyed (io::OutputFile).
  void run(const FrameHook& hook = {}, const ProgressHook& progress = {});
  /// Makes the outputs complete (after run(), and after whatever else must succeed first).
  /// Throws OutputError naming a file that could not be written.
  void commit();

  [[nodiscard]] const FieldInput& input() const noexcept;
  [[nodiscard]] const OdometrySession& session() const noexcept;
  [[nodiscard]] const OdometryRun& result() const noexcept { return session().run(); }
  /// Every row, with OdometryJobParams::keep_rows (else empty).
  [[nodiscard]] const std::vector<OdometryRow>& rows() const noexcept;
  /// "<input>: N frames (<description> WxH), distance .. cm, angle .. deg, end pose x .. cm
  /// y .. cm yaw .. deg, F frames/s" and the re-encoding's part, then each of notes()
  /// after `note_prefix`; every line ends in a newline. After run().
  [[nodiscard]] std::string summary(std::string_view note_prefix = "") const;
  /// The summary's further lines: how the vectors were measured, a search-range warning.
  [[nodiscard]] std::vector<std::string> notes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// How a batch runs.
struct OdometryBatchParams {
  /// Each input's trajectory goes here as NAME.csv, NAME.tum or NAME.kitti.txt (NAME = the
  /// input's file name without its extension), with summary.csv and summary.md. Created.
  std::string output_dir;
  /// Recordings analysed at once (0 = one per core).
  int jobs = 0;
};

/// The extension of a trajectory file in a batch: ".csv", ".tum" or ".kitti.txt".
[[nodiscard]] MVNAV_API const char* trajectory_extension(io::TrajectoryFormat format) noexcept;

/// Analyses every input as an OdometryJob with `job` (its output replaced as above, rows
/// kept), scores each against the truth file next to it (io::truth_file_next_to), and writes
/// the summary files. A recording that fails has its error in its entry; the others still
/// run. `on_done(done, total)` after each recording (serialised). Throws OutputError when
/// the directory cannot be made or the summary not written.
MVNAV_API std::vector<io::BatchEntry> run_odometry_batch(
    std::span<const std::string> inputs, const OdometryBatchParams& batch, const CameraForSize& camera,
    const OdometryJobParams& job, const std::function<void(std::size_t done, std::size_t total)>& on_done = {});

}  // namespace mvnav::av
