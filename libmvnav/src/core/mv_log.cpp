#include "mvnav/mv_log.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <array>
#include <charconv>
#include <cmath>
#include <istream>
#include <limits>
#include <ostream>

namespace mvnav {

namespace {

constexpr std::size_t kMaxColumns = 17;
constexpr std::array<std::string_view, kMaxColumns> kNames = {
    "frame", "time_s", "type", "source", "w", "h", "dst_x", "dst_y", "motion_x",
    "motion_y", "motion_scale", "src_x", "src_y", "frame_w", "frame_h", "centroid_dx", "centroid_dy"};

enum Col : std::size_t {
  kFrame, kTime, kType, kSource, kW, kH, kDstX, kDstY, kMotionX, kMotionY, kScale, kSrcX, kSrcY, kFrameW, kFrameH,
  kCentroidX, kCentroidY
};

class LineParser {
 public:
  LineParser(const std::string& name, std::int64_t line_no, std::size_t columns)
      : name_(name), line_no_(line_no), columns_(columns) {}

  void split(std::string_view line) {
    std::size_t n = 0;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      if (n == columns_) fail_count(n + 1);
      fields_[n++] = line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    if (n != columns_) fail_count(n);
  }

  [[nodiscard]] std::string_view field(Col c) const { return fields_[c]; }

