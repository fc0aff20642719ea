#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/mv_log.hpp"

#include <algorithm>
#include <random>
#include <sstream>

namespace {
std::vector<mvnav::MotionField> random_fields(unsigned seed, int n) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> count(0, 40), pos(-40, 400), mv(-5000, 5000), size(0, 3), src(0, 9);
  std::vector<mvnav::MotionField> out;
  double t = 0.0;
  for (int i = 0; i < n; ++i) {
    mvnav::MotionField f;
    t += 1.0 / 30.0 + 1e-7 * static_cast<double>(rng() % 100);  // awkward doubles must round-trip too
    const int k = (i % 7 == 0) ? 0 : count(rng);
    f.reset(i * 2, t, k == 0 ? mvnav::PictureType::kI : (i % 3 ? mvnav::PictureType::kP : mvnav::PictureType::kB), 352,
            288);
    for (int j = 0; j < k; ++j) {
      mvnav::BlockVector v;
      v.source = src(rng) == 0 ? 1 : -1;
      v.w = static_cast<std::uint8_t>(4 << size(rng) % 3);
      v.h = static_cast<std::uint8_t>(4 << size(rng) % 3);
      v.dst_x = static_cast<std::int16_t>(pos(rng));
      v.dst_y = static_cast<std::int16_t>(pos(rng));
      v.motion_x = mv(rng);
      v.motion_y = mv(rng);
      v.motion_scale = static_cast<std::uint16_t>(1 << size(rng));
      v.src_x = static_cast<std::int16_t>(v.dst_x + v.motion_x / v.motion_scale);
      v.src_y = static_cast<std::int16_t>(v.dst_y + v.motion_y / v.motion_scale);
      f.add(v);
    }
    out.push_back(f);
  }
  return out;
}

std::vector<mvnav::MotionField> read_all(const std::string& text) {
  std::istringstream in(text);
  mvnav::MvLogReader reader(in, "log.csv");
  std::vector<mvnav::MotionField> out;
  mvnav::MotionField f;
  while (reader.next(f)) out.push_back(f);
  return out;
}
}  // namespace

TEST_CASE("writing then reading the log returns identical motion fields", "[core][mvlog]") {
  const auto fields = random_fields(42, 200);
  std::ostringstream out;
  mvnav::MvLogWriter writer(out);
  for (const auto& f : fields) writer.write(f);
  CHECK(writer.frames_written() == 200);
  const std::string text = out.str();
  CHECK(text.rfind(std::string(mvnav::kMvLogHeader) + "\n", 0) == 0);
  const auto back = read_all(text);
  REQUIRE(back.size() == fields.size());
  for (std::size_t i = 0; i < fields.size(); ++i) {
    INFO("frame " << i);
    CHECK(back[i] == fields[i]);
  }
}

TEST_CASE("a frame without vectors is one line with empty vector fields", "[core][mvlog]") {
  mvnav::MotionField f;
  f.reset(12, 1.2, mvnav::PictureType::kI, 320, 240);
  std::ostringstream out;
  mvnav::MvLogWriter(out).write(f);
  CHECK(out.str() == std::string(mvnav::kMvLogHeader) + "\n12,1.2,I,,,,,,,,,,,320,240\n");
}

TEST_CASE("comments, CRLF line ends and blank lines are accepted", "[core][mvlog]") {
  const std::string text = "# recorded by hand\r\n" + std::string(mvnav::kMvLogHeader) +
                           "\r\n0,0,I,,,,,,,,,,,320,240\r\n\r\n1,0.1,P,-1,16,16,8,8,-2,4,4,7,9,320,240\r\n";
  const auto back = read_all(text);
  REQUIRE(back.size() == 2);
  CHECK(back[1].vectors()[0].motion_x == -2);
  CHECK(back[1].vectors()[0].motion_px().y() == 1.0);
}

TEST_CASE("bad log content is refused naming the line and column", "[core][mvlog]") {
  const std::string h = std::string(mvnav::kMvLogHeader) + "\n";
  CHECK_THROWS_WITH(read_all(""), Catch::Contains("empty file"));
  CHECK_THROWS_WITH(read_all("a,b,c\n"), Catch::Contains("log.csv:1") && Catch::Contains("not a motion-vector log"));
  CHECK_THROWS_WITH(read_all(h + "0,0,P,-1,16,16,8,8,x,0,4,8,8,320,240\n"),
                    Catch::Contains("log.csv:2") && Catch::Contains("'motion_x'"));
  CHECK_THROWS_WITH(read_all(h + "0,0,P,-1,16,16,8,8,0,0,4\n"), Catch::Contains("15 comma-separated columns"));
  CHECK_THROWS_WITH(read_all(h + "0,0,Q,,,,,,,,,,,320,240\n"), Catch::Contains("'type'"));
  CHECK_THROWS_WITH(read_all(h + "0,0,P,-1,16,16,8,8,0,0,0,8,8,320,240\n"), Catch::Contains("'motion_scale'"));
  CHECK_THROWS_WITH(read_all(h + "5,0,I,,,,,,,,,,,320,240\n3,0.1,I,,,,,,,,,,,320,240\n"),
                    Catch::Contains("log.csv:3") && Catch::Contains("greater than the previous"));
  CHECK_THROWS_WITH(read_all(h + "0,0,P,-1,16,16,8,8,0,0,4,8,8,320,240\n0,0.5,P,-1,16,16,24,8,0,0,4,24,8,320,240\n"),
                    Catch::Contains("'time_s'"));
  CHECK_THROWS_AS(read_all(h + "0,nan,I,,,,,,,,,,,320,240\n"), mvnav::FormatError);
}

