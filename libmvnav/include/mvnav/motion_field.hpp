#pragma once
/// @file motion_field.hpp  One frame's motion vectors, as FFmpeg's decoders export them.
///
/// Image convention (used throughout libmvnav):
/// - Pixel coordinates (u, v): u to the right, v down, origin at the top-left *corner*
///   of the top-left pixel. Pixel (i, j) covers [i, i+1) x [j, j+1); its centre is
///   (i + 0.5, j + 0.5). The principal point of an ideal camera is (W/2, H/2).
/// - A block's `dst_x, dst_y` is its centre in the current frame (FFmpeg puts the centre
///   of the 16x16 macroblock at column mb_x*16 + 8, which is exactly the block centre
///   in this convention).
/// - `motion_x / motion_scale` (sub-pel exact) is the displacement from the block centre
///   to where its content sits in the reference frame: reference = dst + motion/scale.
///   For a past reference the scene's image flow, previous -> current, is
///   -motion/motion_scale. `src_x, src_y` are FFmpeg's integer (truncated) copies.
/// - `source < 0`: the reference is in the past (P and B); `source > 0`: in the future (B).
#include "mvnav/export.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <span>
#include <vector>

namespace mvnav {

/// Frame sizes libmvnav analyses, px each way: at least one 16x16 macroblock, at most what
/// CameraSetup accepts.
inline constexpr int kMinFrameSidePx = 16;
inline constexpr int kMaxFrameSidePx = 8192;

/// Picture coding type of a decoded frame.
enum class PictureType : std::uint8_t { kUnknown, kI, kP, kB };

/// 'I', 'P', 'B' or '?' for unknown.
[[nodiscard]] MVNAV_API char to_char(PictureType type) noexcept;
/// Inverse of to_char(); any other character gives kUnknown.
[[nodiscard]] MVNAV_API PictureType picture_type_from_char(char c) noexcept;

/// Direction of a block's reference frame.
enum class RefDirection : std::int8_t { kPast = -1, kFuture = 1 };

/// One block's motion vector, field for field FFmpeg's AVMotionVector (without `flags`).
struct MVNAV_API BlockVector {
  std::int32_t source = -1;     ///< < 0 past reference, > 0 future reference
  std::uint8_t w = 16;          ///< block width, px
  std::uint8_t h = 16;          ///< block height, px
  std::int16_t src_x = 0;       ///< FFmpeg's integer reference position (truncated), px
  std::int16_t src_y = 0;
  std::int16_t dst_x = 0;       ///< block centre in the current frame, px
  std::int16_t dst_y = 0;
  std::int32_t motion_x = 0;    ///< displacement to the reference, in 1/motion_scale px
  std::int32_t motion_y = 0;
  std::uint16_t motion_scale = 1;  ///< sub-pel denominator: 2 half-pel, 4 quarter-pel

  [[nodiscard]] RefDirection direction() const noexcept {
    return source > 0 ? RefDirection::kFuture : RefDirection::kPast;
  }
  /// Block centre in the current frame, px.
  [[nodiscard]] Eigen::Vector2d center_px() const noexcept { return {dst_x, dst_y}; }
  /// Exact displacement centre -> reference position, px (motion / motion_scale).
  [[nodiscard]] Eigen::Vector2d motion_px() const noexcept {
    const double s = motion_scale == 0 ? 1.0 : static_cast<double>(motion_scale);
    return {motion_x / s, motion_y / s};
  }
  /// Exact position of the block's content in the reference frame, px.
  [[nodiscard]] Eigen::Vector2d reference_px() const noexcept { return center_px() + motion_px(); }
  /// True when the block did not move (motion_x == motion_y == 0).
  [[nodiscard]] bool is_zero() const noexcept { return motion_x == 0 && motion_y == 0; }

  friend bool operator==(const BlockVector&, const BlockVector&) = default;
};

/// Where a block's vector measures the motion, relative to the block centre, px (see
/// texture_centroid.hpp). Block matching finds one displacement for the whole block; when the
/// motion varies across the block (perspective), that displacement is the motion at the
/// point the block's texture weighs most, not at its centre.
struct BlockOffset {
  float dx_px = 0.0f;
  float dy_px = 0.0f;
  friend bool operator==(const BlockOffset&, const BlockOffset&) = default;
};

/// One frame's motion vectors plus what is needed to interpret them.
///
/// A value type. `reset()` keeps the vector storage, so a reader that fills one
/// MotionField per frame does not allocate once the stream is steady.
/// Thread-safety: const members are safe for concurrent readers.
class MVNAV_API MotionField {
 public:
  MotionField() = default;
  /// An empty field of the given frame size (px).
  MotionField(int width_px, int height_px) : width_px_(width_px), height_px_(height_px) {}

