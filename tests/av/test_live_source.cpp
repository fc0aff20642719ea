// The live pipeline: drop-oldest queue, realtime pacing, direct decode vs re-encode, and
// every way a stream can stop (truncated file, stalled pipe, missing device).
#include "catch.hpp"
#include "test_media.hpp"

#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/live_source.hpp"
#include "mvnav/av/mv_encoder.hpp"
#include "mvnav/av/mv_source.hpp"
#include "mvnav/av/v4l2_controls.hpp"
#include "mvnav/error.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <thread>
#include <vector>

namespace {

using mvnav::av::LatestQueue;
using mvnav::av::LiveClock;
using mvnav::av::LiveFrame;
using mvnav::av::LiveOptions;
using mvnav::av::LiveSource;
using Pop = LatestQueue<int>::PopResult;
using namespace std::chrono_literals;

std::string tmp(const std::string& name) { return std::string(MVNAV_TEST_TMP_DIR) + "/live_" + name; }

/// A clip of `frames` frames of a smooth random pattern moving `dx` px right per frame.
std::string make_clip(const std::string& name, int w, int h, int frames, double fps, int dx) {
  const std::string path = tmp(name);
  if (std::filesystem::exists(path)) return path;
  mvnav::av::EncoderOptions eo;
  eo.width_px = w;
  eo.height_px = h;
  eo.frame_rate_hz = fps;
  eo.output_path = path;
  mvnav::av::MvEncoder enc(eo);
  // Pattern on a wide canvas: frame i shows columns starting at -i*dx.
  const int canvas_w = w + frames * dx + 32;
  std::vector<std::uint8_t> canvas(static_cast<std::size_t>(canvas_w) * static_cast<std::size_t>(h));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < canvas_w; ++x)
      canvas[static_cast<std::size_t>(y * canvas_w + x)] = static_cast<std::uint8_t>(
          128 + 50 * std::sin(x * 0.37 + std::sin(y * 0.11) * 3) + 40 * std::cos(y * 0.29 + x * 0.05));
  mvnav::GrayImage img(w, h);
  for (int i = 0; i < frames; ++i) {
    const int off = frames * dx - i * dx;  // content moves right by dx per frame
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) img.at(x, y) = canvas[static_cast<std::size_t>(y * canvas_w + x + off)];
    (void)enc.encode(img.view());
  }
  enc.finish();
  return path;
}

