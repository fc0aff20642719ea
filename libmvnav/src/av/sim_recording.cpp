#include "mvnav/av/sim_recording.hpp"

#include "mvnav/av/image_io.hpp"
#include "mvnav/error.hpp"
#include "mvnav/mv_log.hpp"

#include <fmt/format.h>

#include <filesystem>
#include <optional>

namespace mvnav::av {

namespace fs = std::filesystem;

void record_simulation(sim::SimRun& run, const SimRecording& out) {
  const bool with_edge = run.simulator().params().scene.edge.has_value();
  std::optional<MvLogWriter> mv_writer;
  if (out.mv_log) mv_writer.emplace(*out.mv_log);
  if (out.truth) *out.truth << sim::truth_csv_header(with_edge) << '\n';
  MotionField field;
  sim::FrameSink sink;
  if (out.encoder) {
    sink.encode = [&](const GrayImage& frame) { out.encoder->encode(frame.view(), field); };
    sink.finish_encoding = [&] { out.encoder->finish(); };
  }
  sink.write = [&](std::int64_t i, const GrayImage& frame, const sim::FrameTruth& truth) {
    if (mv_writer) mv_writer->write(field);
    if (out.truth) *out.truth << sim::format_truth_row(truth, with_edge) << '\n';
    if (!out.frames_dir.empty())
      write_png_gray((fs::path(out.frames_dir) / fmt::format("frame_{:05d}.png", i)).string(), frame);
  };
  sink.progress = out.progress;
  run.run(sink);
}

GrayImage read_floor_texture(const std::string& path, std::string_view label) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(fmt::format("{} '{}': no such file (expected a PNG image)", label, path));
  if (fs::is_directory(path, ec))
    throw IoError(fmt::format("{} '{}': is a directory (expected a PNG image)", label, path));
  try {
    return read_image_gray(path);
  } catch (const FormatError& e) {
    throw FormatError(fmt::format("{} '{}': not a readable image (expected a PNG): {}", label, path, e.what()));
  } catch (const Error& e) {
    throw IoError(fmt::format("{} '{}': cannot read it: {}", label, path, e.what()));
  }
}

}  // namespace mvnav::av
