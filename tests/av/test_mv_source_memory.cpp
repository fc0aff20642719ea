// MvSource::open_memory: a video in memory reads exactly like the same bytes as a file, bad
// bytes are refused naming the source, and nothing outside the bytes is ever opened.
#include "catch.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/mv_source.hpp"
#include "mvnav/error.hpp"
#include "read_all.hpp"
#include "test_media.hpp"

#include <cstdint>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace {

std::string tmp(const std::string& name) { return std::string(MVNAV_TEST_TMP_DIR) + "/" + name; }

std::vector<std::uint8_t> slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}


}  // namespace

TEST_CASE("open_memory gives the fields and pictures open gives for the same file", "[av][memory]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  // mp4 keeps its index at the end (the demuxer seeks back and forth); avi and mkv read on.
  for (const std::string name : {"memory.mp4", "memory.avi", "memory.mkv"}) {
    DYNAMIC_SECTION(name) {
      const std::string path = tmp(name);
      mvnav::testing::write_test_video(path, "mpeg4", 96, 64, 20);
      auto from_file = mvnav::av::MvSource::open(path);
      const std::vector<std::uint8_t> bytes = slurp(path);
      auto from_memory = mvnav::av::MvSource::open_memory(bytes, {}, name);
      CHECK(from_memory.url() == name);
      CHECK(from_memory.codec_name() == "mpeg4");
      CHECK(from_memory.width_px() == 96);
      CHECK(from_memory.height_px() == 64);
      CHECK(from_memory.frame_rate_hz() == from_file.frame_rate_hz());
      const ReadFields a = read_all(from_file);
      const ReadFields b = read_all(from_memory);
      REQUIRE(a.fields.size() >= 19);  // mp4: FFmpeg leaves out the last frame of these files
      CHECK(b.fields == a.fields);
      REQUIRE(b.lumas.size() == a.lumas.size());
      for (std::size_t i = 0; i < a.lumas.size(); ++i) {
        CHECK(b.lumas[i].width_px == a.lumas[i].width_px);
        CHECK(b.lumas[i].height_px == a.lumas[i].height_px);
        CHECK(b.lumas[i].pixels == a.lumas[i].pixels);
      }
      CHECK(from_memory.progress().frames_done == static_cast<std::int64_t>(a.fields.size()));
    }
  }
}

TEST_CASE("open_memory refuses empty, text and truncated bytes naming the source", "[av][memory][bad-input]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  const std::vector<std::uint8_t> none;
  CHECK_THROWS_AS(mvnav::av::MvSource::open_memory(none, {}, "empty-buffer"), mvnav::Error);
  CHECK_THROWS_WITH(mvnav::av::MvSource::open_memory(none, {}, "empty-buffer"), Catch::Contains("empty-buffer"));
  const std::string text = "this is a text, not a video\n";
  const std::vector<std::uint8_t> text_bytes(text.begin(), text.end());
  CHECK_THROWS_WITH(mvnav::av::MvSource::open_memory(text_bytes), Catch::Contains("<memory>"));

  const std::string path = tmp("memory_full.avi");
  mvnav::testing::write_test_video(path, "mpeg4", 96, 64, 20);
  std::vector<std::uint8_t> cut = slurp(path);
  cut.resize(cut.size() / 2);
  const auto read_cut = [&] {
    auto src = mvnav::av::MvSource::open_memory(cut, {}, "half.avi");
    (void)read_all(src);
  };
  CHECK_THROWS_AS(read_cut(), mvnav::Error);
  CHECK_THROWS_WITH(read_cut(), Catch::Contains("half.avi"));
}

TEST_CASE("open_memory checks its options like open", "[av][memory]") {
  const std::vector<std::uint8_t> none;
  mvnav::av::SourceOptions o;
  o.threads = 0;
  CHECK_THROWS_AS(mvnav::av::MvSource::open_memory(none, o), mvnav::ConfigError);
  o = {};
  o.input_format = "no-such-demuxer";
  CHECK_THROWS_AS(mvnav::av::MvSource::open_memory(none, o), mvnav::ConfigError);
}

TEST_CASE("a playlist in memory does not open the files it names", "[av][memory][bad-input]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  // The same playlist as a file opens its segment: the refusal is open_memory's doing.
  const std::string segment = tmp("memory_segment.ts");
  mvnav::testing::write_test_video(segment, "mpeg4", 96, 64, 10);
  const std::string playlist = "#EXTM3U\n#EXT-X-TARGETDURATION:1\n#EXTINF:1.0,\n" + segment + "\n#EXT-X-ENDLIST\n";
  const std::string playlist_path = tmp("memory_playlist.m3u8");
  std::ofstream(playlist_path) << playlist;
  mvnav::av::SourceOptions hls;
  hls.input_format = "hls";
  {
    auto src = mvnav::av::MvSource::open(playlist_path, hls);
    CHECK(read_all(src).fields.size() == 10);
  }
  const std::vector<std::uint8_t> bytes(playlist.begin(), playlist.end());
  const auto read_memory = [&] {
    auto src = mvnav::av::MvSource::open_memory(bytes, hls, "playlist");
    return read_all(src).fields.size();
  };
  CHECK_THROWS_AS(read_memory(), mvnav::Error);
}
