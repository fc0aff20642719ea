#include "mvnav/av/odometry_job.hpp"

#include "mvnav/error.hpp"
#include "mvnav/geometry.hpp"
#include "mvnav/io/output_file.hpp"
#include "mvnav/io/truth_csv.hpp"
#include "mvnav/mv_log.hpp"

#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <optional>
#include <thread>
#include <utility>

namespace mvnav::av {

struct OdometryJob::Impl {
  Impl(const std::string& input_path, CameraForSize camera, OdometryJobParams p)
      : params(std::move(p)), name(input_path), input(input_path, params.input), checked(check(camera)),
        out(params.output), dump(params.dump_mvs), writer(out.stream(), params.format) {
    if (dump.active()) mv_writer.emplace(dump.stream(), params.dump_texture_centroids);
    session.emplace(std::move(camera), params.session,
                    StreamInfo{name, input.width_px(), input.height_px(), input.frame_rate_hz(), input.codec_name()});
  }

  bool check(const CameraForSize& camera) const {
    if (input.width_px() > 0 && input.height_px() > 0) (void)camera(input.width_px(), input.height_px());
    if (params.check_input) params.check_input(input);
    return true;
  }

  OdometryJobParams params;
  std::string name;
  FieldInput input;
  bool checked;
  io::OutputFile out;
  io::OutputFile dump;
  io::TrajectoryWriter writer;
  std::optional<MvLogWriter> mv_writer;
  std::optional<OdometrySession> session;
  std::vector<OdometryRow> rows;
  std::chrono::steady_clock::time_point started{};
};

OdometryJob::OdometryJob(const std::string& input, CameraForSize camera, OdometryJobParams params)
    : impl_(std::make_unique<Impl>(input, std::move(camera), std::move(params))) {}

OdometryJob::~OdometryJob() = default;

void OdometryJob::run(const FrameHook& hook, const ProgressHook& progress) {
  Impl& m = *impl_;
  m.started = std::chrono::steady_clock::now();
  const bool live = m.input.is_live();
  const auto sink = [&m, &hook, live](const OdometryRunFrame& f, const GrayImage& picture) {
    if (m.mv_writer) m.mv_writer->write(*f.raw);
    m.writer.write(f.row);
    if (m.params.keep_rows) m.rows.push_back(f.row);
    if (live) {  // a camera run lasts: whoever reads the output sees each frame as it comes
      m.out.stream().flush();
      if (m.mv_writer) m.dump.stream().flush();
    }
    if (hook) hook(f, picture);
  };
  MotionField raw;
  GrayImage luma;
  GrayImage* picture = m.input.is_video() ? &luma : nullptr;
  while (m.input.next(raw, picture)) {
    m.session->push(raw, picture, sink);
    if (progress) progress(m.input.progress());
  }
  // Stopped before its first frame: nothing was measured, which is not an empty recording.
  const std::atomic<bool>* stop = m.params.input.live ? m.params.input.live->interrupt : nullptr;
  if (stop != nullptr && stop->load() && !m.session->run().started())
    throw Interrupted(fmt::format("'{}' was interrupted before its first frame", m.name));
  m.session->finish(sink);
}

void OdometryJob::commit() {
  impl_->out.commit();
  impl_->dump.commit();
}

const FieldInput& OdometryJob::input() const noexcept { return impl_->input; }
const OdometrySession& OdometryJob::session() const noexcept { return *impl_->session; }
const std::vector<OdometryRow>& OdometryJob::rows() const noexcept { return impl_->rows; }

std::string OdometryJob::summary(std::string_view note_prefix) const {
  const Impl& m = *impl_;
  const OdometryRun& r = result();
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - m.started).count();
  const std::string source = m.input.is_live() ? std::string("live input") : m.input.description();
  std::string text = fmt::format(
      "{}: {} frames ({} {}x{}), distance {:.2f} cm, angle {:.2f} deg, end pose x {:.2f} cm y {:.2f} cm "
      "yaw {:.2f} deg, {:.0f} frames/s{}\n",
                     m.name, r.frames(), source, m.input.width_px(), m.input.height_px(), r.distance_m() * 100,
                     rad_to_deg(r.turn_rad()), r.pose().x_m * 100, r.pose().y_m * 100, rad_to_deg(r.pose().yaw_rad),
                     secs > 0 ? static_cast<double>(r.frames()) / secs : 0.0,
                     m.session->reencode_summary(m.input.progress().frames_done));
  for (const std::string& line : notes()) text += fmt::format("{}{}\n", note_prefix, line);
  return text;
}

std::vector<std::string> OdometryJob::notes() const {
  std::vector<std::string> lines;
  const OdometryRun& r = result();
  // Which path the steps took: refined on the pictures, or the decoded vectors as they are.
  if (r.pipeline() != nullptr && r.pipeline()->refined_fields() > 0) lines.push_back(refine_summary(*r.pipeline()));
  if (std::string w = r.search_limit().warning(impl_->name); !w.empty()) lines.push_back(std::move(w));
  return lines;
}

const char* trajectory_extension(io::TrajectoryFormat format) noexcept {
  switch (format) {
    case io::TrajectoryFormat::kTum: return ".tum";
    case io::TrajectoryFormat::kKitti: return ".kitti.txt";
    case io::TrajectoryFormat::kCsv: break;
  }
  return ".csv";
}

namespace {

/// One recording of a batch: its trajectory in `dir`, its totals and score in `e`.
void run_batch_entry(io::BatchEntry& e, const std::filesystem::path& dir, const CameraForSize& camera,
                     const OdometryJobParams& params) {
  OdometryJobParams p = params;
  p.output = (dir / (std::filesystem::path(e.file).stem().string() + trajectory_extension(p.format))).string();
  p.dump_mvs.clear();
  p.keep_rows = true;
  OdometryJob job(e.file, camera, p);
  job.run();
  job.commit();
  const OdometryRun& r = job.result();
  e.frames = r.frames();
  e.distance_m = r.distance_m();
  e.turn_rad = r.turn_rad();
  e.end_pose = r.pose();
  if (const auto truth = io::truth_file_next_to(e.file))
    e.score = io::score_against_truth(job.rows(), io::read_truth_csv(truth->string()), truth->string());
}

}  // namespace

std::vector<io::BatchEntry> run_odometry_batch(std::span<const std::string> inputs, const OdometryBatchParams& batch,
                                               const CameraForSize& camera, const OdometryJobParams& job,
                                               const std::function<void(std::size_t, std::size_t)>& on_done) {
  const std::filesystem::path dir(batch.output_dir);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw OutputError(fmt::format("--output-dir '{}': cannot create it: {}", batch.output_dir, ec.message()));
  std::vector<io::BatchEntry> entries(inputs.size());
  std::size_t done = 0;  // on_done calls are serialised
  const int jobs = batch.jobs > 0 ? batch.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  io::run_jobs(
      jobs, inputs.size(),
      [&](std::size_t i) {
        io::BatchEntry& e = entries[i];
        e.file = inputs[i];
        try {
          run_batch_entry(e, dir, camera, job);
        } catch (const std::exception& ex) {
          e.error = ex.what();
        }
      },
      [&](std::size_t) {
        if (on_done) on_done(++done, inputs.size());
      });
  io::write_text_file((dir / "summary.csv").string(), io::batch_summary_csv(entries));
  io::write_text_file((dir / "summary.md").string(), io::batch_summary_markdown(entries));
  return entries;
}

}  // namespace mvnav::av
