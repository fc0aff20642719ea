#include "mvnav/vector_refine.hpp"

#include "block_sad.hpp"
#include "lk_block_sums.hpp"
#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace mvnav {

namespace {

constexpr int kRefinedScale = 4096;  // 1/4096 px: far below what any match resolves

/// std::lround's result (halves away from zero) without its library call (every LK step rounds
/// twice): v - trunc(v) is exact, so the same integer.
long round_half_away(double v) noexcept {
  if (!(std::abs(v) < 1e15)) return std::lround(v);
  const auto t = static_cast<long>(v);  // truncates
  const double f = v - static_cast<double>(t);
  return f >= 0.5 ? t + 1 : f <= -0.5 ? t - 1 : t;
}

/// A block's pixel rectangle in its picture (w x h around the centre dst).
struct Rect {
  int x0 = 0, y0 = 0, w = 0, h = 0;
};

Rect block_rect(const BlockVector& v) {
  return {v.dst_x - v.w / 2, v.dst_y - v.h / 2, v.w, v.h};
}

std::uint32_t block_sad(const ImageView& cur, const ImageView& ref, const Rect& r, int ox, int oy) noexcept {
  return detail::block_sad(cur, ref, r.x0, r.y0, r.w, r.h, ox, oy);
}

using Weights = detail::LkWeights;

/// One row of a block's Lucas-Kanade sums at a sub-pixel position: the reference sampled
/// bilinearly (rows q0, q1) in 1/16 grey levels, its difference e from the block (iv, 1/16),
/// and sum gx*e, gy*e, e*e. The portable path of the few blocks whose 16-px window leaves the
/// picture (lk_block_sums.hpp has the SIMD one): the same integer arithmetic, the same sums.
void lk_row_sums(const std::uint8_t* q0, const std::uint8_t* q1, const std::int16_t* gx, const std::int16_t* gy,
                 const std::int16_t* iv, int w, Weights k, std::int32_t& bx_out, std::int32_t& by_out,
                 std::int32_t& e2_out) {
  std::int32_t bx = 0, by = 0, e2 = 0;
  for (int x = 0; x < w; ++x) {
    const std::int32_t h0 = (128 - k.fx) * q0[x] + k.fx * q0[x + 1], h1 = (128 - k.fx) * q1[x] + k.fx * q1[x + 1];
    const std::int32_t e = (((128 - k.fy) * h0 + k.fy * h1 + 512) >> 10) - iv[x];
    bx += gx[x] * e, by += gy[x] * e, e2 += e * e;
  }
  bx_out = bx, by_out = by, e2_out = e2;
}

// The preparation loop, on x86-64 also built for AVX2 (chosen at load time).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define MVNAV_AVX2_CLONE __attribute__((target_clones("avx2", "default")))
#else
#define MVNAV_AVX2_CLONE
#endif

using BlockMoments = detail::LkMoments;

/// One row of a block: twice the gradients, the grey levels in 1/16, and the sums of their
/// products.
MVNAV_AVX2_CLONE void lk_prepare_row(
    const std::uint8_t* __restrict row, std::ptrdiff_t st, int w, std::int16_t* __restrict gx,
    std::int16_t* __restrict gy, std::int16_t* __restrict iv, BlockMoments& m) {
  std::int32_t hxx = 0, hxy = 0, hyy = 0, s = 0, s2 = 0;
  for (int x = 0; x < w; ++x) {
    const std::int32_t ax = row[x + 1] - row[x - 1], ay = row[x + st] - row[x - st], v = row[x];
    gx[x] = static_cast<std::int16_t>(ax);
    gy[x] = static_cast<std::int16_t>(ay);
    iv[x] = static_cast<std::int16_t>(v << 4);
    hxx += ax * ax, hxy += ax * ay, hyy += ay * ay, s += v, s2 += v * v;
  }
  m.hxx += hxx, m.hxy += hxy, m.hyy += hyy, m.s += s, m.s2 += s2;
}

/// Lucas-Kanade on one block: prepare() takes the current block's gradients once, refine()
/// starts from `d` (px, current -> reference) and takes Gauss-Newton steps on
/// sum (R(x + d) - I(x))^2 with those gradients (R(x + d) ~ I(x) near the solution).
/// Bilinear samples in 8-bit fixed point and integer sums, row by row, so the inner loops
/// vectorise; samples that leave the reference picture are skipped (a slower loop).
class BlockLk {
 public:
  static constexpr double kNoise2 = 4.0;  // grey levels^2: what coding noise alone leaves

  /// False when the block carries too little texture (RefineParams::min_texture).
  bool prepare(const ImageView& cur, const Rect& r, const RefineParams& p) {
    const int W = cur.width_px, H = cur.height_px;
    xa_ = std::max(r.x0, 1), ya_ = std::max(r.y0, 1);
    w_ = std::min(r.x0 + r.w, W - 1) - xa_, h_ = std::min(r.y0 + r.h, H - 1) - ya_;
    if (w_ <= 0 || h_ <= 0) return false;
    n_ = static_cast<std::size_t>(w_ * h_);
    // A block up to 16 px wide is taken in a 16-px window inside the picture (the block's
    // columns in its lanes): whole-block SIMD sums, at the edges too.
    wx_ = W >= 18 ? std::clamp(xa_, 1, W - 17) : 0;
    lanes_ = detail::LkLanes{xa_ - wx_, w_};
    wide_ = W >= 18 && lanes_.lead >= 0 && lanes_.lead + w_ <= 16;
    row_ = wide_ ? 16 : w_, off_ = wide_ ? lanes_.lead : 0;
    const std::size_t stored = static_cast<std::size_t>(row_ * h_);
    if (gx_.size() < stored) gx_.resize(stored), gy_.resize(stored), iv_.resize(stored);
    BlockMoments m;
    const std::ptrdiff_t st = cur.stride[0];
    if (wide_) {
      detail::lk_prepare16(cur.data[0] + static_cast<std::ptrdiff_t>(ya_) * st + wx_, st, h_, lanes_, gx_.data(),
                           gy_.data(), iv_.data(), m, avx2_);
    } else {
      for (int y = 0; y < h_; ++y) {
        const std::uint8_t* row = cur.data[0] + static_cast<std::ptrdiff_t>(ya_ + y) * st + xa_;
        const std::ptrdiff_t o = static_cast<std::ptrdiff_t>(y) * w_;
        lk_prepare_row(row, st, w_, gx_.data() + o, gy_.data() + o, iv_.data() + o, m);
      }
    }
    const std::int32_t hxx = m.hxx, hxy = m.hxy, hyy = m.hyy, s = m.s, s2 = m.s2;
    const double n = static_cast<double>(n_);
    hxx_ = static_cast<double>(hxx) / 4.0, hxy_ = static_cast<double>(hxy) / 4.0, hyy_ = static_cast<double>(hyy) / 4.0;
    variance_ = std::max(0.0, static_cast<double>(s2) / n - (static_cast<double>(s) / n) * (static_cast<double>(s) / n));
    return (hxx_ + hyy_) / n >= p.min_texture;
  }