double median_dx(const mvnav::MotionField& f) {
  std::vector<double> v;
  for (const auto& b : f.vectors())
    if (b.source < 0) v.push_back(static_cast<double>(b.motion_x) / b.motion_scale);
  if (v.empty()) return std::nan("");
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

double ms(LiveClock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

}  // namespace

TEST_CASE("LatestQueue keeps the newest items and counts what it drops", "[av][live]") {
  LatestQueue<int> q1(1);
  for (int i = 0; i < 5; ++i) REQUIRE(q1.push(i));
  CHECK(q1.dropped() == 4);
  CHECK(q1.pushed() == 5);
  int v = -1;
  REQUIRE(q1.pop(v, 0ms) == Pop::kItem);
  CHECK(v == 4);
  CHECK(q1.pop(v, 0ms) == Pop::kTimeout);

  LatestQueue<int> q2(2);
  for (int i = 0; i < 5; ++i) q2.push(i);
  CHECK(q2.dropped() == 3);
  REQUIRE(q2.pop(v, 0ms) == Pop::kItem);
  CHECK(v == 3);
  q2.close();
  CHECK_FALSE(q2.push(9));
  REQUIRE(q2.pop(v, 0ms) == Pop::kItem);  // queued before close: still delivered
  CHECK(v == 4);
  CHECK(q2.pop(v, 1s) == Pop::kClosed);  // closed and empty: at once, not after the timeout
  CHECK_THROWS_AS(LatestQueue<int>(0), mvnav::ConfigError);
}

TEST_CASE("LatestQueue with a slow consumer: every item is delivered or counted as dropped", "[av][live]") {
  LatestQueue<int> q(1);
  constexpr int kItems = 200;
  std::thread producer([&] {
    for (int i = 0; i < kItems; ++i) {
      q.push(i);
      std::this_thread::sleep_for(200us);
    }
    q.close();
  });
  std::vector<int> got;
  int v = 0;
  while (q.pop(v, 5s) == Pop::kItem) {
    got.push_back(v);
    std::this_thread::sleep_for(2ms);  // ten times slower than the producer
  }
  producer.join();
  REQUIRE(!got.empty());
  CHECK(std::is_sorted(got.begin(), got.end()));
  CHECK(std::adjacent_find(got.begin(), got.end()) == got.end());
  CHECK(got.back() == kItems - 1);  // the newest survives
  CHECK(static_cast<std::int64_t>(got.size()) + q.dropped() == kItems);
  CHECK(q.dropped() > kItems / 2);
}

TEST_CASE("a realtime file behind a slow consumer: newest frames, drops counted, bounded latency", "[av][live]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  const std::string clip = make_clip("slow.mp4", 160, 128, 30, 30.0, 2);
  LiveOptions o;
  o.realtime = true;
  LiveSource live(clip, o);
  CHECK_FALSE(live.reencodes());
  CHECK_FALSE(live.is_camera());
  CHECK(live.frame_rate_hz() == Approx(30.0));
  std::vector<LiveFrame> got;
  LiveFrame f;
  std::vector<double> age_ms;
  while (live.next(f)) {
    age_ms.push_back(f.latency_ms());
    got.push_back(f);
    std::this_thread::sleep_for(80ms);  // 2.4 frame intervals of work per frame
  }
  const auto st = live.stats();
  CHECK(st.frames_captured == 30);
  CHECK(st.frames_delivered == static_cast<std::int64_t>(got.size()));
  CHECK(st.frames_delivered + st.frames_dropped == 30);
  CHECK(st.frames_dropped >= 15);
  CHECK(got.back().dropped_total == st.frames_dropped);
  for (std::size_t i = 1; i < got.size(); ++i) {
    CHECK(got[i].field.frame_index() > got[i - 1].field.frame_index());
    // The pacing: capture times follow the stream's timestamps (1/30 s per frame).
    const double dt_ms = ms(got[i].captured - got[i - 1].captured);
    const double expected_ms = 1000.0 * static_cast<double>(got[i].field.frame_index() - got[i - 1].field.frame_index()) / 30.0;
    CHECK(dt_ms == Approx(expected_ms).margin(15.0));
    CHECK(got[i].field.time_s() == Approx(static_cast<double>(got[i].field.frame_index()) / 30.0).margin(1e-6));
  }
  // Never a stale queue: a frame is at most one consumer step (80 ms) plus a frame old.
  for (std::size_t i = 1; i < age_ms.size(); ++i) CHECK(age_ms[i] < 80.0 + 33.3 + 40.0);
  for (const auto& g : got) CHECK(g.pipeline_latency_ms() < 50.0);
  // The whole 1 s clip took about 1 s: paced, not read as fast as possible.
  CHECK(ms(got.back().captured - got.front().captured) > 700.0);
}

TEST_CASE("direct decode gives MvSource's fields, re-encoding gives the known motion", "[av][live]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  const std::string clip = make_clip("shift.mp4", 160, 128, 12, 25.0, 2);
  std::vector<mvnav::MotionField> reference;
  {
    auto src = mvnav::av::MvSource::open(clip);
    mvnav::MotionField m;
    while (src.next(m)) reference.push_back(m);
  }
  REQUIRE(reference.size() == 12);
  SECTION("direct") {
    LiveOptions o;
    o.realtime = true;  // paced: a fast consumer loses nothing
    o.queue_frames = 2;
    LiveSource live(clip, o);
    REQUIRE_FALSE(live.reencodes());
    LiveFrame f;
    std::size_t n = 0;
    while (live.next(f)) {
      REQUIRE(n < reference.size());
      CHECK(f.field == reference[n]);
      ++n;
    }
    CHECK(n == reference.size());
    CHECK(live.stats().frames_dropped == 0);
  }
  SECTION("re-encoded") {
    LiveOptions o;
    o.realtime = true;
    o.queue_frames = 2;
    o.force_reencode = true;
    o.encoder.output_path = tmp("reencoded.mkv");
    std::filesystem::remove(o.encoder.output_path);
    LiveSource live(clip, o);
    REQUIRE(live.reencodes());
    CHECK(live.description().find("re-encoded with mpeg4") != std::string::npos);
    LiveFrame f;
    int p_frames = 0;
    while (live.next(f)) {
      if (f.field.frame_index() == 0) continue;
      ++p_frames;
      // Content moved right 2 px: its reference sits 2 px left, motion_x = -2 px.
      CHECK(median_dx(f.field) == Approx(-2.0).margin(0.25));
    }
    CHECK(p_frames == 11);
    CHECK_FALSE(std::filesystem::exists(o.encoder.output_path));  // not before finish()
    live.finish();
    REQUIRE(std::filesystem::exists(o.encoder.output_path));
    auto back = mvnav::av::MvSource::open(o.encoder.output_path);
    int frames = 0;
    mvnav::MotionField m;
    while (back.next(m)) ++frames;
    CHECK(frames == 12);
  }
}

TEST_CASE("a truncated file ends with StreamLost naming it, after its frames", "[av][live]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  const std::string avi = tmp("whole.avi");
  mvnav::testing::write_test_video(avi, "mpeg4", 160, 128, 20);
  const std::string cut = tmp("cut.avi");
  mvnav::testing::write_truncated_copy(avi, cut, 0.5);
  LiveSource live(cut);
  LiveFrame f;
  int n = 0;
  try {
    while (live.next(f)) ++n;
    FAIL("a truncated file ended as if complete");
  } catch (const mvnav::av::StreamLost& e) {
    CHECK_THAT(e.what(), Catch::Matchers::Contains("cut.avi") && Catch::Matchers::Contains("truncated"));
  }
  CHECK(n > 0);
  CHECK(n < 20);
}

TEST_CASE("a pipe that stops delivering mid-run is StreamLost within the stall timeout", "[av][live]") {
  mvnav::av::set_ffmpeg_log_quiet(true);
  const std::string clip = tmp("stream.ts");
  if (!std::filesystem::exists(clip)) {
    mvnav::av::EncoderOptions eo;
    eo.width_px = 160;
    eo.height_px = 128;
    eo.frame_rate_hz = 25;
    eo.output_path = clip;
    mvnav::av::MvEncoder enc(eo);
    // Moving noise: large frames, so the stalled part is well past the reader's probe.
    std::vector<std::uint8_t> noise(400 * 128);
    std::uint32_t r = 12345;
    for (auto& p : noise) p = static_cast<std::uint8_t>((r = r * 1664525u + 1013904223u) >> 24);
    mvnav::GrayImage img(160, 128);
    for (int i = 0; i < 100; ++i) {
      for (int y = 0; y < 128; ++y)
        for (int x = 0; x < 160; ++x) img.at(x, y) = noise[static_cast<std::size_t>(y * 400 + x + 2 * i)];
      (void)enc.encode(img.view());
    }
    enc.finish();
  }
  std::ifstream in(clip, std::ios::binary);
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string fifo = tmp("fifo.ts");
  std::filesystem::remove(fifo);
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  std::atomic<bool> release{false};
  std::thread writer([&] {
    std::FILE* out = std::fopen(fifo.c_str(), "wb");  // blocks until the reader opens
    if (out == nullptr) return;
    std::fwrite(bytes.data(), 1, bytes.size() * 7 / 10, out);
    std::fflush(out);
    for (int i = 0; i < 600 && !release.load(); ++i) std::this_thread::sleep_for(10ms);  // stalls, pipe open
    std::fclose(out);
  });
  struct Joiner {  // a failed assertion must not leave the writer joinable
    std::atomic<bool>& release;
    std::thread& t;
    ~Joiner() {
      release = true;
      if (t.joinable()) t.join();
    }
  } joiner{release, writer};
  {
    LiveOptions o;
    o.stall_timeout_s = 0.5;
    o.open_timeout_s = 5;
    const auto t_open = LiveClock::now();
    LiveSource live(fifo, o);
    LiveFrame f;
    int n = 0;
    auto t_last = LiveClock::now();
    try {
      while (live.next(f)) {
        ++n;
        t_last = LiveClock::now();
      }
      FAIL("a stalled pipe ended as if complete");
    } catch (const mvnav::av::StreamLost& e) {
      CHECK_THAT(e.what(), Catch::Matchers::Contains("fifo.ts") && Catch::Matchers::Contains("stopped"));
    }
    CHECK(n >= 1);
    CHECK(live.stats().frames_captured > 30);  // about 70 of the 100 frames arrived
    CHECK(live.stats().frames_captured < 100);
    CHECK(ms(LiveClock::now() - t_last) < 1500.0);
    CHECK(ms(LiveClock::now() - t_open) < 5000.0);
  }
  std::filesystem::remove(fifo);
}

TEST_CASE("a FIFO nobody writes to: the open gives up after open_timeout_s, or at once on an interrupt",
          "[av][live][fifo]") {
  const std::string fifo = tmp("nowriter.fifo");
  std::filesystem::remove(fifo);
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  LiveOptions o;
  o.input_format = "rawvideo";
  o.width_px = 64;
  o.height_px = 48;
  o.frame_rate_hz = 10;
  o.pixel_format = "gray";
  o.open_timeout_s = 0.5;
  auto t0 = LiveClock::now();
  CHECK_THROWS_WITH(LiveSource(fifo, o), Catch::Matchers::Contains("cannot open '" + fifo + "': nothing arrived within 0.5 s"));
  const double waited_ms = ms(LiveClock::now() - t0);
  CHECK(waited_ms >= 450.0);
  CHECK(waited_ms < 5000.0);  // generous: the old open(2) never returned

  std::atomic<bool> interrupt{false};
  o.open_timeout_s = 60;
  o.interrupt = &interrupt;
  std::thread raise([&] {
    std::this_thread::sleep_for(200ms);
    interrupt = true;
  });
  t0 = LiveClock::now();
  CHECK_THROWS_AS(LiveSource(fifo, o), mvnav::Interrupted);
  raise.join();
  CHECK(ms(LiveClock::now() - t0) < 2000.0);
  std::filesystem::remove(fifo);
}

TEST_CASE("raw frames through a FIFO are stamped on arrival: a writer's pause is a time gap while it lasts",
          "[av][live][fifo]") {
  const std::string fifo = tmp("raw.fifo");
  std::filesystem::remove(fifo);
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  constexpr int kW = 64, kH = 48;
  std::atomic<bool> quit{false};
  std::thread writer([&] {
    std::FILE* out = std::fopen(fifo.c_str(), "wb");  // blocks until the reader opens
    if (out == nullptr) return;
    std::vector<std::uint8_t> img(kW * kH);
    for (int i = 0; i < 16 && !quit.load(); ++i) {
      for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x)
          img[static_cast<std::size_t>(y * kW + x)] = static_cast<std::uint8_t>(128 + 60 * std::sin((x + 2 * i) * 0.4) * std::cos(y * 0.3));
      std::fwrite(img.data(), 1, img.size(), out);
      std::fflush(out);
      std::this_thread::sleep_for(i == 7 ? 600ms : 20ms);  // the stall: after frame 7
    }
    std::fclose(out);
  });
  struct Joiner {
    std::atomic<bool>& quit;
    std::thread& t;
    ~Joiner() {
      quit = true;
      if (t.joinable()) t.join();
    }
  } joiner{quit, writer};
  LiveOptions o;
  o.input_format = "rawvideo";
  o.width_px = kW;
  o.height_px = kH;
  o.frame_rate_hz = 50;  // the file's own time stamps would say 20 ms apart, pause or not
  o.pixel_format = "gray";
  o.queue_frames = 2;
  o.open_timeout_s = 10;
  o.stall_timeout_s = 10;
  LiveSource live(fifo, o);
  CHECK(live.arrival_stamped());
  std::vector<std::pair<std::int64_t, double>> got;  // (frame index, time_s) of the delivered frames
  int timeouts_in_pause = 0;
  LiveFrame f;
  try {
    while (true) {
      const auto r = live.next_until(f, LiveClock::now() + 100ms);
      if (r == LiveSource::Next::kEnd) break;
      if (r == LiveSource::Next::kTimeout) {
        if (!got.empty() && got.back().first <= 7) ++timeouts_in_pause;
        continue;
      }
      got.emplace_back(f.field.frame_index(), f.field.time_s());
    }
    FAIL("a pipe's end counted as a complete file");
  } catch (const mvnav::av::StreamLost& e) {
    CHECK_THAT(e.what(), Catch::Matchers::Contains("raw.fifo") && Catch::Matchers::Contains("ended"));
  }
  CHECK(live.stats().frames_captured == 16);
  REQUIRE(got.size() >= 2);
  CHECK(got.front().second < 0.3);  // from the first frame's arrival (a late consumer may drop it)
  // The pause after frame 7 is the largest gap between delivered frames, by arrival; the
  // file's own time stamps would have said 20 ms (bounds generous for a loaded machine).
  std::size_t widest = 1;
  for (std::size_t i = 1; i < got.size(); ++i)
    if (got[i].second - got[i - 1].second > got[widest].second - got[widest - 1].second) widest = i;
  CHECK(got[widest].second - got[widest - 1].second > 0.3);
  CHECK(got[widest - 1].first <= 7);
  CHECK(got[widest].first >= 8);
  CHECK(timeouts_in_pause >= 2);  // the consumer heard nothing while it lasted
  std::filesystem::remove(fifo);
}