  /// Clears the vectors (keeping capacity) and sets the frame's metadata.
  void reset(std::int64_t frame_index, double time_s, PictureType type, int width_px,
             int height_px) noexcept {
    frame_index_ = frame_index;
    time_s_ = time_s;
    type_ = type;
    width_px_ = width_px;
    height_px_ = height_px;
    vectors_.clear();
    centroids_.clear();
  }

  /// Display-order index of the frame, from 0.
  [[nodiscard]] std::int64_t frame_index() const noexcept { return frame_index_; }
  /// Presentation time, s, from the start of the stream.
  [[nodiscard]] double time_s() const noexcept { return time_s_; }
  [[nodiscard]] PictureType type() const noexcept { return type_; }
  [[nodiscard]] int width_px() const noexcept { return width_px_; }
  [[nodiscard]] int height_px() const noexcept { return height_px_; }
  /// Macroblock columns/rows (16 px cells, partial edge cells counted).
  [[nodiscard]] int mb_cols() const noexcept { return (width_px_ + 15) / 16; }
  [[nodiscard]] int mb_rows() const noexcept { return (height_px_ + 15) / 16; }

  [[nodiscard]] std::span<const BlockVector> vectors() const noexcept { return vectors_; }
  [[nodiscard]] std::size_t size() const noexcept { return vectors_.size(); }
  [[nodiscard]] bool empty() const noexcept { return vectors_.empty(); }

  void set_frame_index(std::int64_t i) noexcept { frame_index_ = i; }
  void set_time_s(double t) noexcept { time_s_ = t; }
  void set_type(PictureType t) noexcept { type_ = t; }
  void add(const BlockVector& v) { vectors_.push_back(v); }
  void reserve(std::size_t n) { vectors_.reserve(n); }
  /// Direct access for bulk fills (readers); keep vectors consistent with the frame size.
  [[nodiscard]] std::vector<BlockVector>& mutable_vectors() noexcept { return vectors_; }

  /// Optional texture centroids, one per vector in the same order (compute_texture_centroids()
  /// fills them from the current picture); empty when the field has none (decoded files,
  /// mv logs). Consumers use them only when there is exactly one per vector.
  [[nodiscard]] std::span<const BlockOffset> centroids() const noexcept { return centroids_; }
  [[nodiscard]] bool has_centroids() const noexcept { return !centroids_.empty() && centroids_.size() == vectors_.size(); }
  [[nodiscard]] std::vector<BlockOffset>& mutable_centroids() noexcept { return centroids_; }

  friend bool operator==(const MotionField&, const MotionField&) = default;

 private:
  std::int64_t frame_index_ = 0;
  double time_s_ = 0.0;
  PictureType type_ = PictureType::kUnknown;
  int width_px_ = 0;
  int height_px_ = 0;
  std::vector<BlockVector> vectors_{};
  std::vector<BlockOffset> centroids_{};
};

/// Macroblock-grid view of a MotionField: cols x rows cells of 16x16 px (20x15 at
/// 320x240; a partial edge block is a cell of its own). Each cell lists the vectors whose
/// block centre lies inside it: one for a 16x16 block, several for H.264 partitions, none
/// for an intra or skipped-without-vector block.
///
/// `assign()` reuses the grid's buffers, so one grid per stream does not allocate per
/// frame. The grid copies the vectors; it does not refer to the field afterwards.
class MVNAV_API MacroblockGrid {
 public:
  static constexpr int kMbSize = 16;

  MacroblockGrid() = default;
  explicit MacroblockGrid(const MotionField& field) { assign(field); }

  /// Rebuilds the view from `field`. Vectors whose centre lies outside the frame are
  /// put into the nearest edge cell.
  void assign(const MotionField& field);

  [[nodiscard]] int cols() const noexcept { return cols_; }
  [[nodiscard]] int rows() const noexcept { return rows_; }
  /// Vectors of cell (col, row). Precondition: 0 <= col < cols(), 0 <= row < rows().
  [[nodiscard]] std::span<const BlockVector> cell(int col, int row) const noexcept {
    const auto i = static_cast<std::size_t>(row * cols_ + col);
    return std::span<const BlockVector>(vectors_).subspan(offsets_[i], offsets_[i + 1] - offsets_[i]);
  }
  /// True when the cell holds no vector (intra or missing block).
  [[nodiscard]] bool is_empty(int col, int row) const noexcept { return cell(col, row).empty(); }
  /// Number of cells holding at least one vector.
  [[nodiscard]] int filled_cells() const noexcept;

 private:
  int cols_ = 0;
  int rows_ = 0;
  std::vector<std::size_t> offsets_{0};
  std::vector<BlockVector> vectors_{};
  std::vector<std::size_t> cursor_{};
};

}  // namespace mvnav