  /// Refines (dx, dy); false when the steps do not settle within max_correction_px or the
  /// result does not explain the block (RefineParams::max_residual_share).
  bool refine(const ImageView& ref, const RefineParams& p, double& dx, double& dy) const {
    // A little damping: along an edge (aperture problem) the step moves only across it.
    const double lambda = 1e-3 * (hxx_ + hyy_);
    const double a = hxx_ + lambda, b = hxy_, c = hyy_ + lambda;
    const double det = a * c - b * b;
    if (!(det > 0.0)) return false;
    const double x0 = dx, y0 = dy;
    Sums sums;
    for (int it = 0; it < p.iterations; ++it) {
      if (!evaluate(ref, dx, dy, sums)) return false;  // most of the block left the reference
      // R(x + d + delta) ~ R(x + d) + grad . delta = I(x)  ->  H delta = -sum grad e
      // (sums in 1/16 grey levels times twice the gradient: / 32)
      const double bx = static_cast<double>(sums.bx) / 32.0, by = static_cast<double>(sums.by) / 32.0;
      const double sx = -(c * bx - b * by) / det, sy = -(a * by - b * bx) / det;
      dx += sx, dy += sy;
      const double cx = dx - x0, cy = dy - y0;
      if (!(cx * cx + cy * cy <= p.max_correction_px * p.max_correction_px)) return false;
      if (sx * sx + sy * sy < p.converged_px * p.converged_px) break;
    }
    // A wrong seed also settles somewhere on fine texture: accept only a position where the
    // reference explains most of the block. The last step's start stands for its end (one
    // evaluation less per block; the step is a fraction of a pixel by then).
    return residual_ok(sums, p);
  }

 private:
  struct Sums {
    std::int64_t bx = 0, by = 0, e2 = 0;
    std::size_t used = 0;
  };

  [[nodiscard]] bool residual_ok(const Sums& sums, const RefineParams& p) const {
    const double r2 = static_cast<double>(sums.e2) / 256.0 / static_cast<double>(sums.used);
    return r2 <= p.max_residual_share * variance_ + kNoise2;
  }

  /// Residual sums at displacement (dx, dy); false when fewer than half the pixels sample R.
  bool evaluate(const ImageView& ref, double dx, double dy, Sums& out) const {
    const double fxd = std::floor(dx), fyd = std::floor(dy);
    const int ix = static_cast<int>(fxd), iy = static_cast<int>(fyd);
    const Weights k{static_cast<int>(round_half_away((dx - fxd) * 128.0)), static_cast<int>(round_half_away((dy - fyd) * 128.0))};
    const std::ptrdiff_t rs = ref.stride[0];
    out = Sums{};
    const int sx0 = xa_ + ix, sy0 = ya_ + iy;
    const bool inside = sx0 >= 0 && sy0 >= 0 && sx0 + w_ + 1 <= ref.width_px && sy0 + h_ + 1 <= ref.height_px;
    if (const int wsx = wx_ + ix; wide_ && wsx >= 0 && sy0 >= 0 && wsx + 17 <= ref.width_px && sy0 + h_ + 1 <= ref.height_px) {
      const detail::LkSums t = detail::lk_evaluate16(ref.data[0] + static_cast<std::ptrdiff_t>(sy0) * rs + wsx, rs, h_,
                                                     lanes_, gx_.data(), gy_.data(), iv_.data(), k, avx2_);
      out.bx = t.bx, out.by = t.by, out.e2 = t.e2, out.used = n_;
      return true;
    }
    if (wide_) return evaluate_over_border(ref, ix, sy0, sx0, k, out);
    for (int y = 0; y < h_; ++y) {
      const int sy = sy0 + y;
      if (!inside && (sy < 0 || sy + 1 >= ref.height_px)) continue;
      const std::uint8_t* q0 = ref.data[0] + static_cast<std::ptrdiff_t>(sy) * rs + sx0;
      const std::uint8_t* q1 = q0 + rs;
      const std::ptrdiff_t o = static_cast<std::ptrdiff_t>(y) * row_ + off_;
      const std::int16_t* gx = gx_.data() + o;
      const std::int16_t* gy = gy_.data() + o;
      const std::int16_t* iv = iv_.data() + o;
      std::int32_t bx = 0, by = 0, e2 = 0;  // per row: |e| < 4096, |g| < 512, 16 px wide
      if (inside) {
        lk_row_sums(q0, q1, gx, gy, iv, w_, k, bx, by, e2);
        out.used += static_cast<std::size_t>(w_);
      } else {
        for (int x = 0; x < w_; ++x) {
          if (sx0 + x < 0 || sx0 + x + 1 >= ref.width_px) continue;
          std::int32_t rx = 0, ry = 0, re2 = 0;
          lk_row_sums(q0 + x, q1 + x, gx + x, gy + x, iv + x, 1, k, rx, ry, re2);
          bx += rx, by += ry, e2 += re2;
          ++out.used;
        }
      }
      out.bx += bx, out.by += by, out.e2 += e2;
    }
    return out.used * 2 >= n_;
  }

  /// A window that reaches over the reference's border (a block moving out of view): the rows
  /// and columns whose samples lie inside, through the SIMD sums on a copy of the window (the
  /// rest masked off). The same sums as the loop below.
  bool evaluate_over_border(const ImageView& ref, int ix, int sy0, int sx0, Weights k, Sums& out) const {
    const int y_lo = std::max(0, -sy0), y_hi = std::min(h_, ref.height_px - 1 - sy0);
    const int x_lo = std::max(0, -sx0), x_hi = std::min(w_, ref.width_px - 1 - sx0);
    out = Sums{};
    if (y_hi <= y_lo || x_hi <= x_lo) return false;
    const int wsx = wx_ + ix;
    std::array<std::uint8_t, kWindowStride*(16 + 1)> window{};
    for (int y = y_lo; y <= y_hi; ++y) {
      const std::uint8_t* row =
          ref.data[0] + static_cast<std::ptrdiff_t>(std::clamp(sy0 + y, 0, ref.height_px - 1)) * ref.stride[0];
      std::uint8_t* to = window.data() + static_cast<std::ptrdiff_t>(y - y_lo) * kWindowStride;
      for (int j = 0; j <= 16; ++j) to[j] = row[std::clamp(wsx + j, 0, ref.width_px - 1)];
    }
    const detail::LkLanes lanes{lanes_.lead + x_lo, x_hi - x_lo};
    const std::ptrdiff_t o = static_cast<std::ptrdiff_t>(y_lo) * 16;
    const detail::LkSums t = detail::lk_evaluate16(window.data(), kWindowStride, y_hi - y_lo, lanes, gx_.data() + o,
                                                   gy_.data() + o, iv_.data() + o, k, avx2_);
    out.bx = t.bx, out.by = t.by, out.e2 = t.e2;
    out.used = static_cast<std::size_t>((y_hi - y_lo) * (x_hi - x_lo));
    return out.used * 2 >= n_;
  }

