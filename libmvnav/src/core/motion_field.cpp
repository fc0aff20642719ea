#include "mvnav/motion_field.hpp"

#include <algorithm>

namespace mvnav {

char to_char(PictureType type) noexcept {
  switch (type) {
    case PictureType::kI: return 'I';
    case PictureType::kP: return 'P';
    case PictureType::kB: return 'B';
    case PictureType::kUnknown: break;
  }
  return '?';
}

PictureType picture_type_from_char(char c) noexcept {
  switch (c) {
    case 'I': return PictureType::kI;
    case 'P': return PictureType::kP;
    case 'B': return PictureType::kB;
    default: return PictureType::kUnknown;
  }
}

void MacroblockGrid::assign(const MotionField& field) {
  cols_ = field.mb_cols();
  rows_ = field.mb_rows();
  const auto cells = static_cast<std::size_t>(cols_) * static_cast<std::size_t>(rows_);
  offsets_.assign(cells + 1, 0);
  cursor_.resize(cells);
  auto cell_of = [this](const BlockVector& v) {
    const int c = std::clamp(v.dst_x / kMbSize, 0, std::max(cols_ - 1, 0));
    const int r = std::clamp(v.dst_y / kMbSize, 0, std::max(rows_ - 1, 0));
    return static_cast<std::size_t>(r * cols_ + c);
  };
  const auto vs = field.vectors();
  if (cells == 0) {
    vectors_.clear();
    return;
  }
  // Counting sort by cell keeps the vectors of one cell contiguous and in FFmpeg's order.
  for (const auto& v : vs) ++offsets_[cell_of(v) + 1];
  for (std::size_t i = 0; i < cells; ++i) offsets_[i + 1] += offsets_[i];
  std::copy(offsets_.begin(), offsets_.end() - 1, cursor_.begin());
  vectors_.resize(vs.size());
  for (const auto& v : vs) vectors_[cursor_[cell_of(v)]++] = v;
}

int MacroblockGrid::filled_cells() const noexcept {
  int n = 0;
  for (std::size_t i = 0; i + 1 < offsets_.size(); ++i) n += offsets_[i + 1] > offsets_[i] ? 1 : 0;
  return n;
}

}  // namespace mvnav