TEST_CASE("a missing camera device fails at once with a clear message", "[av][live]") {
  const auto t0 = LiveClock::now();
  try {
    LiveSource live("/dev/video99");
    FAIL("opened a camera that does not exist");
  } catch (const mvnav::IoError& e) {
    CHECK_THAT(e.what(), Catch::Matchers::Contains("camera '/dev/video99'") && Catch::Matchers::Contains("no such device"));
  }
  CHECK(ms(LiveClock::now() - t0) < 1000.0);
  LiveOptions bad;
  bad.pixel_format = "nosuchformat";
  CHECK_THROWS_AS(LiveSource("/dev/video99", bad), mvnav::ConfigError);
  bad = {};
  bad.queue_frames = 3;
  CHECK_THROWS_AS(bad.validate(), mvnav::ConfigError);
  // A node that is not a camera: FFmpeg's V4L2 demuxer (libavdevice, loaded when a camera is
  // opened) is found and refuses it, rather than the format being unknown.
  try {
    LiveSource live("/dev/null");
    FAIL("opened /dev/null as a camera");
  } catch (const mvnav::Error& e) {
    CHECK_THAT(e.what(), Catch::Matchers::Contains("camera '/dev/null'") &&
                             !Catch::Matchers::Contains("unknown input format") && !Catch::Matchers::Contains("could not be loaded"));
  }
  // A node that is not a V4L2 device: its controls cannot be opened, with the reason.
  CHECK_THROWS_WITH(mvnav::av::open_v4l2_controls("/dev/null"),
                    Catch::Matchers::Contains("'/dev/null' is not a V4L2 video device"));
}