  static constexpr int kWindowStride = 32;  // the SIMD sums read 17 columns, in 16-byte loads
  std::vector<std::int16_t> gx_, gy_, iv_;
  bool avx2_ = detail::cpu_has_avx2();
  bool wide_ = false;         // stored 16 a row in the window at wx_ (else w_ a row)
  detail::LkLanes lanes_;
  int wx_ = 0, row_ = 0, off_ = 0;
  int xa_ = 0, ya_ = 0, w_ = 0, h_ = 0;
  std::size_t n_ = 0;
  double hxx_ = 0, hxy_ = 0, hyy_ = 0, variance_ = 0;
};

void check_picture(const ImageView& img, const MotionField& f, const char* what) {
  if (img.data[0] == nullptr || img.width_px != f.width_px() || img.height_px != f.height_px())
    throw ConfigError(fmt::format("refine_field: the {} picture is {}x{}, the field {}x{} (frame {})", what,
                                  img.width_px, img.height_px, f.width_px(), f.height_px(), f.frame_index()));
}

/// `v` with its motion divided by `d` frames, exactly where the sub-pel scale allows.
BlockVector divided(BlockVector v, int d) {
  if (d == 1) return v;
  const int scale = v.motion_scale == 0 ? 1 : v.motion_scale;
  if (static_cast<long>(scale) * d <= std::numeric_limits<std::uint16_t>::max()) {
    v.motion_scale = static_cast<std::uint16_t>(scale * d);
  } else {
    v.motion_x = static_cast<std::int32_t>(std::lround(double(v.motion_x) * kRefinedScale / (double(scale) * d)));
    v.motion_y = static_cast<std::int32_t>(std::lround(double(v.motion_y) * kRefinedScale / (double(scale) * d)));
    v.motion_scale = kRefinedScale;
  }
  return v;
}

void start_output(const MotionField& raw, MotionField& out) {
  out.reset(raw.frame_index(), raw.time_s(), raw.type(), raw.width_px(), raw.height_px());
  out.reserve(raw.size());
}

void push(const MotionField& raw, std::size_t i, const BlockVector& v, MotionField& out) {
  out.add(v);
  if (raw.has_centroids()) out.mutable_centroids().push_back(i < raw.size() ? raw.centroids()[i] : BlockOffset{});
}

}  // namespace

void RefineParams::validate() const {
  if (iterations < 0 || iterations > 10)
    throw ConfigError(fmt::format("RefineParams::iterations {}: expected 0..10", iterations));
  if (key_iterations < 0 || key_iterations > 10)
    throw ConfigError(fmt::format("RefineParams::key_iterations {}: expected 0..10", key_iterations));
  if (!(converged_px >= 0.0 && converged_px <= 1.0))
    throw ConfigError(fmt::format("RefineParams::converged_px {}: expected [0, 1] px", converged_px));
  if (!(max_correction_px > 0.0 && max_correction_px <= 16.0))
    throw ConfigError(fmt::format("RefineParams::max_correction_px {}: expected (0, 16] px", max_correction_px));
  if (!(min_texture >= 0.0 && std::isfinite(min_texture)))
    throw ConfigError(fmt::format("RefineParams::min_texture {}: expected >= 0", min_texture));
  if (!(max_residual_share > 0.0 && max_residual_share <= 1.0))
    throw ConfigError(fmt::format("RefineParams::max_residual_share {}: expected (0, 1]", max_residual_share));
  if (!(match_sad_per_px >= 0.0 && std::isfinite(match_sad_per_px)))
    throw ConfigError(fmt::format("RefineParams::match_sad_per_px {}: expected >= 0", match_sad_per_px));
  if (rescue_radius_px < 0 || rescue_radius_px > 32)
    throw ConfigError(fmt::format("RefineParams::rescue_radius_px {}: expected 0..32", rescue_radius_px));
  if (unmeasured_kept_below < 0)
    throw ConfigError(fmt::format("RefineParams::unmeasured_kept_below {}: expected >= 0", unmeasured_kept_below));
  if (!(min_measured_share >= 0.0 && min_measured_share <= 1.0))
    throw ConfigError(fmt::format("RefineParams::min_measured_share {}: expected [0, 1]", min_measured_share));
  if (block_stride < 1 || block_stride > 4)
    throw ConfigError(fmt::format("RefineParams::block_stride {}: expected 1..4", block_stride));
  if (search_radius_px < 0 || search_radius_px > 128)
    throw ConfigError(fmt::format("RefineParams::search_radius_px {}: expected 0..128", search_radius_px));
  if (!(switch_ratio > 0.0 && switch_ratio <= 1.0))
    throw ConfigError(fmt::format("RefineParams::switch_ratio {}: expected (0, 1]", switch_ratio));
}

int RefineStats::typical_distance() const noexcept {
  int best = 0;
  for (int d = 1; d <= kMaxDistance; ++d)
    if (by_distance[static_cast<std::size_t>(d)] > by_distance[static_cast<std::size_t>(best)]) best = d;
  return by_distance[static_cast<std::size_t>(best)] > 0 ? best : 0;
}

int ReferenceTracker::past_distance(const MotionField& field) const noexcept {
  if (last_anchor_ < 0 || field.frame_index() <= last_anchor_) return 1;
  return static_cast<int>(std::min<std::int64_t>(field.frame_index() - last_anchor_, RefineStats::kMaxDistance));
}

void ReferenceTracker::observe(const MotionField& field) noexcept {
  // An unknown type (a log of another tool) counts as an anchor: one frame of motion, as before.
  if (field.type() != PictureType::kB) last_anchor_ = field.frame_index();
}

RefineStats normalise_field(const MotionField& raw, int distance_frames, MotionField& out) {
  if (distance_frames < 1 || distance_frames > RefineStats::kMaxDistance)
    throw ConfigError(fmt::format("normalise_field: distance {} frames: expected 1..{}", distance_frames,
                                  RefineStats::kMaxDistance));
  RefineStats st;
  st.vectors_in = static_cast<int>(raw.size());
  start_output(raw, out);
  const auto vs = raw.vectors();
  for (std::size_t i = 0; i < vs.size(); ++i) {
    if (vs[i].direction() == RefDirection::kFuture) {
      ++st.future_dropped;
      continue;
    }
    push(raw, i, divided(vs[i], distance_frames), out);
    ++st.used;
    ++st.by_distance[static_cast<std::size_t>(distance_frames)];
  }
  return st;
}

