#pragma once
// A 320x240 clip at 10 fps of a textured floor sliding down the picture, as it does when the
// robot drives forward: the live and cliff-session tests' input.
#include "mvnav/av/mv_encoder.hpp"
#include "mvnav/image.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>

namespace mvnav::testing {

/// Writes the clip to `path` unless it exists; returns `path`. With `moving_frames` >= 0 the
/// floor stops dead after that many frames (a robot stopping within one frame).
inline std::string sliding_floor_clip(const std::string& path, int frames, int moving_frames = -1) {
  if (std::filesystem::exists(path)) return path;
  const int w = 320, h = 240, dy = 3;
  av::EncoderOptions eo;
  eo.width_px = w;
  eo.height_px = h;
  eo.frame_rate_hz = 10.0;
  eo.output_path = path;
  av::MvEncoder enc(eo);
  GrayImage img(w, h);
  for (int i = 0; i < frames; ++i) {
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const int moved = moving_frames < 0 ? i : std::min(i, moving_frames);
        const double v = y - moved * dy;  // content moves down by dy per frame
        img.at(x, y) = static_cast<std::uint8_t>(128 + 50 * std::sin(x * 0.37 + std::sin(v * 0.11) * 3) +
                                                 40 * std::cos(v * 0.29 + x * 0.05));
      }
    (void)enc.encode(img.view());
  }
  enc.finish();
  return path;
}

}  // namespace mvnav::testing
