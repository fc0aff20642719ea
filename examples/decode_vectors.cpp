// decode_vectors: read any video FFmpeg opens and print, per frame, its type, vector count
// and the median vertical motion in pixels. Usage: mvnav_example_decode_vectors VIDEO
#include <mvnav/av/mv_source.hpp>
#include <mvnav/error.hpp>

#include <algorithm>
#include <cstdio>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s VIDEO\n", argv[0]);
    return 2;
  }
  try {
    auto source = mvnav::av::MvSource::open(argv[1]);
    mvnav::MotionField field;
    std::vector<double> dy;
    while (source.next(field)) {
      dy.clear();
      for (const auto& v : field.vectors()) dy.push_back(v.motion_px().y());
      double median = 0.0;
      if (!dy.empty()) {
        std::nth_element(dy.begin(), dy.begin() + static_cast<std::ptrdiff_t>(dy.size() / 2), dy.end());
        median = dy[dy.size() / 2];
      }
      std::printf("%lld %.3f %c %zu %.2f\n", static_cast<long long>(field.frame_index()), field.time_s(),
                  mvnav::to_char(field.type()), field.size(), median);
    }
  } catch (const mvnav::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