namespace {

/// The previous frame's motion per macroblock cell (mean of its vectors), px.
class CellFlow {
 public:
  void assign(const MotionField& f) {
    cols_ = f.mb_cols();
    rows_ = f.mb_rows();
    sum_.assign(static_cast<std::size_t>(cols_ * rows_), Eigen::Vector2d::Zero());
    n_.assign(sum_.size(), 0);
    for (const BlockVector& v : f.vectors()) {
      const std::size_t c = cell(v.dst_x, v.dst_y);
      sum_[c] += v.motion_px();
      ++n_[c];
    }
    for (std::size_t c = 0; c < sum_.size(); ++c)
      if (n_[c] > 0) sum_[c] /= n_[c], n_[c] = 1;
    // Cells without a vector take the nearest filled cell of their row (in perspective the
    // floor's motion changes mostly from row to row), so coverage does not erode from frame
    // to frame where blocks are measured from this flow alone.
    for (int y = 0; y < rows_; ++y)
      for (int x = 0; x < cols_; ++x) {
        const std::size_t c = static_cast<std::size_t>(y * cols_ + x);
        if (n_[c] != 0) continue;
        for (int r = 1; r < cols_; ++r) {
          const int xl = x - r, xr = x + r;
          const std::size_t cl = static_cast<std::size_t>(y * cols_ + xl), cr = static_cast<std::size_t>(y * cols_ + xr);
          if (xl >= 0 && n_[cl] == 1) { sum_[c] = sum_[cl]; n_[c] = 2; break; }
          if (xr < cols_ && n_[cr] == 1) { sum_[c] = sum_[cr]; n_[c] = 2; break; }
        }
      }
  }
  /// Every cell of macroblock row r takes row_motion[r].
  void assign_rows(int cols, const std::vector<Eigen::Vector2d>& row_motion) {
    cols_ = cols;
    rows_ = static_cast<int>(row_motion.size());
    sum_.clear();
    for (const Eigen::Vector2d& m : row_motion) sum_.insert(sum_.end(), static_cast<std::size_t>(cols), m);
    n_.assign(sum_.size(), 1);
  }
  [[nodiscard]] bool get(int x, int y, Eigen::Vector2d& m) const {
    if (cols_ == 0) return false;
    const std::size_t c = cell(x, y);
    if (n_[c] == 0) return false;
    m = sum_[c];
    return true;
  }
  [[nodiscard]] std::size_t cell(int x, int y) const noexcept {
    const int cx = std::clamp(x / 16, 0, cols_ - 1), cy = std::clamp(y / 16, 0, rows_ - 1);
    return static_cast<std::size_t>(cy * cols_ + cx);
  }

 private:
  int cols_ = 0, rows_ = 0;
  std::vector<Eigen::Vector2d> sum_;
  std::vector<int> n_;
};

std::size_t flow_cell(const MotionField& f, int x, int y) {
  const int cx = std::clamp(x / 16, 0, f.mb_cols() - 1), cy = std::clamp(y / 16, 0, f.mb_rows() - 1);
  return static_cast<std::size_t>(cy * f.mb_cols() + cx);
}

/// Macroblock cells whose centre lies at or below row top_v_px.
int area_cells(const MotionField& f, int top_v_px) {
  int n = 0;
  for (int row = 0; row < f.mb_rows(); ++row)
    if (row * 16 + std::min(16, f.height_px() - row * 16) / 2 >= top_v_px) n += f.mb_cols();
  return n;
}

std::int32_t to_fixed(double px) { return static_cast<std::int32_t>(round_half_away(px * kRefinedScale)); }

/// The share of block r moved by (dx, dy) that lies inside a w x h picture.
double overlap_share(const Rect& r, double dx, double dy, int w, int h) {
  const double x0 = std::max(0.0, r.x0 + dx), x1 = std::min<double>(w, r.x0 + dx + r.w);
  const double y0 = std::max(0.0, r.y0 + dy), y1 = std::min<double>(h, r.y0 + dy + r.h);
  return x1 <= x0 || y1 <= y0 ? 0.0 : (x1 - x0) * (y1 - y0) / (double(r.w) * r.h);
}

using detail::band_mad;
using detail::Quarter;

/// Each macroblock row's motion (current -> previous picture, px, to about 2 px) from a
/// search of quarter-resolution pictures: the whole floor area within radius_px, then each
/// row's band of three macroblock rows within 16 px of that. Empty when nothing overlaps.
std::vector<Eigen::Vector2d> coarse_row_shifts(const ImageView& current, const ImageView& prev, int top_v_px,
                                               int radius_px) {
  const Quarter cur(current), ref(prev);
  const int rows = (current.height_px + 15) / 16;
  const int top = std::clamp(top_v_px / 4, 0, std::max(0, cur.h - 1));
  auto best_in = [&](int y0, int y1, int cx, int cy, int rx, int ry, Eigen::Vector2i& best) {
    double bm = std::numeric_limits<double>::infinity();
    for (int dy = cy - ry; dy <= cy + ry; ++dy)
      for (int dx = cx - rx; dx <= cx + rx; ++dx)
        if (const double m = band_mad(cur, ref, y0, y1, dx, dy); m < bm) bm = m, best = {dx, dy};
    return std::isfinite(bm);
  };
  Eigen::Vector2i global = Eigen::Vector2i::Zero();
  const int r = std::max(1, radius_px / 4);
  if (cur.h - top < 2 || !best_in(top, cur.h, 0, 0, r, r * 3 / 4, global)) return {};
  std::vector<Eigen::Vector2d> out(static_cast<std::size_t>(rows), 4.0 * global.cast<double>());
  for (int row = 0; row < rows; ++row) {
    const int y0 = std::clamp(4 * row - 4, top, cur.h), y1 = std::clamp(4 * row + 8, top, cur.h);
    Eigen::Vector2i b = Eigen::Vector2i::Zero();
    if (y1 - y0 >= 4 && best_in(y0, y1, global.x(), global.y(), 4, 4, b)) out[static_cast<std::size_t>(row)] = 4.0 * b.cast<double>();
  }
  return out;
}

using PicturesByDistance = std::array<const ImageView*, RefineStats::kMaxDistance + 1>;

/// One measuring pass over the field: every past vector from the better of its decoded
/// motion and the seed flow, then the blocks without a vector from the seed flow alone.
/// snap_px > 0: the seed flow is coarse, each block first finds its best whole pixel within it.
class RefinePass {
 public:
  RefinePass(const MotionField& raw, const ImageView& current, const PicturesByDistance& by_d, int guess_distance,
             const RefineParams& params, MotionField& out, int top_v_px, const CellFlow& flow, int snap_px)
      : raw_(raw), current_(current), by_d_(by_d), prev_(by_d[1]), guess_(guess_distance), params_(params),
        out_(out), top_(top_v_px), flow_(flow), snap_(snap_px),
        covered_(static_cast<std::size_t>(raw.mb_cols() * raw.mb_rows()), 0) {
    st_.vectors_in = static_cast<int>(raw.size());
    start_output(raw, out);
    kept_.reset(raw.frame_index(), raw.time_s(), raw.type(), raw.width_px(), raw.height_px());
  }

  RefineStats run() {
    merge_partitions();
    for (const auto& [v, i] : blocks_) decoded_vector(v, i);
    if (prev_ != nullptr) uncovered_blocks();
    finish_kept();
    return st_;
  }

 private:
  static constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

