// Vectors equal FFmpeg's own export, field for field (golden dumps from mv-extractor,
// checked bit-identical to Debian FFmpeg 5.1 with 1 thread), and picture types match.
#include "catch.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/mv_source.hpp"

#include <fmt/format.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

const std::string kDir = std::string(MVNAV_TESTDATA_DIR) + "/external/mv-extractor";

std::vector<mvnav::BlockVector> read_golden(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in.good());
  std::string line;
  std::getline(in, line);
  REQUIRE(line == "source,w,h,src_x,src_y,dst_x,dst_y,motion_x,motion_y,motion_scale");
  std::vector<mvnav::BlockVector> out;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::istringstream s(line);
    long long f[10];
    char comma = 0;
    for (int i = 0; i < 10; ++i) {
      s >> f[i];
      if (i < 9) s >> comma;
    }
    REQUIRE(!s.fail());
    mvnav::BlockVector v;
    v.source = static_cast<std::int32_t>(f[0]);
    v.w = static_cast<std::uint8_t>(f[1]);
    v.h = static_cast<std::uint8_t>(f[2]);
    v.src_x = static_cast<std::int16_t>(f[3]);
    v.src_y = static_cast<std::int16_t>(f[4]);
    v.dst_x = static_cast<std::int16_t>(f[5]);
    v.dst_y = static_cast<std::int16_t>(f[6]);
    v.motion_x = static_cast<std::int32_t>(f[7]);
    v.motion_y = static_cast<std::int32_t>(f[8]);
    v.motion_scale = static_cast<std::uint16_t>(f[9]);
    out.push_back(v);
  }
  return out;
}

std::string read_types(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in.good());
  std::string types, line;
  while (std::getline(in, line))
    if (!line.empty()) types += line[0];
  return types;
}

void check_video(const std::string& video, const std::string& ref) {
  mvnav::av::set_ffmpeg_log_quiet(true);
  auto src = mvnav::av::MvSource::open(video);
  const std::string types = read_types(ref + "/frame_types.txt");
  REQUIRE(types.size() > 300);
  mvnav::MotionField field;
  std::size_t n = 0;
  while (src.next(field)) {
    INFO("frame " << n);
    REQUIRE(n < types.size());
    CHECK(field.frame_index() == static_cast<std::int64_t>(n));
    CHECK(mvnav::to_char(field.type()) == types[n]);
    if (n < 10) {
      const auto golden = read_golden(fmt::format("{}/motion_vectors/mvs-{}.csv", ref, n));
      REQUIRE(field.size() == golden.size());
      for (std::size_t i = 0; i < golden.size(); ++i) {
        INFO("vector " << i);
        REQUIRE(field.vectors()[i] == golden[i]);
      }
      if (types[n] == 'I') CHECK(field.empty());
    }
    ++n;
  }
  CHECK(n == types.size());
}

}  // namespace

TEST_CASE("h264 mp4: vectors of frames 0-9 and every picture type equal FFmpeg's", "[av][golden]") {
  check_video(kDir + "/vid_h264.mp4", kDir + "/tests/reference/h264");
}

TEST_CASE("mpeg4 part 2 mp4: vectors of frames 0-9 and every picture type equal FFmpeg's", "[av][golden]") {
  check_video(kDir + "/vid_mpeg4_part2.mp4", kDir + "/tests/reference/mpeg4_part2");
}

TEST_CASE("raw .264 without timestamps: display order, B-frames with future references", "[av]") {
  auto src = mvnav::av::MvSource::open(kDir + "/vid_h264.264");
  mvnav::MotionField f;
  int frames = 0, b_frames = 0, future_refs = 0;
  double last_t = -1.0;
  while (src.next(f)) {
    CHECK(f.frame_index() == frames);
    CHECK(f.time_s() > last_t);  // times still increase without container timestamps
    last_t = f.time_s();
    if (f.type() == mvnav::PictureType::kB) ++b_frames;
    for (const auto& v : f.vectors()) future_refs += v.source > 0 ? 1 : 0;
    ++frames;
  }
  CHECK(frames > 300);
  CHECK(b_frames > 0);
  CHECK(future_refs > 0);
  CHECK(src.codec_name() == "h264");
  CHECK(src.width_px() == 640);
  CHECK(src.height_px() == 360);
}

TEST_CASE("progress reports frames done of the container's total", "[av]") {
  auto src = mvnav::av::MvSource::open(kDir + "/vid_mpeg4_part2.mp4");
  REQUIRE(src.progress().frames_total.has_value());
  CHECK(*src.progress().frames_total == 337);
  mvnav::MotionField f;
  for (int i = 0; i < 5; ++i) REQUIRE(src.next(f));
  CHECK(src.progress().frames_done == 5);
}

TEST_CASE("two slice threads give the same H.264 vectors as one", "[av]") {
  mvnav::av::SourceOptions two;
  two.threads = 2;
  auto a = mvnav::av::MvSource::open(kDir + "/vid_h264.mp4");
  auto b = mvnav::av::MvSource::open(kDir + "/vid_h264.mp4", two);
  mvnav::MotionField fa, fb;
  for (int i = 0; i < 20; ++i) {
    REQUIRE(a.next(fa));
    REQUIRE(b.next(fb));
    REQUIRE(fa == fb);
  }
}
