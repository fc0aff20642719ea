#include "mvnav/planar.hpp"

#include "filters.hpp"
#include "mvnav/error.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

namespace mvnav {
namespace {

/// Median of |e| of a 2-D isotropic Gaussian residual is sigma * sqrt(2 ln 2).
constexpr double kMedianToSigma2d = 1.0 / 1.1774100225154747;

struct Rigid {
  double c = 1.0;  // cos yaw
  double s = 0.0;  // sin yaw
  double yaw = 0.0;
  Eigen::Vector2d t = Eigen::Vector2d::Zero();
  [[nodiscard]] Eigen::Vector2d apply(const Eigen::Vector2d& q) const noexcept {
    return {c * q.x() - s * q.y() + t.x(), s * q.x() + c * q.y() + t.y()};
  }
};

[[nodiscard]] Rigid make_rigid(double yaw, const Eigen::Vector2d& t) noexcept {
  Rigid r;
  r.yaw = yaw;
  r.c = std::cos(yaw);
  r.s = std::sin(yaw);
  r.t = t;
  return r;
}

/// An offset, px, rounded (half away from zero, as std::round) to the row cache's sub-pel
/// grid, without the roundf library call (same values; no measurable change in time). Offsets
/// that are not finite or not within the picture's reach count as 0.
[[nodiscard]] inline double round_to_grid(float offset_px) noexcept {
  constexpr double kScale = LookupTable::kSubPel;
  const double x = static_cast<double>(offset_px) * kScale;  // float * 4 + 0.5: exact in double
  if (!(std::abs(x) < 1e6)) return 0.0;
  return static_cast<double>(static_cast<long>(x + std::copysign(0.5, x))) / kScale;
}

void check_positive(const char* name, double v) {
  if (!(v > 0.0) || !std::isfinite(v))
    throw ConfigError(fmt::format("planar: {} must be a positive finite number, got {}", name, v));
}

}  // namespace

const char* to_string(PlanarStatus status) noexcept {
  switch (status) {
    case PlanarStatus::kOk: return "ok";
    case PlanarStatus::kNoVectors: return "no vectors";
    case PlanarStatus::kIntraFrame: return "intra frame";
    case PlanarStatus::kTooFewVectors: return "too few vectors";
    case PlanarStatus::kDegenerate: return "degenerate";
    case PlanarStatus::kAtSearchLimit: return "at search limit";
  }
  return "?";
}

void PlanarParams::validate() const {
  if (!(eval_top_fraction >= 0.0 && eval_top_fraction < 1.0))
    throw ConfigError(fmt::format("planar: eval_top_fraction must be in [0, 1), got {}", eval_top_fraction));
  if (min_vectors < 3) throw ConfigError(fmt::format("planar: min_vectors must be at least 3, got {}", min_vectors));
  if (!(search_range_px >= 0.0) || !std::isfinite(search_range_px))
    throw ConfigError(fmt::format("planar: search_range_px must be >= 0 (0 = unknown), got {}", search_range_px));
  if (!(at_limit_share > 0.0 && at_limit_share <= 1.0))
    throw ConfigError(fmt::format("planar: at_limit_share must be in (0, 1], got {}", at_limit_share));
  if (ransac_iterations < 0)
    throw ConfigError(fmt::format("planar: ransac_iterations must be >= 0, got {}", ransac_iterations));
  check_positive("ransac_threshold_px", ransac_threshold_px);
  if (irls_iterations < 1)
    throw ConfigError(fmt::format("planar: irls_iterations must be at least 1, got {}", irls_iterations));
  check_positive("cauchy_c", cauchy_c);
  check_positive("min_sigma_px", min_sigma_px);
  check_positive("inlier_sigma", inlier_sigma);
  if (!(degenerate_ratio > 0.0 && degenerate_ratio < 1.0))
    throw ConfigError(fmt::format("planar: degenerate_ratio must be in (0, 1), got {}", degenerate_ratio));
  check_positive("lever_arm_m", lever_arm_m);
  if (!(leaving_tolerance_px >= 0.0) || !std::isfinite(leaving_tolerance_px))
    throw ConfigError(fmt::format("planar: leaving_tolerance_px must be >= 0, got {}", leaving_tolerance_px));
  if (!(nonholonomic_sigma_m >= 0.0) || !std::isfinite(nonholonomic_sigma_m))
    throw ConfigError(fmt::format("planar: nonholonomic_sigma_m must be >= 0 (0 = off), got {}", nonholonomic_sigma_m));
  if (!(stop_threshold_m >= 0.0) || !std::isfinite(stop_threshold_m))
    throw ConfigError(fmt::format("planar: stop_threshold_m must be >= 0, got {}", stop_threshold_m));
}

PlanarEstimator::PlanarEstimator(const PlanarParams& params) : params_(params) { params_.validate(); }

const std::vector<PlanarEstimator::RowEntry>& PlanarEstimator::rows_for(const LookupTable& lut) {
  const auto ys = lut.distance_table_m();
  const auto gs = lut.lateral_table_m();
  if (!rows_.empty() && rows_setup_ == lut.setup() && rows_.size() == ys.size()) return rows_;
  rows_.assign(ys.size(), RowEntry{});
  const double offset_m = lut.geometry().offset_m;
  constexpr std::size_t kOnePx = LookupTable::kSubPel;
  for (std::size_t k = 0; k < ys.size() && k < gs.size(); ++k) {
    RowEntry& r = rows_[k];
    r.valid = !std::isnan(ys[k]) && !std::isnan(gs[k]);
    if (!r.valid) continue;
    r.x_m = offset_m + ys[k];
    r.g_m = gs[k];
    if (k + kOnePx < ys.size() && !std::isnan(ys[k + kOnePx]) && !std::isnan(gs[k + kOnePx])) {
      const double dy = ys[k + kOnePx] - ys[k];
      const double dg = gs[k + kOnePx] - gs[k];
      r.dy2_m2 = dy * dy;
      r.dg2_m2 = dg * dg;
    } else {  // no row below in the table: the lateral term alone (scale = g)
      r.dy2_m2 = gs[k] * gs[k];
      r.dg2_m2 = 0.0;
    }
  }
  rows_setup_ = lut.setup();
  return rows_;
}

PlanarStep estimate_planar(const MotionField& field, const LookupTable& lut, const PlanarParams& params) {
  PlanarEstimator est(params);
  return est.estimate(field, lut);
}

PlanarStep PlanarEstimator::estimate(const MotionField& field, const LookupTable& lut) {
  return estimate_impl(field, lut, nullptr);
}

PlanarStep PlanarEstimator::estimate(const MotionField& field, const LookupTable& lut,
                                     std::vector<PlanarVectorUse>& uses) {
  uses.assign(field.size(), PlanarVectorUse::kUnused);
  PlanarStep step = estimate_impl(field, lut, &uses);
  if (step.status != PlanarStatus::kOk && step.status != PlanarStatus::kAtSearchLimit)
    std::fill(uses.begin(), uses.end(), PlanarVectorUse::kUnused);
  return step;
}

PlanarStep PlanarEstimator::estimate_impl(const MotionField& field, const LookupTable& lut,
                                          std::vector<PlanarVectorUse>* uses) {
  const PlanarParams& p = params_;
  PlanarStep step;
  if (field.type() == PictureType::kI || (field.empty() && field.type() == PictureType::kUnknown)) {
    step.status = PlanarStatus::kIntraFrame;
    return step;
  }
  if (field.empty()) {
    step.status = PlanarStatus::kNoVectors;
    return step;
  }
  if (field.width_px() != lut.width_px() || field.height_px() != lut.height_px())
    throw ConfigError(fmt::format("planar: the field's frame size {}x{} differs from the lookup table's {}x{}",
                                  field.width_px(), field.height_px(), lut.width_px(), lut.height_px()));

  // 1. Usable vectors -> floor point pairs, from the per-row cache (rows_for()).
  points_.clear();
  motion_len_.clear();
  edge_.clear();
  const std::vector<RowEntry>& rows = rows_for(lut);
  const double v_min = lut.v_min_px();
  const double cu = lut.geometry().center_u_px;
  const double offset_m = lut.geometry().offset_m;
  // Floor point and floor scale (m per px at that pixel) of a pixel; false off the floor.
  // Scale: the floor displacement of one pixel down the column and one pixel along the row,
  // RMS, at the reference (where the sub-pel error sits). Measured with the thesis rig
  // (320x240, centre column): the row term is 8.7 mm/px at v = 104 (1.47 m) and 2.4 mm/px at
  // the bottom row v = 232 (0.88 m), the column term 2.3 and 1.2 mm/px; the RMS scale goes
  // 6.4 -> 1.9 mm/px, so the same quarter-pel error is 3.4x larger on the floor at the top
  // of the area, and 1/scale^2 weighs the bottom rows 11.5x more. (Roughly 1/distance^3
  // here; 1/distance^2 would under-weight the near rows.)
  // The row cache's entry of row v when v lies on its quarter-pel grid, else nullptr.
  auto grid_row = [&](double v) -> const RowEntry* {
    const double kd = (v - v_min) * LookupTable::kSubPel;
    const auto k = static_cast<std::ptrdiff_t>(kd);
    if (kd >= 0.0 && static_cast<double>(k) == kd && k < static_cast<std::ptrdiff_t>(rows.size()))
      return &rows[static_cast<std::size_t>(k)];
    return nullptr;
  };
  auto floor_of = [&](double u, double v, Eigen::Vector2d& q, double* scale2) {
    if (const RowEntry* row = grid_row(v)) {
      const RowEntry& r = *row;
      if (!r.valid) return false;
      const double du = u - cu;
      q = Eigen::Vector2d(r.x_m, -du * r.g_m);
      if (scale2 != nullptr) *scale2 = 0.5 * (r.dy2_m2 + du * du * r.dg2_m2 + r.g_m * r.g_m);
      return true;
    }
    // Off the quarter-pel grid or past the table margin: the exact formulas.
    const auto y = lut.distance_m(v);
    const auto g = lut.lateral_m_per_px(v);
    if (!y || !g) return false;
    const double du = u - cu;
    q = Eigen::Vector2d(offset_m + *y, -du * *g);
    if (scale2 != nullptr) {
      const auto y1 = lut.distance_m(v + 1.0);
      const auto g1 = lut.lateral_m_per_px(v + 1.0);
      *scale2 = (y1 && g1) ? 0.5 * ((*y1 - *y) * (*y1 - *y) + du * du * (*g1 - *g) * (*g1 - *g) + *g * *g) : *g * *g;
    }
    return true;
  };
  const double v_top = p.eval_top_fraction * field.height_px();
  int at_limit = 0;
  const double width = field.width_px(), height = field.height_px();
  const double tol = p.leaving_tolerance_px;
  const auto& vectors = field.vectors();
  const bool centroids = p.use_texture_centroids && field.has_centroids();
  for (std::size_t vi = 0; vi < vectors.size(); ++vi) {
    const BlockVector& bv = vectors[vi];
    if (bv.direction() != RefDirection::kPast) continue;
    if (bv.dst_y < v_top) continue;
    // One division per vector (exact for the power-of-two sub-pel scales).
    const double inv_scale = 1.0 / (bv.motion_scale == 0 ? 1.0 : static_cast<double>(bv.motion_scale));
    const double mx = bv.motion_x * inv_scale, my = bv.motion_y * inv_scale;
    const double ref_x = bv.dst_x + mx, ref_y = bv.dst_y + my;
    if (p.drop_leaving_blocks) {  // the reference block (w x h around ref) overhangs the frame by > tol
      const double hw = bv.w * 0.5, hh = bv.h * 0.5;
      if (ref_x - hw < -tol || ref_x + hw > width + tol || ref_y - hh < -tol || ref_y + hh > height + tol) continue;
    }
    Point pt;
    double scale2 = 0.0;
    // The point the vector measures (texture_centroid.hpp), rounded to the quarter-pel grid
    // of the row cache (<= 1/8 px: ~0.01 px of motion at 10 px steps).
    double ox = 0.0, oy = 0.0;
    if (centroids) {
      const BlockOffset& o = field.centroids()[vi];
      ox = p.exact_positions ? static_cast<double>(o.dx_px) : round_to_grid(o.dx_px);
      oy = p.exact_positions ? static_cast<double>(o.dy_px) : round_to_grid(o.dy_px);
    }
    if (!floor_of(bv.dst_x + ox, bv.dst_y + oy, pt.cur, nullptr) || !floor_of(ref_x + ox, ref_y + oy, pt.prev, &scale2))
      continue;
    if (!(scale2 > 0.0) || !std::isfinite(scale2)) continue;
    pt.prior_w = p.scale_weighting ? 1.0 / scale2 : 1.0 / (0.004 * 0.004);
    pt.w = pt.prior_w;
    pt.index = static_cast<std::uint32_t>(vi);
    if (p.drop_leaving_by_model) {
      // Near an edge (the model's reference can only be far from the measured one for a gross
      // outlier, which the IRLS handles): keep what the check after the MSAC start needs.
      constexpr double kEdgeMarginPx = 8.0;
      const double hw = bv.w * 0.5, hh = bv.h * 0.5;
      if (ref_x - hw < kEdgeMarginPx || ref_x + hw > width - kEdgeMarginPx || ref_y - hh < kEdgeMarginPx ||
          ref_y + hh > height - kEdgeMarginPx) {
        // The local steps of x = offset + Y(v) and of g(v) one pixel down, at the reference
        // (the row cache on the quarter-pel grid, else the LUT's formulas).
        double y0 = 0.0, y1 = 0.0, g0 = 0.0, g1 = 0.0;
        const RowEntry* r0 = grid_row(ref_y);
        const RowEntry* r1 = grid_row(ref_y + 1.0);
        if (r0 != nullptr && r1 != nullptr && r0->valid && r1->valid) {
          y0 = r0->x_m, y1 = r1->x_m, g0 = r0->g_m, g1 = r1->g_m;
        } else if (const auto a0 = lut.distance_m(ref_y), a1 = lut.distance_m(ref_y + 1.0),
                   b0 = lut.lateral_m_per_px(ref_y), b1 = lut.lateral_m_per_px(ref_y + 1.0);
                   a0 && a1 && b0 && b1) {
          y0 = *a0, y1 = *a1, g0 = *b0, g1 = *b1;
        }
        if (y1 != y0 && g0 > 0.0)
          edge_.push_back(EdgePoint{points_.size(), ref_x, ref_y, hw, hh, 1.0 / (y1 - y0), 1.0 / g0,
                                    (ref_x - cu) * (g1 - g0)});
      }
    }
    points_.push_back(pt);
    motion_len_.push_back(mx * mx + my * my);
    if (p.search_range_px > 0.0 && std::max(std::abs(mx), std::abs(my)) >= p.search_range_px - 1.0) ++at_limit;
  }
  std::size_t n = points_.size();
  step.used = static_cast<int>(n);
  if (n > 0) {
    step.median_motion_px = std::sqrt(detail::select_kth(motion_len_, n / 2));
  }
  if (step.used < p.min_vectors) {
    step.status = PlanarStatus::kTooFewVectors;
    return step;
  }

  // Weighted Procrustes with the current weights (pt.w).
  auto procrustes = [this](Rigid& out) -> bool {
    double sw = 0.0;
    Eigen::Vector2d ca = Eigen::Vector2d::Zero();
    Eigen::Vector2d cb = Eigen::Vector2d::Zero();
    for (const Point& pt : points_) {
      sw += pt.w;
      ca += pt.w * pt.cur;
      cb += pt.w * pt.prev;
    }
    if (!(sw > 0.0)) return false;
    ca /= sw;
    cb /= sw;
    double dot = 0.0;
    double cross = 0.0;
    for (const Point& pt : points_) {
      const Eigen::Vector2d a = pt.cur - ca;
      const Eigen::Vector2d b = pt.prev - cb;
      dot += pt.w * (a.x() * b.x() + a.y() * b.y());
      cross += pt.w * (a.x() * b.y() - a.y() * b.x());
    }
    if (dot == 0.0 && cross == 0.0) return false;
    const double yaw = std::atan2(cross, dot);
    Rigid r = make_rigid(yaw, Eigen::Vector2d::Zero());
    r.t = cb - r.apply(ca);
    out = r;
    return true;
  };
  // Squared pixel-equivalent residual (no square roots in the loops: the median of e^2 is
  // the square of the median of |e|).
  auto residual2_px = [](const Point& pt, const Rigid& r) {
    return (pt.prev - r.apply(pt.cur)).squaredNorm() * pt.prior_w;
  };
  auto median_e = [this]() {
    scratch_.clear();
    for (const Point& pt : points_) scratch_.push_back(pt.e2);
    return std::sqrt(detail::select_kth(scratch_, scratch_.size() / 2));
  };

  // Degeneracy of the point set: spread of the current floor points.
  {
    // One pass: the largest squared distance from the first point (all within 1 micron of it
    // means all within 2 microns of each other).
    const Eigen::Vector2d first = points_.front().cur;
    double spread = 0.0;
    for (const Point& pt : points_) spread = std::max(spread, (pt.cur - first).squaredNorm());
    if (spread < 1e-12) {  // all within 1 micron: no rotation information
      step.status = PlanarStatus::kDegenerate;
      return step;
    }
  }

  // 2. Start: unweighted-by-robustness fit, then 2-point MSAC (deterministic LCG).
  Rigid model;
  if (!procrustes(model)) {
    step.status = PlanarStatus::kDegenerate;
    return step;
  }
  if (p.ransac_iterations > 0) {
    const double thr2 = p.ransac_threshold_px * p.ransac_threshold_px;
    // Truncated quadratic (MSAC) cost over an evenly spread subset of at most 64 points
    // (the hypotheses only have to pick a start inside the inliers' basin; the IRLS then
    // uses every point); stops early once it exceeds `bound`.
    const std::size_t stride = (n + 63) / 64;
    const std::size_t scored = (n + stride - 1) / stride;
    auto cost = [&](const Rigid& r, double bound) {
      double c = 0.0;
      for (std::size_t k = 0; k < n; k += stride) {
        const Point& pt = points_[k];
        c += std::min((pt.prev - r.apply(pt.cur)).squaredNorm() * pt.prior_w, thr2);
        if (c >= bound) break;
      }
      return c;
    };
    double best = cost(model, std::numeric_limits<double>::infinity());
    std::uint32_t state = p.ransac_seed;
    auto next = [&state](std::size_t m) {
      state = state * 1664525u + 1013904223u;
      return static_cast<std::size_t>((state >> 8) % static_cast<std::uint32_t>(m));
    };
    // Adaptive stop: the truncated cost bounds the outliers (each adds thr^2), so the inlier
    // share is at least eps = 1 - cost / (n thr^2); log(1e-3) / log(1 - eps^2) samples then
    // find an all-inlier pair with probability 0.999 (eps 0.9: 5 samples, 0.6: 16). Clean
    // fields stop after a few samples; the budget (ransac_iterations) stays the cap.
    auto needed = [&](double c) {
      const double eps = std::clamp(1.0 - c / (static_cast<double>(scored) * thr2), 0.0, 1.0);
      if (eps >= 1.0) return 1;
      const double k = std::log(1e-3) / std::log1p(-eps * eps);
      return std::isfinite(k) ? static_cast<int>(std::min(std::ceil(k), static_cast<double>(p.ransac_iterations)))
                              : p.ransac_iterations;
    };
    int budget = needed(best);
    for (int it = 0; it < budget; ++it) {
      const std::size_t i = next(n);
      const std::size_t j = next(n);
      if (i == j) continue;
      const Eigen::Vector2d a = points_[j].cur - points_[i].cur;
      const Eigen::Vector2d b = points_[j].prev - points_[i].prev;
      if (a.squaredNorm() < 1e-4) continue;  // closer than 1 cm: a poor angle
      const double cr = a.x() * b.y() - a.y() * b.x(), dt = a.x() * b.x() + a.y() * b.y();
      Rigid r = make_rigid(std::atan2(cr, dt), Eigen::Vector2d::Zero());
      r.t = 0.5 * (points_[i].prev + points_[j].prev) - r.apply(0.5 * (points_[i].cur + points_[j].cur));
      const double c = cost(r, best);
      if (c < best) {
        best = c;
        r.yaw = std::atan2(r.s, r.c);
        model = r;
        budget = std::min(budget, needed(best));
      }
    }
  }

  // 2b. Blocks the start model puts past the frame edge and whose vector disagrees with it by
  // more than the MSAC threshold (drop_leaving_by_model): the model's reference = the measured
  // one + the floor residual mapped back through the local row and column steps
  // (x = offset + Y(v), y = -(u - cu) g(v)). Measured on the odometry bench (ramped
  // translations, 5-45 cm/s, 3 paired runs per cell, auto interval): backward MAE brick
  // 0.66 -> 0.56 %, tile 0.30 -> 0.25 %, corridor 0.12 -> 0.11 %, carpet and every forward
  // cell unchanged. Without the residual condition the bench is the same, but a carpet run at
  // 5 cm/s and interval 1 (tuning bench, bottom row 2-3 px past the edge, yet matched right)
  // lost its best-resolved row: 1.9 -> 4.3 %.
  if (!edge_.empty()) {
    const double thr_edge2 = p.ransac_threshold_px * p.ransac_threshold_px;
    bool any = false;
    for (const EdgePoint& e : edge_) {
      Point& pt = points_[e.index];
      const Eigen::Vector2d d = model.apply(pt.cur) - pt.prev;
      const double dv = d.x() * e.inv_dy;
      const double du = -(d.y() + e.du_dg * dv) * e.inv_g;
      const double mx = e.ref_x + du, my = e.ref_y + dv;
      if ((mx - e.half_w < -tol || mx + e.half_w > width + tol || my - e.half_h < -tol || my + e.half_h > height + tol) &&
          d.squaredNorm() * pt.prior_w > thr_edge2) {
        pt.prior_w = 0.0;  // marked; removed below
        any = true;
      }
    }
    if (any) {
      points_.erase(std::remove_if(points_.begin(), points_.end(), [](const Point& pt) { return pt.prior_w == 0.0; }),
                    points_.end());
      n = points_.size();
      step.used = static_cast<int>(n);
      if (step.used < p.min_vectors) {
        step.status = PlanarStatus::kTooFewVectors;
        return step;
      }
    }
  }

  // 3. IRLS, Cauchy loss on the pixel-equivalent residual, sigma from the median |e|; each
  // iteration re-weights and takes one Gauss-Newton step on (tx, ty, yaw). With the
  // nonholonomic prior (nonholonomic_sigma_m > 0) the objective also holds
  // (sigma_px / nonholonomic_sigma_m)^2 * c^2, c = ty - tx * tan(yaw / 2): a robot that drives
  // a constant (v, w) arc over the frame moves its rotation centre along the chord at half the
  // turn. Without it, a yaw and a lateral shift move the floor ~1 m ahead almost alike (the
  // depth range of the view is 0.9-1.5 m), and noisy fields trade one for the other.
  const bool prior = p.nonholonomic_sigma_m > 0.0;
  auto constraint = [](const Rigid& r, Eigen::Vector3d* jac) {
    const double h = 0.5 * r.yaw;
    const double tn = std::tan(h);
    if (jac != nullptr) {
      const double ch = std::cos(h);
      *jac = Eigen::Vector3d(-tn, 1.0, -0.5 * r.t.x() / (ch * ch));
    }
    return r.t.y() - r.t.x() * tn;
  };
  double sigma = p.min_sigma_px;
  Eigen::Matrix3d H;
  Eigen::Vector3d g;
  // The scale is taken once, at the MSAC start, then stays fixed so that the weighted
  // problem has a fixed point and the iteration stops (measured on the tuning bench: with the
  // scale re-estimated every step, 39 of 77 brick frames ran all 20 steps; fixed after the
  // first 1, 2 or 3 steps the mean of the case errors is 0.554, 0.548 and 0.547 %, and each
  // re-estimate costs a median, ~1.5 us). The final sigma (covariance, inliers) is re-measured.
  constexpr int kScaleIterations = 1;
  // One pass: Cauchy weights at `r` and the normal equations of the weighted problem there.
  auto weighted_normal_equations = [&](const Rigid& r, double cs, double lambda, std::size_t stride) {
    double sw = 0.0, hxz = 0.0, hyz = 0.0, hzz = 0.0, gx = 0.0, gy = 0.0, gz = 0.0;
    const double inv_cs2 = 1.0 / (cs * cs);
    for (std::size_t k = 0; k < n; k += stride) {
      Point& pt = points_[k];
      const double rqx = r.c * pt.cur.x() - r.s * pt.cur.y();
      const double rqy = r.s * pt.cur.x() + r.c * pt.cur.y();
      const double ex = pt.prev.x() - rqx - r.t.x();
      const double ey = pt.prev.y() - rqy - r.t.y();
      const double w = pt.prior_w / (1.0 + (ex * ex + ey * ey) * pt.prior_w * inv_cs2);
      pt.w = w;
      // J = -[1 0 -rqy; 0 1 rqx]; accumulate J^T W J and J^T W e.
      sw += w;
      hxz -= w * rqy;
      hyz += w * rqx;
      hzz += w * (rqx * rqx + rqy * rqy);
      gx -= w * ex;
      gy -= w * ey;
      gz += w * (rqy * ex - rqx * ey);
    }
    H << sw, 0.0, hxz, 0.0, sw, hyz, hxz, hyz, hzz;
    g << gx, gy, gz;
    if (lambda > 0.0) {
      Eigen::Vector3d jc;
      const double c = constraint(r, &jc);
      H.noalias() += lambda * jc * jc.transpose();
      g.noalias() += lambda * c * jc;
    }
  };
  // Coarse to fine: the steps towards the optimum use every third point (the prior term
  // scaled alike) until they are below 10 um / 10 urad; the last steps use every point, down
  // to 1 um / 1 urad. Measured on the README sample (291 vectors): 22 -> 17 us per frame, end
  // results within 0.01 % on the tuning bench.
  // At most irls_iterations (6) steps: on the tuning bench's 72 runs the mean of the case
  // errors is 0.555 % with 20 steps, 0.552 % with 8 and 0.551 % with 6, and the cost per
  // frame 20.7, 20.1 and 18.1 us (the README sample, decode 210 us in the same run); exact
  // fields converge quadratically and meet the 1e-6 tests within the 6.
  std::size_t stride = n >= 96 ? 3 : 1;
  for (int it = 0; it < p.irls_iterations; ++it) {
    if (it < kScaleIterations) {
      for (Point& pt : points_) pt.e2 = residual2_px(pt, model);
      sigma = std::max(p.min_sigma_px, median_e() * kMedianToSigma2d);
    }
    const double lambda =
        prior ? (sigma * sigma) / (p.nonholonomic_sigma_m * p.nonholonomic_sigma_m) / static_cast<double>(stride)
              : 0.0;
    weighted_normal_equations(model, p.cauchy_c * sigma, lambda, stride);
    const Eigen::Vector3d delta = H.ldlt().solve(-g);
    if (!delta.allFinite()) {
      step.status = PlanarStatus::kDegenerate;
      return step;
    }
    model = make_rigid(model.yaw + delta.z(), model.t + delta.head<2>());
    step.iterations = it + 1;
    const double step_tol = stride > 1 ? 1e-5 : 1e-6;
    if (it >= kScaleIterations && std::abs(delta.z()) < step_tol && delta.head<2>().norm() < step_tol) {
      if (stride == 1) break;
      stride = 1;
    }
  }
  // Final residuals and the step's image motion (R q_cur + t - q_cur), one pass.
  double motion_sum = 0.0;
  for (Point& pt : points_) {
    const double mx = model.c * pt.cur.x() - model.s * pt.cur.y() + model.t.x() - pt.cur.x();
    const double my = model.s * pt.cur.x() + model.c * pt.cur.y() + model.t.y() - pt.cur.y();
    const double ex = pt.prev.x() - pt.cur.x() - mx, ey = pt.prev.y() - pt.cur.y() - my;
    pt.e2 = (ex * ex + ey * ey) * pt.prior_w;
    motion_sum += (mx * mx + my * my) * pt.prior_w;
  }
  sigma = std::max(p.min_sigma_px, median_e() * kMedianToSigma2d);

  // 4. Covariance: sigma^2 (J^T W J)^-1, residual r = q_prev - (R q_cur + t) in m, weights in
  // 1/m^2 (prior) times the Cauchy weight, so sigma is in pixel-equivalent units.
  const double cs = p.cauchy_c * sigma;
  const double inv_cs2 = 1.0 / (cs * cs);
  const double inlier_e2 = p.inlier_sigma * p.inlier_sigma * sigma * sigma;
  int inliers = 0;
  {
    // dr/d(tx, ty, yaw) = -[I | perp(R q)], perp(x, y) = (-y, x): J^T W J summed as scalars.
    double sw = 0.0, hxz = 0.0, hyz = 0.0, hzz = 0.0;
    for (const Point& pt : points_) {
      const double w = pt.prior_w / (1.0 + pt.e2 * inv_cs2);
      const double rx = model.c * pt.cur.x() - model.s * pt.cur.y();
      const double ry = model.s * pt.cur.x() + model.c * pt.cur.y();
      sw += w;
      hxz -= w * ry;
      hyz += w * rx;
      hzz += w * (rx * rx + ry * ry);
      inliers += pt.e2 < inlier_e2 ? 1 : 0;
    }
    if (uses != nullptr)
      for (const Point& pt : points_)
        (*uses)[pt.index] = pt.e2 < inlier_e2 ? PlanarVectorUse::kInlier : PlanarVectorUse::kOutlier;
    H << sw, 0.0, hxz, 0.0, sw, hyz, hxz, hyz, hzz;
  }
  if (prior) {
    Eigen::Vector3d jc;
    (void)constraint(model, &jc);
    H.noalias() += (sigma * sigma) / (p.nonholonomic_sigma_m * p.nonholonomic_sigma_m) * jc * jc.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(H);
  const Eigen::Vector3d ev = eig.eigenvalues();
  if (!(ev(2) > 0.0) || ev(0) < p.degenerate_ratio * ev(2)) {
    step.status = PlanarStatus::kDegenerate;
    return step;
  }
  step.covariance = sigma * sigma * H.inverse();
  step.model_motion_px = std::sqrt(motion_sum / static_cast<double>(n));
  step.forward_m = model.t.x();
  step.lateral_m = model.t.y();
  step.yaw_rad = model.yaw;
  step.inliers = inliers;
  step.sigma_px = sigma;

  const double trans = std::hypot(step.forward_m, step.lateral_m);
  const double turn = std::abs(step.yaw_rad) * p.lever_arm_m;
  if (trans < p.stop_threshold_m && turn < p.stop_threshold_m)
    step.dominant = MotionClass::kStop;
  else if (std::abs(step.forward_m) >= turn)
    step.dominant = step.forward_m >= 0.0 ? MotionClass::kForward : MotionClass::kBackward;
  else
    step.dominant = step.yaw_rad > 0.0 ? MotionClass::kLeft : MotionClass::kRight;

  step.status = (p.search_range_px > 0.0 && static_cast<double>(at_limit) > p.at_limit_share * static_cast<double>(n))
                    ? PlanarStatus::kAtSearchLimit
                    : PlanarStatus::kOk;
  return step;
}

namespace {
PlanarParams for_rectifier(PlanarParams p, const FieldRectifier& r) {
  if (!r.is_identity()) p.exact_positions = true;
  return p;
}
}  // namespace

PlanarOdometry::PlanarOdometry(const CameraSetup& setup, const PlanarParams& params)
    : rectifier_(setup), lut_(rectifier_.ideal_setup()), estimator_(for_rectifier(params, rectifier_)) {
  last_.dominant = MotionClass::kStop;
  // A frame whose evaluated area cannot hold min_vectors macroblocks never gets an estimate.
  const int mb = 16;
  const int cols = (setup.width_px + mb - 1) / mb;
  int rows = 0;
  for (int r = 0; r * mb < setup.height_px; ++r)
    if (r * mb + mb / 2 >= params.eval_top_fraction * setup.height_px) ++rows;
  if (rows * cols < params.min_vectors)
    throw ConfigError(fmt::format("planar odometry: the evaluated area (eval_top_fraction {}) of a {}x{} frame "
                                  "holds {} macroblocks, fewer than min_vectors = {}: the frame is too small",
                                  params.eval_top_fraction, setup.width_px, setup.height_px, rows * cols,
                                  params.min_vectors));
}

const PlanarStep& PlanarOdometry::update(const MotionField& field) { return apply(measure(field)); }

PlanarStep PlanarOdometry::measure(const MotionField& field) {
  return estimator_.estimate(rectifier_.apply(field), lut_);
}

const PlanarStep& PlanarOdometry::apply(PlanarStep s) {
  if (s.status == PlanarStatus::kIntraFrame) {
    s.forward_m = last_.forward_m;
    s.lateral_m = last_.lateral_m;
    s.yaw_rad = last_.yaw_rad;
    s.dominant = last_.dominant;
  } else if (s.status != PlanarStatus::kOk && s.status != PlanarStatus::kAtSearchLimit) {
    s.forward_m = s.lateral_m = s.yaw_rad = 0.0;
    s.dominant = MotionClass::kStop;
  }
  pose_ = compose(pose_, Pose2{s.forward_m, s.lateral_m, s.yaw_rad});
  distance_m_ += s.forward_m;
  turn_rad_ += s.yaw_rad;
  ++frames_;
  last_ = s;
  return last_;
}

PlanarStep step_fraction(const PlanarStep& step, int frames) {
  if (frames < 1) throw ConfigError(fmt::format("step_fraction: {} frames: expected >= 1", frames));
  if (frames == 1) return step;
  // V(theta) maps a twist's translation rho to the step's translation: t = V rho.
  const auto v_of = [](double th, double& a, double& b) {
    if (std::abs(th) < 1e-9) {
      a = 1.0 - th * th / 6.0, b = th / 2.0;
    } else {
      a = std::sin(th) / th, b = (1.0 - std::cos(th)) / th;
    }
  };
  double a = 0, b = 0;
  v_of(step.yaw_rad, a, b);
  const double det = a * a + b * b;  // V = [[a, -b], [b, a]]
  const double rx = (a * step.forward_m + b * step.lateral_m) / det;
  const double ry = (-b * step.forward_m + a * step.lateral_m) / det;
  const double k = frames;
  const double th = step.yaw_rad / k;
  v_of(th, a, b);
  PlanarStep out = step;
  out.yaw_rad = th;
  out.forward_m = (a * rx - b * ry) / k;
  out.lateral_m = (b * rx + a * ry) / k;
  out.covariance = step.covariance / (k * k);
  out.median_motion_px = step.median_motion_px / k;
  out.model_motion_px = step.model_motion_px / k;
  return out;
}

OdometryStep to_odometry_step(const PlanarStep& step) noexcept {
  OdometryStep out;
  out.rigid = true;
  out.valid_blocks = step.inliers;
  switch (step.status) {
    case PlanarStatus::kOk:
    case PlanarStatus::kAtSearchLimit:
      out.status = StepStatus::kOk;
      out.motion = step.dominant;
      out.forward_m = step.forward_m;
      out.lateral_m = step.lateral_m;
      out.yaw_rad = step.yaw_rad;
      break;
    case PlanarStatus::kIntraFrame: out.status = StepStatus::kIntraFrame; break;
    case PlanarStatus::kNoVectors: out.status = StepStatus::kNoVectors; break;
    case PlanarStatus::kTooFewVectors:
    case PlanarStatus::kDegenerate: out.status = StepStatus::kTooFewValid; break;
  }
  return out;
}

}  // namespace mvnav