  static Eigen::Vector2i pel(const Eigen::Vector2d& m) {
    return {static_cast<int>(std::floor(m.x() + 0.5)), static_cast<int>(std::floor(m.y() + 0.5))};
  }
  [[nodiscard]] std::uint32_t sad_at(const Rect& r, const Eigen::Vector2d& m) const {
    const Eigen::Vector2i p = pel(m);
    return block_sad(current_, *prev_, r, p.x(), p.y());
  }
  /// The best whole pixel within `radius` px of `centre`, stepping `step` px.
  Eigen::Vector2i best_pixel(const Rect& r, Eigen::Vector2i centre, int radius, int step, std::uint32_t& best) const {
    Eigen::Vector2i at = centre;
    for (int oy = -radius; oy <= radius; oy += step)
      for (int ox = -radius; ox <= radius; ox += step)
        if (const std::uint32_t sd = block_sad(current_, *prev_, r, centre.x() + ox, centre.y() + oy); sd < best)
          best = sd, at = {centre.x() + ox, centre.y() + oy};
    return at;
  }

  /// In the pass from the whole-picture search, where neither seed holds: a SAD search around
  /// the better one (2 px grid, then the whole pixels around its best), then LK from there. Not
  /// in the first pass: there it cost more SADs than everything else for a handful of blocks.
  bool rescue(const Rect& r, const Eigen::Vector2d& centre, double& dx, double& dy) {
    std::uint32_t best = kNone;
    const Eigen::Vector2i grid = best_pixel(r, pel(centre), params_.rescue_radius_px, 2, best);
    const Eigen::Vector2i b = best_pixel(r, grid, 1, 1, best);
    dx = b.x(), dy = b.y();
    return lk_.refine(*prev_, params_, dx, dy);
  }

  /// The rescue costs ~300 SADs a block: in a pass where it seldom finds a match (pictures
  /// that match nowhere, as low-rate B-frames), it stops after a few tries.
  [[nodiscard]] bool rescue_worthwhile() const noexcept {
    return rescue_tries_ < kRescueProbe || rescue_hits_ * 8 >= rescue_tries_;
  }

  struct Measured {
    bool ok = false, from_b = false, rescued = false;
    double dx = 0.0, dy = 0.0;
  };

  /// LK from the seeds in order of how well the block matches there; the rescue search when
  /// both fail; the prediction where both it and the decoded vector lead to matches.
  Measured lk_from_seeds(const Rect& r, const Eigen::Vector2d* seed_a, const Eigen::Vector2d* seed_b,
                         std::uint32_t sad_a, std::uint32_t sad_b) {
    Measured m;
    const Eigen::Vector2d* seeds[2] = {seed_a, seed_b};
    if (sad_b < sad_a) std::swap(seeds[0], seeds[1]);
    if (params_.iterations > 0 && lk_.prepare(current_, r, params_)) {
      ++st_.textured;
      for (const Eigen::Vector2d* sd : seeds) {
        if (sd == nullptr) continue;
        m.dx = sd->x(), m.dy = sd->y();
        if ((m.ok = lk_.refine(*prev_, params_, m.dx, m.dy))) {
          m.from_b = sd == seed_b;
          break;
        }
      }
      if (!m.ok && params_.rescue_radius_px > 0 && snap_ > 0 && rescue_worthwhile()) {
        m.rescued = m.ok = rescue(r, *seeds[0], m.dx, m.dy);
        ++rescue_tries_;
        rescue_hits_ += m.ok ? 1 : 0;
      }
    }
    if (m.ok && !m.from_b && seed_b != nullptr && std::hypot(seed_b->x() - m.dx, seed_b->y() - m.dy) > 0.5) {
      // The decoded vector led to a match, but the predicted motion is elsewhere: where that
      // leads to a match too, it is taken. Two matches this far apart are a block copied
      // from a wrong place (an encoder that missed a fast turn keeps whole rows at a zero
      // vector) or a repeating texture; constant velocity is the better tie-breaker.
      double bx = seed_b->x(), by = seed_b->y();
      if (lk_.refine(*prev_, params_, bx, by) && std::hypot(bx - m.dx, by - m.dy) > 0.5)
        m.dx = bx, m.dy = by, m.from_b = true;
    }
    // A match mostly in the codec's border extension (smeared edge pixels) is not the motion.
    if (m.ok && overlap_share(r, m.dx, m.dy, current_.width_px, current_.height_px) < 0.75) m.ok = false;
    return m;
  }

  /// Measures one block's motion from the previous picture, from the better of two seeds;
  /// false when it is neither measured nor kept.
  bool measure(BlockVector o, const Eigen::Vector2d* seed_a, const Eigen::Vector2d* seed_b, std::size_t centroid_of,
               int d, std::uint32_t known_sad_a) {
    const Rect r = block_rect(o);
    Eigen::Vector2d snapped;
    if (seed_b != nullptr && snap_ > 0) {
      // A coarse seed (about 2 px): the best whole pixel near it first, where LK converges.
      // Every whole pixel, not a 2-px grid: that misses narrow minima (docs/decisions.md).
      std::uint32_t best = kNone;
      snapped = best_pixel(r, pel(*seed_b), snap_, 1, best).cast<double>();
      seed_b = &snapped;
    }
    const std::uint32_t sad_a = seed_a == nullptr ? kNone : known_sad_a != kNone ? known_sad_a : sad_at(r, *seed_a);
    // (with one seed its match only orders it first: not computed)
    const std::uint32_t sad_b = seed_b == nullptr                                   ? kNone
                                : seed_a == nullptr                                 ? 0
                                : pel(*seed_a) == pel(*seed_b)                      ? sad_a
                                                                                    : sad_at(r, *seed_b);
    const Measured m = lk_from_seeds(r, seed_a, seed_b, sad_a, sad_b);
    if (!m.ok) {
      // Unmeasured: the decoded vector stays when its block matches there, else it goes.
      if (seed_a == nullptr || static_cast<double>(sad_a) > params_.match_sad_per_px * r.w * r.h) return false;
    } else {
      o.motion_x = to_fixed(m.dx);
      o.motion_y = to_fixed(m.dy);
      o.motion_scale = kRefinedScale;
      ++st_.refined;
      if (m.from_b) ++st_.predicted;
      if (m.rescued) ++st_.rescued;
    }
    MotionField& to = m.ok ? out_ : kept_;
    if (!m.ok) kept_d_.push_back(d);
    ++st_.by_distance[static_cast<std::size_t>(d)];
    to.add(o);
    if (raw_.has_centroids())
      to.mutable_centroids().push_back(centroid_of < raw_.size() ? raw_.centroids()[centroid_of] : BlockOffset{});
    ++st_.used;
    return true;
  }

