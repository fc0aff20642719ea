// libFuzzer target: any bytes as a video through MvSource::open_memory (a custom AVIOContext
// over the bytes), decoding fields and luma as mvnav-odom does and computing the texture
// centroids from each picture. FFmpeg's own parsers are fuzzed upstream; this checks what
// libmvnav makes of whatever they hand back (sizes, side data, timestamps, errors).
#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/mv_source.hpp"
#include "mvnav/error.hpp"
#include "mvnav/image.hpp"
#include "mvnav/motion_field.hpp"
#include "mvnav/texture_centroid.hpp"

#include <cstddef>
#include <cstdint>
#include <span>

namespace {

// Frames decoded per input: a few GOPs of a small clip, bounded time per input.
constexpr int kMaxFrames = 32;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = (mvnav::av::set_ffmpeg_log_quiet(true), true);
  (void)quiet;
  try {
    auto source = mvnav::av::MvSource::open_memory(std::span<const std::uint8_t>(data, size), {}, "fuzz");
    (void)source.codec_name();
    (void)source.frame_rate_hz();
    mvnav::MotionField field;
    mvnav::GrayImage luma;
    for (int n = 0; n < kMaxFrames && source.next(field, &luma); ++n) {
      if (luma.width_px == field.width_px() && luma.height_px == field.height_px())
        mvnav::compute_texture_centroids(luma.view(), field, static_cast<int>(0.4 * field.height_px()));
      (void)source.progress();
    }
  } catch (const mvnav::Error&) {
    // Not a video, no video stream, a codec without vectors, corrupt beyond concealment.
  }
  return 0;
}
