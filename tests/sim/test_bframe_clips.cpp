// The default file path (OdometryPipeline: vector_refine.hpp's MotionNormaliser, then the planar fit) on clips
// encoded by FFmpeg's own encoders with and without B-frames: each within 1 % of the
// simulator's truth, and a B-frame encode within 0.3 % of its P-only twin.
#include "catch.hpp"
#include "test_media.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/mv_source.hpp"
#include "mvnav/pipeline.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/sim/procedural.hpp"
#include "mvnav/sim/simulator.hpp"
#include "mvnav/texture_centroid.hpp"
#include "mvnav/vector_refine.hpp"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <optional>
#include <tuple>
#include <string>
#include <utility>
#include <vector>

using namespace mvnav;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct Clip {
  std::vector<GrayImage> frames;
  Pose2 truth_end{};
  double path_m = 0.0;
};

/// A carpet run at `fps`: 0.5 s still, `seconds` at (v, w), 0.5 s still.
Clip render(double v_m_s, double w_deg_s, double seconds, double fps = 10.0) {
  sim::SimParams sp;
  sp.frame_rate_hz = fps;
  sp.sensor.noise_sigma_levels = 1.0;
  sim::Simulator simulator(sp, sim::Trajectory({{v_m_s, w_deg_s * kDeg, seconds}}, 0.5, 0.5),
                           sim::make_procedural_surface(sim::SurfaceKind::kCarpet, 7, 1024));
  Clip c;
  for (std::int64_t i = 0; i < simulator.frame_count(); ++i) {
    GrayImage g;
    simulator.render(i, g);
    c.frames.push_back(std::move(g));
  }
  c.truth_end = simulator.truth(simulator.frame_count() - 1).pose;
  c.path_m = std::abs(v_m_s) * seconds;
  return c;
}

/// The default analysis of a file: the library's odometry pipeline, what `mvnav-odom FILE` runs.
Pose2 analyse(const std::string& path, int& frames, int& b_frames, std::int64_t* anchor_steps = nullptr) {
  auto src = av::MvSource::open(path);
  std::optional<OdometryPipeline> odo;
  MotionField raw;
  GrayImage luma;
  frames = b_frames = 0;
  while (src.next(raw, &luma)) {
    if (!odo) odo.emplace(CameraSetup{});
    (void)odo->push(raw, &luma);
    ++frames;
    if (raw.type() == PictureType::kB) ++b_frames;
  }
  if (anchor_steps != nullptr) *anchor_steps = odo->anchor_steps();
  return odo->last().pose;
}

}  // namespace

TEST_CASE("vector_refine: B-frame clips and their P-only twins agree, with the truth too", "[sim][refine]") {
  av::set_ffmpeg_log_quiet(true);
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("mvnav_bframes_" + std::to_string(::getpid()))).string();
  std::filesystem::create_directories(dir);
  struct Encode {
    std::string name, encoder;
    std::vector<std::pair<std::string, std::string>> options;
    bool b_frames;
  };
  const std::vector<Encode> encodes = {
      {"mpeg4 P only", "mpeg4", {{"bf", "0"}, {"g", "12"}}, false},
      {"mpeg4 -bf 2", "mpeg4", {{"bf", "2"}, {"g", "12"}}, true},
      {"x264 medium -bf 0", "libx264", {{"preset", "medium"}, {"bf", "0"}}, false},
      {"x264 medium (B-frames)", "libx264", {{"preset", "medium"}}, true},
  };
  for (const auto& [v, w, secs] : {std::tuple{0.25, 0.0, 3.0}, std::tuple{0.15, 12.0, 4.0}}) {
    const Clip clip = render(v, w, secs);
    std::vector<Pose2> ends;
    for (const Encode& e : encodes) {
      const std::string path = dir + "/clip.mp4";
      testing::write_gray_video(path, e.encoder, clip.frames, 10, e.options);
      int frames = 0, b_frames = 0;
      const Pose2 end = analyse(path, frames, b_frames);
      CAPTURE(frames, clip.frames.size(), e.name, v, w, end.x_m, end.y_m, end.yaw_rad / kDeg, clip.truth_end.x_m, clip.truth_end.y_m);
      CHECK(frames == static_cast<int>(clip.frames.size()));  // one pose per displayed frame
      CAPTURE(frames, clip.frames.size());
      CHECK((b_frames > 0) == e.b_frames);
      const double end_err = std::hypot(end.x_m - clip.truth_end.x_m, end.y_m - clip.truth_end.y_m);
      CHECK(end_err < 0.01 * clip.path_m);
      CHECK(std::abs(end.yaw_rad - clip.truth_end.yaw_rad) < 0.01 * std::max(std::abs(clip.truth_end.yaw_rad), 0.1));
      ends.push_back(end);
    }
    // B-frame encodes within 0.3 % of the path of their P-only twins.
    for (std::size_t twin : {std::size_t{0}, std::size_t{2}}) {
      CAPTURE(encodes[twin + 1].name, v, w);
      CHECK(std::hypot(ends[twin + 1].x_m - ends[twin].x_m, ends[twin + 1].y_m - ends[twin].y_m) < 0.003 * clip.path_m);
    }
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("odometry pipeline: a fast turn at 30 fps through low-rate B-frames and copied rows", "[sim][refine]") {
  // 1.5 deg a frame at FFmpeg's default 200 kb/s: the encoders put scene-cut I-frames and
  // copies in the turn. Anchors (with B-frames) and key frames (without) measured against
  // the last I/P or key picture bring each run to its angle (the same turn in the
  // foreign-encoder bench read 131 deg of 180 through mpeg4 -bf 2 before them).
  av::set_ffmpeg_log_quiet(true);
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("mvnav_anchors_" + std::to_string(::getpid()))).string();
  std::filesystem::create_directories(dir);
  const Clip clip = render(0.0, 45.0, 4.0, 30.0);
  for (const auto& [name, options] : {std::pair<std::string, std::vector<std::pair<std::string, std::string>>>{
                                          "mpeg4 -bf 2", {{"bf", "2"}, {"b", "200k"}}},
                                      {"mpeg4", {{"bf", "0"}, {"b", "200k"}}}}) {
    const std::string path = dir + "/turn.mp4";
    testing::write_gray_video(path, "mpeg4", clip.frames, 30, options);
    int frames = 0, b_frames = 0;
    std::int64_t anchors = 0;
    const Pose2 end = analyse(path, frames, b_frames, &anchors);
    CAPTURE(name, end.yaw_rad / kDeg, clip.truth_end.yaw_rad / kDeg, anchors, b_frames);
    CHECK(anchors > 10);
    CHECK(std::abs(wrap_angle_rad(end.yaw_rad - clip.truth_end.yaw_rad)) < 0.01 * std::numbers::pi);  // 1 % of 180 deg
  }
  std::filesystem::remove_all(dir);
}