  /// The reference of a decoded vector: the structural guess when the block matches there
  /// (the usual case), else the recent picture it matches best at the vector's whole-pixel
  /// position; 0 when none is kept. `best_sad`: the match there.
  int reference_distance(const Rect& r, const Eigen::Vector2i& at, std::uint32_t& best_sad) const {
    int best = 0;
    best_sad = kNone;
    std::uint32_t guess_sad = kNone;
    if (by_d_[static_cast<std::size_t>(guess_)] != nullptr) {
      guess_sad = block_sad(current_, *by_d_[static_cast<std::size_t>(guess_)], r, at.x(), at.y());
      best = guess_, best_sad = guess_sad;
    }
    if (best != 0 && guess_sad <= params_.match_sad_per_px * r.w * r.h) return best;
    for (int d = 1; d <= RefineStats::kMaxDistance; ++d) {
      if (d == guess_ || by_d_[static_cast<std::size_t>(d)] == nullptr) continue;
      const std::uint32_t sad = block_sad(current_, *by_d_[static_cast<std::size_t>(d)], r, at.x(), at.y());
      if (static_cast<double>(sad) < params_.switch_ratio * static_cast<double>(best_sad)) best_sad = sad, best = d;
    }
    return best;
  }

  /// The decoded vectors to measure, each with its index in the raw field (raw_.size(): none).
  /// The partitions of a macroblock (H.264's 16x8, 8x16, 8x8) that moved alike are one 16x16
  /// block, measured once: each in its own 16-px window cost as much as a whole macroblock.
  /// Only past vectors that tile the macroblock exactly, within 1 px of each other.
  void merge_partitions() {
    const auto vs = raw_.vectors();
    blocks_.clear();
    blocks_.reserve(vs.size());
    if (!params_.merge_partitions || prev_ == nullptr) {  // (no pictures: nothing is measured)
      for (std::size_t i = 0; i < vs.size(); ++i) blocks_.emplace_back(vs[i], i);
      return;
    }
    const int cols = raw_.mb_cols();
    std::vector<MergeCell>& cells = merge_cells_;
    cells.assign(static_cast<std::size_t>(cols * raw_.mb_rows()), MergeCell{});
    auto partition = [&](const BlockVector& v) { return (v.w < 16 || v.h < 16) && v.direction() == RefDirection::kPast; };
    bool any = false;
    for (const BlockVector& v : vs) {
      if (!partition(v)) continue;
      MergeCell& c = cells[flow_cell(raw_, v.dst_x, v.dst_y)];
      const Eigen::Vector2d m = v.motion_px();
      if (c.area == 0) c.source = v.source, c.scale = v.motion_scale;
      c.alike = c.alike && c.source == v.source && c.scale == v.motion_scale;
      c.area += v.w * v.h;
      c.sx += std::int64_t{v.motion_x} * v.w * v.h, c.sy += std::int64_t{v.motion_y} * v.w * v.h;
      c.x0 = std::min(c.x0, m.x()), c.x1 = std::max(c.x1, m.x()), c.y0 = std::min(c.y0, m.y()), c.y1 = std::max(c.y1, m.y());
      any = true;
    }
    for (std::size_t i = 0; i < vs.size(); ++i) {
      const BlockVector& v = vs[i];
      if (!any || !partition(v)) {
        blocks_.emplace_back(v, i);
        continue;
      }
      const std::size_t ci = flow_cell(raw_, v.dst_x, v.dst_y);
      MergeCell& c = cells[ci];
      const int col = static_cast<int>(ci) % cols, row = static_cast<int>(ci) / cols;
      const bool whole = col * 16 + 16 <= raw_.width_px() && row * 16 + 16 <= raw_.height_px() && row * 16 + 8 >= top_;
      if (!(c.alike && c.area == 256 && whole && c.x1 - c.x0 <= 1.0 && c.y1 - c.y0 <= 1.0)) {
        blocks_.emplace_back(v, i);
        continue;
      }
      if (c.emitted) continue;
      c.emitted = true;
      BlockVector o = v;
      o.w = o.h = 16;
      o.dst_x = static_cast<std::int16_t>(col * 16 + 8), o.dst_y = static_cast<std::int16_t>(row * 16 + 8);
      o.motion_x = static_cast<std::int32_t>(std::lround(static_cast<double>(c.sx) / 256.0)),
      o.motion_y = static_cast<std::int32_t>(std::lround(static_cast<double>(c.sy) / 256.0));
      const Eigen::Vector2d ref = o.reference_px();
      o.src_x = static_cast<std::int16_t>(ref.x()), o.src_y = static_cast<std::int16_t>(ref.y());
      blocks_.emplace_back(o, raw_.size());
    }
  }

  void decoded_vector(const BlockVector& v, std::size_t i) {
    if (v.direction() == RefDirection::kFuture) {
      ++st_.future_dropped;
      return;
    }
    if (params_.block_stride > 1 && (v.dst_x / 16 + v.dst_y / 16) % params_.block_stride != 0) return;
    if (v.dst_y < top_ || prev_ == nullptr) {
      push(raw_, i, divided(v, guess_), out_);
      ++st_.used;
      ++st_.by_distance[static_cast<std::size_t>(guess_)];
      return;
    }
    const Eigen::Vector2d m = v.motion_px();
    std::uint32_t best_sad = kNone;
    const int best = reference_distance(block_rect(v), pel(m), best_sad);
    if (best == 0) {
      ++st_.no_reference;
      return;
    }
    const Eigen::Vector2d seed_a = m / best;
    Eigen::Vector2d seed_b;
    const bool has_b = flow_.get(v.dst_x, v.dst_y, seed_b);
    // (at distance 1 the match at the vector is the seed's: its SAD is known)
    if (measure(divided(v, best), &seed_a, has_b ? &seed_b : nullptr, i, best, best == 1 ? best_sad : kNone))
      covered_[flow_cell(raw_, v.dst_x, v.dst_y)] = 1;
  }

  /// Blocks without a usable vector: measured from the previous frame's motion alone.
  void uncovered_blocks() {
    for (int row = 0; row < raw_.mb_rows(); ++row)
      for (int col = 0; col < raw_.mb_cols(); ++col) {
        const std::size_t c = static_cast<std::size_t>(row * raw_.mb_cols() + col);
        if (covered_[c] || (params_.block_stride > 1 && (col + row) % params_.block_stride != 0)) continue;
        BlockVector o;
        o.w = static_cast<std::uint8_t>(std::min(16, raw_.width_px() - col * 16));
        o.h = static_cast<std::uint8_t>(std::min(16, raw_.height_px() - row * 16));
        o.dst_x = static_cast<std::int16_t>(col * 16 + o.w / 2);
        o.dst_y = static_cast<std::int16_t>(row * 16 + o.h / 2);
        if (o.dst_y < top_) continue;
        Eigen::Vector2d seed_b;
        if (!flow_.get(o.dst_x, o.dst_y, seed_b)) {
          // No seed at all: counted as textured (or not) so that the caller can tell a
          // field that could be measured from one that cannot.
          if (params_.iterations > 0 && lk_.prepare(current_, block_rect(o), params_)) ++st_.textured;
          continue;
        }
        (void)measure(o, nullptr, &seed_b, raw_.size(), 1, kNone);
      }
  }

