#pragma once
/// @file image.hpp  Minimal image types shared by the simulator and the encoder.
#include "mvnav/export.hpp"

#include <cstdint>
#include <vector>

namespace mvnav {

/// Pixel layouts accepted by the encoder.
enum class PixelFormat : std::uint8_t { kGray8, kYuv420p };

/// A non-owning view of one raw frame. For kGray8 only plane 0 is used; for kYuv420p
/// planes 1 and 2 are the half-size chroma planes (U, V).
struct ImageView {
  int width_px = 0;
  int height_px = 0;
  PixelFormat format = PixelFormat::kGray8;
  const std::uint8_t* data[3] = {nullptr, nullptr, nullptr};
  int stride[3] = {0, 0, 0};  ///< bytes per row of each plane
};

/// An owning 8-bit grey image, row-major, stride == width.
struct MVNAV_API GrayImage {
  int width_px = 0;
  int height_px = 0;
  std::vector<std::uint8_t> pixels{};

  GrayImage() = default;
  GrayImage(int w, int h, std::uint8_t fill = 0)
      : width_px(w), height_px(h), pixels(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), fill) {}

  [[nodiscard]] std::uint8_t& at(int x, int y) noexcept {
    return pixels[static_cast<std::size_t>(y) * static_cast<std::size_t>(width_px) + static_cast<std::size_t>(x)];
  }
  [[nodiscard]] std::uint8_t at(int x, int y) const noexcept {
    return pixels[static_cast<std::size_t>(y) * static_cast<std::size_t>(width_px) + static_cast<std::size_t>(x)];
  }
  [[nodiscard]] ImageView view() const noexcept {
    ImageView v;
    v.width_px = width_px;
    v.height_px = height_px;
    v.format = PixelFormat::kGray8;
    v.data[0] = pixels.data();
    v.stride[0] = width_px;
    return v;
  }
};

}  // namespace mvnav