  template <typename T>
  [[nodiscard]] T integer(Col c, long long lo, long long hi) const {
    const std::string_view f = fields_[c];
    long long v = 0;
    const auto [ptr, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
    if (f.empty() || ec != std::errc() || ptr != f.data() + f.size() || v < lo || v > hi)
      fail(c, fmt::format("an integer in [{}, {}]", lo, hi));
    return static_cast<T>(v);
  }

  [[nodiscard]] double real(Col c) const {
    const std::string_view f = fields_[c];
    double v = 0.0;
    const auto [ptr, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
    if (f.empty() || ec != std::errc() || ptr != f.data() + f.size() || !std::isfinite(v))
      fail(c, "a finite number");
    return v;
  }

  [[noreturn]] void fail(Col c, std::string_view expected) const {
    throw FormatError(fmt::format("{}:{}: column '{}': expected {}, got '{}'", name_, line_no_, kNames[c], expected,
                                  fields_[c]));
  }
  [[noreturn]] void fail_count(std::size_t n) const {
    throw FormatError(fmt::format("{}:{}: expected {} comma-separated columns, got {}", name_, line_no_, columns_, n));
  }

 private:
  const std::string& name_;
  std::int64_t line_no_;
  std::size_t columns_;
  std::array<std::string_view, kMaxColumns> fields_{};
};

}  // namespace

bool is_mv_log_header(std::string_view first_line) noexcept {
  if (!first_line.empty() && first_line.back() == '\r') first_line.remove_suffix(1);
  return first_line == kMvLogHeader || first_line == kMvLogHeaderV2;
}

MvLogWriter::MvLogWriter(std::ostream& out, bool centroids) : out_(&out), centroids_(centroids) {
  *out_ << (centroids_ ? kMvLogHeaderV2 : kMvLogHeader) << '\n';
}

void MvLogWriter::write(const MotionField& field) {
  buffer_.clear();
  auto it = std::back_inserter(buffer_);
  const char type = to_char(field.type());
  const std::string_view end = centroids_ ? ",,\n" : "\n";
  if (field.empty()) {
    fmt::format_to(it, "{},{},{},,,,,,,,,,,{},{}{}", field.frame_index(), field.time_s(), type, field.width_px(),
                   field.height_px(), end);
  } else {
    const bool with = centroids_ && field.has_centroids();
    const auto vs = field.vectors();
    for (std::size_t i = 0; i < vs.size(); ++i) {
      const BlockVector& v = vs[i];
      fmt::format_to(it, "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}", field.frame_index(), field.time_s(), type,
                     v.source, v.w, v.h, v.dst_x, v.dst_y, v.motion_x, v.motion_y, v.motion_scale, v.src_x, v.src_y,
                     field.width_px(), field.height_px());
      if (with)
        fmt::format_to(it, ",{},{}\n", field.centroids()[i].dx_px, field.centroids()[i].dy_px);
      else
        fmt::format_to(it, "{}", end);
    }
  }
  out_->write(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
  ++frames_;
}

MvLogReader::MvLogReader(std::istream& in, std::string name) : in_(&in), name_(std::move(name)) {
  do {
    if (!read_line()) throw FormatError(fmt::format("{}: empty file; expected the motion-vector log header '{}'", name_, kMvLogHeader));
  } while (!line_.empty() && line_.front() == '#');
  if (!is_mv_log_header(line_))
    throw FormatError(fmt::format("{}:{}: not a motion-vector log: expected the header '{}'", name_, line_no_,
                                  kMvLogHeader));
  v2_ = line_ == kMvLogHeaderV2;  // read_line() dropped a '\r'
}

bool MvLogReader::read_line() {
  if (eof_) return false;
  if (!std::getline(*in_, line_)) {
    eof_ = true;
    if (in_->bad()) throw IoError(fmt::format("{}: read error", name_));
    return false;
  }
  ++line_no_;
  if (!line_.empty() && line_.back() == '\r') line_.pop_back();
  return true;
}

bool MvLogReader::next(MotionField& out) {
  bool started = false;
  std::int64_t frame = 0;
  while (true) {
    if (!have_pending_) {
      if (!read_line()) return started;
      if (line_.empty() || line_.front() == '#') continue;
      have_pending_ = true;
    }
    LineParser p(name_, line_no_, v2_ ? kMaxColumns : kMaxColumns - 2);
    p.split(line_);
    const auto f = p.integer<std::int64_t>(kFrame, 0, std::numeric_limits<std::int64_t>::max());
    if (started && f != frame) return true;  // the pending line starts the next frame
    have_pending_ = false;
    const double t = p.real(kTime);
    const std::string_view type_text = p.field(kType);
    if (type_text.size() != 1 || (type_text != "I" && type_text != "P" && type_text != "B" && type_text != "?"))
      p.fail(kType, "one of I, P, B, ?");
    const PictureType type = picture_type_from_char(type_text[0]);
    // A size the analysis refuses is the log's fault: say so here, naming the line.
    const int fw = p.integer<int>(kFrameW, kMinFrameSidePx, kMaxFrameSidePx);
    const int fh = p.integer<int>(kFrameH, kMinFrameSidePx, kMaxFrameSidePx);
    const bool no_vector = p.field(kSource).empty();
    if (!started) {
      if (f <= last_frame_)
        p.fail(kFrame, fmt::format("a frame index greater than the previous frame's {}", last_frame_));
      if (t < 0.0) p.fail(kTime, "a time >= 0 s");
      // Equal times pass: a damaged stream can repeat a timestamp and the log keeps what the decoder gave.
      if (last_frame_ >= 0 && t < last_time_s_)
        p.fail(kTime, fmt::format("a time >= the previous frame's {} s (times never go backwards)", last_time_s_));
      out.reset(f, t, type, fw, fh);
      frame = f;
      last_frame_ = f;
      last_time_s_ = t;
      started = true;
    } else {
      if (t != out.time_s()) p.fail(kTime, fmt::format("the same time as the frame's first line ({})", out.time_s()));
      if (type != out.type()) p.fail(kType, fmt::format("the same type as the frame's first line ({})", to_char(out.type())));
      if (fw != out.width_px()) p.fail(kFrameW, fmt::format("the frame's width {}", out.width_px()));
      if (fh != out.height_px()) p.fail(kFrameH, fmt::format("the frame's height {}", out.height_px()));
      if (no_vector) p.fail(kSource, "a vector (an empty-vector line must be its frame's only line)");
    }
    if (no_vector) {
      if (v2_ && (!p.field(kCentroidX).empty() || !p.field(kCentroidY).empty()))
        p.fail(p.field(kCentroidX).empty() ? kCentroidY : kCentroidX, "an empty field, as 'source' is empty");
      for (std::size_t c = kSource; c <= kSrcY; ++c)
        if (!p.field(static_cast<Col>(c)).empty()) p.fail(static_cast<Col>(c), "an empty field, as 'source' is empty");
      // An empty-vector line is a whole frame.
      return true;
    }
    {
      BlockVector v;
      v.source = p.integer<std::int32_t>(kSource, std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::max());
      v.w = p.integer<std::uint8_t>(kW, 0, 255);
      v.h = p.integer<std::uint8_t>(kH, 0, 255);
      v.dst_x = p.integer<std::int16_t>(kDstX, -32768, 32767);
      v.dst_y = p.integer<std::int16_t>(kDstY, -32768, 32767);
      v.motion_x = p.integer<std::int32_t>(kMotionX, std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::max());
      v.motion_y = p.integer<std::int32_t>(kMotionY, std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::max());
      v.motion_scale = p.integer<std::uint16_t>(kScale, 1, 65535);
      v.src_x = p.integer<std::int16_t>(kSrcX, -32768, 32767);
      v.src_y = p.integer<std::int16_t>(kSrcY, -32768, 32767);
      out.add(v);
      if (v2_) {
        const bool none = p.field(kCentroidX).empty() && p.field(kCentroidY).empty();
        // A frame has centroids on every vector line or on none.
        if (out.size() == 1) {
          centroid_frame_ = !none;
        } else if (none == centroid_frame_) {
          p.fail(kCentroidX, centroid_frame_ ? "a centroid, as the frame's first line has one" : "an empty field, as the frame's first line has none");
        }
        if (!none) {
          const double dx = p.real(kCentroidX), dy = p.real(kCentroidY);
          if (std::abs(dx) > 4096.0) p.fail(kCentroidX, "an offset within the block");
          if (std::abs(dy) > 4096.0) p.fail(kCentroidY, "an offset within the block");
          out.mutable_centroids().push_back(BlockOffset{static_cast<float>(dx), static_cast<float>(dy)});
        }
      }
    }
  }
}

}  // namespace mvnav