  /// Where most textured blocks fail to match but enough do, the decoded vectors that failed
  /// are worse than none (low-rate B-frames: vectors of a motion the encoder missed). In a
  /// field that measures well they stay: flat blocks' vectors still count for the classifier.
  void finish_kept() {
    if (st_.refined >= params_.unmeasured_kept_below && st_.refined * 2 < st_.textured) {
      st_.used -= static_cast<int>(kept_.size());
      st_.unmeasured_dropped = static_cast<int>(kept_.size());
      for (const int d : kept_d_) --st_.by_distance[static_cast<std::size_t>(d)];
      return;
    }
    const bool centroids = raw_.has_centroids();
    for (std::size_t k = 0; k < kept_.size(); ++k) {
      out_.add(kept_.vectors()[k]);
      if (centroids) out_.mutable_centroids().push_back(kept_.centroids()[k]);
    }
  }

  const MotionField& raw_;
  const ImageView& current_;
  const PicturesByDistance& by_d_;
  const ImageView* prev_;
  int guess_;
  const RefineParams& params_;
  MotionField& out_;
  int top_;
  const CellFlow& flow_;
  int snap_;
  RefineStats st_;
  BlockLk lk_;
  MotionField kept_;         // decoded vectors not measured, but matching where they point
  std::vector<int> kept_d_;  // their reference distances
  std::vector<char> covered_;
  struct MergeCell {  // a macroblock's past partitions, for merge_partitions()
    int area = 0;
    std::int64_t sx = 0, sy = 0;  // area-weighted motion sums, 1/scale px
    double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;  // their motions' range, px
    std::int32_t source = 0;
    std::uint16_t scale = 0;
    bool alike = true, emitted = false;
  };
  std::vector<std::pair<BlockVector, std::size_t>> blocks_;  // what run() measures
  std::vector<MergeCell> merge_cells_;
  // Rescues tried before their hit rate counts: few hit where pictures match badly, and each
  // costs ~300 SADs (docs/decisions.md, 2026-12-22 (night)).
  static constexpr int kRescueProbe = 8;
  int rescue_tries_ = 0, rescue_hits_ = 0;
};

RefineStats refine_pass(const MotionField& raw, const ImageView& current, const PicturesByDistance& by_d,
                        int guess_distance, const RefineParams& params, MotionField& out, int top_v_px,
                        const CellFlow& flow, int snap_px) {
  return RefinePass(raw, current, by_d, guess_distance, params, out, top_v_px, flow, snap_px).run();
}

}  // namespace

RefineStats refine_field(const MotionField& raw, const ImageView& current, std::span<const PastPicture> past,
                         int guess_distance, const RefineParams& params, MotionField& out, int top_v_px,
                         const MotionField* previous_flow) {
  params.validate();
  check_picture(current, raw, "current");
  for (const PastPicture& pp : past) check_picture(pp.luma, raw, "past");
  guess_distance = std::clamp(guess_distance, 1, RefineStats::kMaxDistance);
  // The candidate pictures by distance (1..kMaxDistance frames back).
  PicturesByDistance by_d{};
  for (const PastPicture& pp : past) {
    const std::int64_t d = raw.frame_index() - pp.frame_index;
    if (d >= 1 && d <= RefineStats::kMaxDistance && by_d[static_cast<std::size_t>(d)] == nullptr)
      by_d[static_cast<std::size_t>(d)] = &pp.luma;
  }
  CellFlow flow;
  if (previous_flow != nullptr && previous_flow->width_px() == raw.width_px() &&
      previous_flow->height_px() == raw.height_px())
    flow.assign(*previous_flow);
  RefineStats st = refine_pass(raw, current, by_d, guess_distance, params, out, top_v_px, flow, 0);
  // Most textured blocks unmeasured: the motion is beyond both seeds' reach (it starts at
  // once, in an intra frame, or the encoder's vectors missed it). A coarse search of the
  // whole picture gives every row a seed, and the pass is run again from it.
  if (by_d[1] == nullptr || params.iterations == 0 || params.search_radius_px == 0 || st.refined * 2 >= st.textured)
    return st;
  const std::vector<Eigen::Vector2d> rows = coarse_row_shifts(current, *by_d[1], top_v_px, params.search_radius_px);
  if (rows.empty()) return st;
  CellFlow searched;
  searched.assign_rows(raw.mb_cols(), rows);
  MotionField again;
  RefineStats st2 = refine_pass(raw, current, by_d, guess_distance, params, again, top_v_px, searched, 3);
  st.search_tried = st2.search_tried = 1;
  if (st2.refined <= st.refined) return st;
  st2.searched = 1;
  out = std::move(again);
  return st2;
}

MotionNormaliser::MotionNormaliser(const RefineParams& params, int history_frames)
    : params_(params), history_(history_frames) {
  params_.validate();
  if (history_frames < 1 || history_frames > RefineStats::kMaxDistance)
    throw ConfigError(fmt::format("MotionNormaliser: history {} frames: expected 1..{}", history_frames,
                                  RefineStats::kMaxDistance));
}

namespace {

/// The floor point (robot frame, m) of every macroblock centre of the camera's frame, row by
/// row; `sees` 0 where the centre sees no floor. A camera's are fixed: computed once.
void cell_floor_points(const CameraModel& camera, std::vector<Eigen::Vector2d>& floor, std::vector<std::uint8_t>& sees) {
  const auto& s = camera.setup();
  const int cols = (s.width_px + 15) / 16, rows = (s.height_px + 15) / 16;
  floor.assign(static_cast<std::size_t>(cols * rows), Eigen::Vector2d::Zero());
  sees.assign(floor.size(), 0);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      if (const auto p = camera.floor_point_robot(Eigen::Vector2d(c * 16 + 8, r * 16 + 8))) {
        floor[static_cast<std::size_t>(r * cols + c)] = *p;
        sees[static_cast<std::size_t>(r * cols + c)] = 1;
      }
}

void predict_cells(const CameraModel& camera, const std::vector<Eigen::Vector2d>& floor,
                   const std::vector<std::uint8_t>& sees, const Pose2& step, std::int64_t frame_index, MotionField& out) {
  const auto& s = camera.setup();
  out.reset(frame_index, 0.0, PictureType::kP, s.width_px, s.height_px);
  const double cs = std::cos(step.yaw_rad), sn = std::sin(step.yaw_rad);  // step.transform(), once
  for (int r = 0; r < out.mb_rows(); ++r)
    for (int c = 0; c < out.mb_cols(); ++c) {
      const auto k = static_cast<std::size_t>(r * out.mb_cols() + c);
      if (sees[k] == 0) continue;
      const Eigen::Vector2d dst(c * 16 + 8, r * 16 + 8);
      const Eigen::Vector2d& p_cur = floor[k];
      const Eigen::Vector2d p_prev(step.x_m + cs * p_cur.x() - sn * p_cur.y(), step.y_m + sn * p_cur.x() + cs * p_cur.y());
      const auto ref = camera.project_robot({p_prev.x(), p_prev.y(), 0.0});
      if (!ref || ref->x() < 0 || ref->y() < 0 || ref->x() >= s.width_px || ref->y() >= s.height_px) continue;
      BlockVector v;
      v.dst_x = static_cast<std::int16_t>(dst.x());
      v.dst_y = static_cast<std::int16_t>(dst.y());
      v.motion_x = to_fixed(ref->x() - dst.x());
      v.motion_y = to_fixed(ref->y() - dst.y());
      v.motion_scale = kRefinedScale;
      out.add(v);
    }
}

}  // namespace