TEST_CASE("a frame size libmvnav cannot analyse is bad content, not a bad setting", "[core][mvlog]") {
  const std::string h = std::string(mvnav::kMvLogHeader) + "\n";
  for (const char* size : {"65535,65535", "1,1", "15,240", "320,8193", "0,240"}) {
    INFO(size);
    CHECK_THROWS_AS(read_all(h + "0,0,I,,,,,,,,,,," + size + "\n"), mvnav::FormatError);
  }
  CHECK_THROWS_WITH(read_all(h + "0,0,I,,,,,,,,,,,65535,65535\n"),
                    Catch::Contains("log.csv:2") && Catch::Contains("column 'frame_w'") &&
                        Catch::Contains("[16, 8192]") && Catch::Contains("'65535'"));
  CHECK_THROWS_WITH(read_all(h + "0,0,I,,,,,,,,,,,320,1\n"),
                    Catch::Contains("log.csv:2") && Catch::Contains("column 'frame_h'") && Catch::Contains("'1'"));
  // The limits themselves are fine.
  CHECK(read_all(h + "0,0,I,,,,,,,,,,,16,16\n1,0.1,I,,,,,,,,,,,16,16\n").size() == 2);
  CHECK(read_all(h + "0,0,I,,,,,,,,,,,8192,8192\n").size() == 1);
}

TEST_CASE("times must be non-negative and never go backwards", "[core][mvlog]") {
  const std::string h = std::string(mvnav::kMvLogHeader) + "\n";
  CHECK_THROWS_WITH(read_all(h + "0,-0.1,I,,,,,,,,,,,320,240\n"),
                    Catch::Contains("log.csv:2") && Catch::Contains("column 'time_s'") && Catch::Contains(">= 0") &&
                        Catch::Contains("'-0.1'"));
  CHECK_THROWS_WITH(read_all(h + "0,0,I,,,,,,,,,,,320,240\n1,0.2,P,-1,16,16,8,8,0,0,4,8,8,320,240\n"
                                 "2,0.1,P,-1,16,16,8,8,0,0,4,8,8,320,240\n"),
                    Catch::Contains("log.csv:4") && Catch::Contains("column 'time_s'") &&
                        Catch::Contains("previous frame's 0.2") && Catch::Contains("'0.1'"));
  // A repeated time is accepted (see mv_log.hpp).
  CHECK(read_all(h + "0,0,I,,,,,,,,,,,320,240\n1,0,I,,,,,,,,,,,320,240\n").size() == 2);
}

TEST_CASE("is_mv_log_header tells a log from anything else", "[core][mvlog]") {
  CHECK(mvnav::is_mv_log_header(mvnav::kMvLogHeader));
  CHECK(mvnav::is_mv_log_header(std::string(mvnav::kMvLogHeader) + "\r"));
  CHECK_FALSE(mvnav::is_mv_log_header("frame,time_s"));
}

TEST_CASE("version 2 logs carry texture centroids, version 1 drops them", "[core][mvlog]") {
  auto fields = random_fields(7, 60);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> off(-8.0f, 8.0f);
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i % 4 == 1) continue;  // some frames without centroids
    for (std::size_t j = 0; j < fields[i].size(); ++j) fields[i].mutable_centroids().push_back({off(rng), off(rng) / 3.0f});
  }
  std::ostringstream v2, v1;
  mvnav::MvLogWriter w2(v2, true), w1(v1);
  for (const auto& f : fields) {
    w2.write(f);
    w1.write(f);
  }
  CHECK(v2.str().rfind(std::string(mvnav::kMvLogHeaderV2) + "\n", 0) == 0);
  CHECK(mvnav::is_mv_log_header(mvnav::kMvLogHeaderV2));
  const auto back2 = read_all(v2.str()), back1 = read_all(v1.str());
  REQUIRE(back2.size() == fields.size());
  REQUIRE(back1.size() == fields.size());
  for (std::size_t i = 0; i < fields.size(); ++i) {
    INFO("frame " << i);
    CHECK(back2[i] == fields[i]);  // the float offsets round-trip exactly
    CHECK(back2[i].has_centroids() == fields[i].has_centroids());
    CHECK_FALSE(back1[i].has_centroids());
    CHECK(std::equal(back1[i].vectors().begin(), back1[i].vectors().end(), fields[i].vectors().begin(),
                     fields[i].vectors().end()));
  }
  const std::string head = std::string(mvnav::kMvLogHeaderV2) + "\n";
  // A centroid on one vector line of a frame and not on the next, or on an empty-vector line.
  CHECK_THROWS_WITH(read_all(head + "1,0.1,P,-1,16,16,8,8,4,0,4,9,8,32,32,0.5,-1\n1,0.1,P,-1,16,16,24,8,4,0,4,25,8,32,32,,\n"),
                    Catch::Contains("log.csv:3") && Catch::Contains("centroid_dx"));
  CHECK_THROWS_WITH(read_all(head + "1,0.1,I,,,,,,,,,,,32,32,0.5,\n"), Catch::Contains("centroid_dx"));
  CHECK_THROWS_WITH(read_all(head + "1,0.1,P,-1,16,16,8,8,4,0,4,9,8,32,32,abc,1\n"),
                    Catch::Contains("column 'centroid_dx'") && Catch::Contains("'abc'"));
  // A version 1 line in a version 2 log has too few columns.
  CHECK_THROWS_WITH(read_all(head + "1,0.1,P,-1,16,16,8,8,4,0,4,9,8,32,32\n"), Catch::Contains("expected 17"));
}