namespace {

/// A camera's controls in memory: which exist, their values, which refuse to be set.
class FakeControls : public mvnav::av::ControlDevice {
 public:
  std::map<mvnav::av::AutoControl, mvnav::av::ControlInfo> info;
  std::map<mvnav::av::AutoControl, std::int32_t> value;
  std::map<mvnav::av::AutoControl, bool> refuse;
  std::optional<mvnav::av::ControlInfo> query(mvnav::av::AutoControl c) override {
    auto it = info.find(c);
    if (it == info.end()) return std::nullopt;
    return it->second;
  }
  std::optional<std::int32_t> get(mvnav::av::AutoControl c, std::string&) override { return value[c]; }
  bool set(mvnav::av::AutoControl c, std::int32_t v, std::string& error) override {
    if (refuse[c]) {
      error = "Input/output error";
      return false;
    }
    value[c] = v;
    return true;
  }
};

}  // namespace

TEST_CASE("lock_auto_controls switches exposure to manual, gain and white balance off, and says so",
          "[av][live][v4l2]") {
  using mvnav::av::AutoControl;
  FakeControls cam;
  cam.info[AutoControl::kExposureAuto] = {"Auto Exposure", 0, 3, false, {1, 3}};  // UVC: manual, aperture priority
  cam.value[AutoControl::kExposureAuto] = 3;
  cam.info[AutoControl::kAutoGain] = {"Gain, Automatic", 0, 1, false, {}};
  cam.value[AutoControl::kAutoGain] = 1;
  cam.info[AutoControl::kAutoWhiteBalance] = {"White Balance, Automatic", 0, 1, false, {}};
  cam.value[AutoControl::kAutoWhiteBalance] = 1;
  cam.refuse[AutoControl::kAutoWhiteBalance] = true;
  cam.info[AutoControl::kExposureAutoPriority] = {"Exposure, Dynamic Framerate", 0, 1, false, {}};
  cam.value[AutoControl::kExposureAutoPriority] = 0;
  const auto report = mvnav::av::lock_auto_controls(cam);
  REQUIRE(report.size() == 5);
  CHECK(cam.value[AutoControl::kExposureAuto] == 1);
  CHECK(cam.value[AutoControl::kAutoGain] == 0);
  CHECK(cam.value[AutoControl::kAutoWhiteBalance] == 1);  // refused: stays on
  CHECK(report[0] == "exposure_auto: aperture priority (3) -> manual (1)");
  CHECK(report[1] == "exposure_auto_priority: already off (0)");
  CHECK(report[2] == "gain_automatic: on (1) -> off (0)");
  CHECK(report[3] == "white_balance_automatic: could not set off (0): Input/output error (stays on (1))");
  CHECK(report[4] == "brightness_automatic: not present");

  FakeControls auto_only;  // an exposure menu without a manual entry is left alone
  auto_only.info[AutoControl::kExposureAuto] = {"Auto Exposure", 0, 3, false, {0, 3}};
  auto_only.value[AutoControl::kExposureAuto] = 3;
  CHECK(mvnav::av::lock_auto_controls(auto_only)[0] == "exposure_auto: the camera offers no manual mode, left automatic");
  CHECK(auto_only.value[AutoControl::kExposureAuto] == 3);
}