void predicted_flow(const CameraModel& camera, const Pose2& step, std::int64_t frame_index, MotionField& out) {
  std::vector<Eigen::Vector2d> floor;
  std::vector<std::uint8_t> sees;
  cell_floor_points(camera, floor, sees);
  predict_cells(camera, floor, sees, step, frame_index, out);
}

void MotionNormaliser::set_camera(const CameraSetup& setup) {
  camera_.emplace(setup);
  cell_floor_points(*camera_, cell_floor_m_, cell_sees_floor_);
}

bool MotionNormaliser::measure_back(int frames_back, const Pose2& predicted, MotionField& out, int top_v_px,
                                    bool whole_picture_search) {
  back_ = RefineStats{};
  if (!camera_ || ring_.empty() || frames_back < 1) return false;
  const auto& [index, current] = ring_.front();
  const GrayImage* key = nullptr;
  if (const auto k = static_cast<std::size_t>(frames_back); k < ring_.size() && index - ring_[k].first == frames_back)
    key = &ring_[k].second;
  else if (k >= ring_.size() && held_index_ >= 0 && index - held_index_ == frames_back &&
           held_.width_px == current.width_px && held_.height_px == current.height_px)
    key = &held_;
  if (key == nullptr || camera_->setup().width_px != current.width_px || camera_->setup().height_px != current.height_px)
    return false;
  MotionField raw(current.width_px, current.height_px);
  raw.reset(index, previous_.time_s(), PictureType::kP, current.width_px, current.height_px);
  predict_cells(*camera_, cell_floor_m_, cell_sees_floor_, predicted, index, predicted_);
  // The key picture stands in as the previous one: refine_field measures against distance 1.
  const std::array<PastPicture, 1> past = {PastPicture{index - 1, key->view()}};
  RefineParams p = params_;
  if (!whole_picture_search) p.search_radius_px = 0;
  p.iterations = std::max(p.iterations, p.key_iterations);
  back_ = refine_field(raw, current.view(), past, 1, p, out, top_v_px, &predicted_);
  return !out.empty();
}

bool MotionNormaliser::hold_key() {
  if (ring_.empty()) return false;
  held_index_ = ring_.front().first;
  held_.width_px = ring_.front().second.width_px;
  held_.height_px = ring_.front().second.height_px;
  held_.pixels.assign(ring_.front().second.pixels.begin(), ring_.front().second.pixels.end());
  return true;
}

const RefineStats& MotionNormaliser::process(const MotionField& raw, const GrayImage* picture, MotionField& out,
                                             int top_v_px, const Pose2* last_step, int block_stride) {
  const int guess = tracker_.past_distance(raw);
  tracker_.observe(raw);
  const bool usable = picture != nullptr && picture->width_px == raw.width_px() && picture->height_px == raw.height_px();
  if (!usable) {
    ring_.clear();
    held_index_ = -1;
    have_previous_ = false;
    last_ = normalise_field(raw, guess, out);
  } else {
    // Candidate references: the previous picture, the guess, and the distances this stream's
    // vectors used lately (2 % of them or more); every 32nd field all, to find a new pattern.
    // Otherwise each unmatched vector of a P-only stream tries all 16 pictures.
    const bool all = fields_ % 32 == 0;
    double recent_sum = 0;
    for (const double r : recent_) recent_sum += r;
    past_.clear();
    for (const auto& [index, img] : ring_) {
      const std::int64_t d = raw.frame_index() - index;
      if (all || d == 1 || d == guess || (d > 0 && d < static_cast<std::int64_t>(recent_.size()) &&
                                          recent_[static_cast<std::size_t>(d)] >= 0.02 * recent_sum))
        past_.push_back({index, img.view()});
    }
    const MotionField* seeds = have_previous_ ? &previous_ : nullptr;
    if (last_step != nullptr && camera_ && camera_->setup().width_px == raw.width_px() &&
        camera_->setup().height_px == raw.height_px()) {
      predict_cells(*camera_, cell_floor_m_, cell_sees_floor_, *last_step, raw.frame_index(), predicted_);
      seeds = &predicted_;
    }
    RefineParams p = params_;
    p.block_stride = block_stride;
    // B-frames only: an I/P field the search would have found is lost, a B-frame's motion the
    // next I/P frame measures again (against the last I/P picture).
    const bool b = raw.type() == PictureType::kB;
    if (b && !b_search_odds_.worth()) p.search_radius_px = 0;
    last_ = refine_field(raw, picture->view(), past_, guess, p, out, top_v_px, seeds);
    if (b) b_search_odds_.record(last_);
    previous_ = out;
    have_previous_ = true;
    // Keep this picture as a reference for the next ones (reusing the oldest buffer).
    GrayImage keep;
    if (static_cast<int>(ring_.size()) >= history_) {
      keep = std::move(ring_.back().second);
      ring_.pop_back();
    }
    keep.width_px = picture->width_px;
    keep.height_px = picture->height_px;
    keep.pixels.assign(picture->pixels.begin(), picture->pixels.end());
    ring_.emplace_front(raw.frame_index(), std::move(keep));
  }
  // Vectors, none usable (all future, say): unknown motion, which the estimators carry over
  // from the previous step, never a standstill.
  if (out.empty() && !raw.empty()) out.set_type(PictureType::kUnknown);
  // An I-frame measured from the previous picture carries motion like a P-frame, when enough
  // of its area was measured; else it stays intra and the estimators carry the last step on.
  if (raw.type() == PictureType::kI && last_.refined >= params_.unmeasured_kept_below &&
      last_.refined * 8 >= area_cells(raw, top_v_px))
    out.set_type(PictureType::kP);
  // A field whose pictures could hardly be measured (low-rate B-frames: most textured blocks
  // match nowhere) is no measurement either: the estimators carry the last step on.
  if (usable && raw.type() != PictureType::kI && last_.textured >= params_.unmeasured_kept_below &&
      last_.refined < params_.min_measured_share * last_.textured)
    out.set_type(PictureType::kI);
  for (std::size_t d = 0; d < recent_.size(); ++d) recent_[d] = 0.9 * recent_[d] + last_.by_distance[d];
  totals_.vectors_in += last_.vectors_in;
  totals_.used += last_.used;
  totals_.refined += last_.refined;
  totals_.predicted += last_.predicted;
  totals_.rescued += last_.rescued;
  totals_.textured += last_.textured;
  totals_.unmeasured_dropped += last_.unmeasured_dropped;
  totals_.searched += last_.searched;
  totals_.search_tried += last_.search_tried;
  totals_.future_dropped += last_.future_dropped;
  totals_.no_reference += last_.no_reference;
  for (std::size_t d = 0; d < last_.by_distance.size(); ++d) totals_.by_distance[d] += last_.by_distance[d];
  ++fields_;
  return last_;
}

}  // namespace mvnav
