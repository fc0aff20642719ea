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

/// The estimator's buffers, kept between frames so that the steady state does not allocate.
struct detail::PlanarScratch {
  struct Point {
    Eigen::Vector2d cur;   ///< q_cur, m
    Eigen::Vector2d prev;  ///< q_prev, m
    double prior_w = 1.0;  ///< 1 / scale^2, scale = floor m per px at the reference
    double w = 1.0;        ///< current IRLS weight (prior * robust)
    double e2 = 0.0;       ///< current squared pixel-equivalent residual, px^2
    std::uint32_t index = 0;  ///< into the field's vectors
  };
  /// Per quarter-pel table row of the LUT: floor x (m, robot frame), lateral m/px, and the
  /// squared steps to the row 1 px below (for the floor scale).
  struct RowEntry {
    double x_m = 0.0;
    double g_m = 0.0;
    double dy2_m2 = 0.0;
    double dg2_m2 = 0.0;
    bool valid = false;
  };
  /// A used vector whose reference lies near the frame edge: what the model check of
  /// drop_leaving_by_model needs to map a floor residual back to the image.
  struct EdgePoint {
    std::size_t index;    ///< into points
    double ref_x, ref_y;  ///< reference block centre, px
    double half_w, half_h;
    double inv_dy;        ///< 1 / (floor x step per px down), px/m
    double inv_g;         ///< 1 / (lateral m per px), px/m
    double du_dg;         ///< (u_ref - cu) * (step of lateral m/px per px down), m/px
  };
  std::vector<RowEntry> rows;
  CameraSetup rows_setup{};
  std::vector<Point> points;
  std::vector<double> scratch;
  std::vector<double> motion_len;
  std::vector<EdgePoint> edge;
  Eigen::Matrix3d H;
  Eigen::Vector3d g;

  const std::vector<RowEntry>& rows_for(const LookupTable& lut);
  /// Median |e| over the points (from their e2).
  double median_e();
};

namespace {

using Point = detail::PlanarScratch::Point;  // NOLINT: file-local shorthand
using RowEntry = detail::PlanarScratch::RowEntry;
using EdgePoint = detail::PlanarScratch::EdgePoint;

/// Floor point and floor scale (m per px at that pixel) of a pixel, from the per-row cache on
/// its quarter-pel grid, else the LUT's formulas.
/// Scale: the floor displacement of one pixel down the column and one pixel along the row,
/// RMS, at the reference (where the sub-pel error sits): the same quarter-pel error is larger
/// on the floor at the top of the area than at the bottom (docs/decisions.md).
class FloorMap {
 public:
  FloorMap(const std::vector<RowEntry>& rows, const LookupTable& lut)
      : rows_(rows), lut_(lut), v_min_(lut.v_min_px()), cu_(lut.geometry().center_u_px),
        offset_m_(lut.geometry().offset_m) {}
  /// The row cache's entry of row v when v lies on its quarter-pel grid, else nullptr.
  [[nodiscard]] const RowEntry* grid_row(double v) const {
    const double kd = (v - v_min_) * LookupTable::kSubPel;
    const auto k = static_cast<std::ptrdiff_t>(kd);
    if (kd >= 0.0 && static_cast<double>(k) == kd && k < static_cast<std::ptrdiff_t>(rows_.size()))
      return &rows_[static_cast<std::size_t>(k)];
    return nullptr;
  }
  bool floor_of(double u, double v, Eigen::Vector2d& q, double* scale2) const {
    if (const RowEntry* row = grid_row(v)) {
      const RowEntry& r = *row;
      if (!r.valid) return false;
      const double du = u - cu_;
      q = Eigen::Vector2d(r.x_m, -du * r.g_m);
      if (scale2 != nullptr) *scale2 = 0.5 * (r.dy2_m2 + du * du * r.dg2_m2 + r.g_m * r.g_m);
      return true;
    }
    // Off the quarter-pel grid or past the table margin: the exact formulas.
    const auto y = lut_.distance_m(v);
    const auto g = lut_.lateral_m_per_px(v);
    if (!y || !g) return false;
    const double du = u - cu_;
    q = Eigen::Vector2d(offset_m_ + *y, -du * *g);
    if (scale2 != nullptr) {
      const auto y1 = lut_.distance_m(v + 1.0);
      const auto g1 = lut_.lateral_m_per_px(v + 1.0);
      *scale2 = (y1 && g1) ? 0.5 * ((*y1 - *y) * (*y1 - *y) + du * du * (*g1 - *g) * (*g1 - *g) + *g * *g) : *g * *g;
    }
    return true;
  }
  /// The local steps of x = offset + Y(v) and of g(v) one pixel down at row v; false off the floor.
  bool row_steps(double v, double& y0, double& y1, double& g0, double& g1) const {
    const RowEntry* r0 = grid_row(v);
    const RowEntry* r1 = grid_row(v + 1.0);
    if (r0 != nullptr && r1 != nullptr && r0->valid && r1->valid) {
      y0 = r0->x_m, y1 = r1->x_m, g0 = r0->g_m, g1 = r1->g_m;
      return true;
    }
    const auto a0 = lut_.distance_m(v), a1 = lut_.distance_m(v + 1.0);
    const auto b0 = lut_.lateral_m_per_px(v), b1 = lut_.lateral_m_per_px(v + 1.0);
    if (!(a0 && a1 && b0 && b1)) return false;
    y0 = *a0, y1 = *a1, g0 = *b0, g1 = *b1;
    return true;
  }
  [[nodiscard]] double cu() const noexcept { return cu_; }

 private:
  const std::vector<RowEntry>& rows_;
  const LookupTable& lut_;
  double v_min_, cu_, offset_m_;
};

/// Usable vectors -> floor point pairs (and the edge points of drop_leaving_by_model).
/// Returns the number of vectors at the search limit.
int collect_points(detail::PlanarScratch& sc, const MotionField& field, const LookupTable& lut,
                   const PlanarParams& p) {
  sc.points.clear();
  sc.motion_len.clear();
  sc.edge.clear();
  const FloorMap map(sc.rows_for(lut), lut);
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
    const double hw = bv.w * 0.5, hh = bv.h * 0.5;
    // The reference block (w x h around ref) overhangs the frame by > tol.
    if (p.drop_leaving_blocks &&
        (ref_x - hw < -tol || ref_x + hw > width + tol || ref_y - hh < -tol || ref_y + hh > height + tol))
      continue;
    Point pt;
    double scale2 = 0.0;
    // The point the vector measures (texture_centroid.hpp), rounded to the quarter-pel grid
    // of the row cache (<= 1/8 px: ~0.01 px of motion at 10 px steps) unless exact.
    double ox = 0.0, oy = 0.0;
    if (centroids) {
      const BlockOffset& o = field.centroids()[vi];
      ox = p.exact_positions ? static_cast<double>(o.dx_px) : round_to_grid(o.dx_px);
      oy = p.exact_positions ? static_cast<double>(o.dy_px) : round_to_grid(o.dy_px);
    }
    if (!map.floor_of(bv.dst_x + ox, bv.dst_y + oy, pt.cur, nullptr) ||
        !map.floor_of(ref_x + ox, ref_y + oy, pt.prev, &scale2))
      continue;
    if (!(scale2 > 0.0) || !std::isfinite(scale2)) continue;
    pt.prior_w = p.scale_weighting ? 1.0 / scale2 : 1.0 / (0.004 * 0.004);
    pt.w = pt.prior_w;
    pt.index = static_cast<std::uint32_t>(vi);
    // Near an edge (the model's reference can only be far from the measured one for a gross
    // outlier, which the IRLS handles): keep what the check after the MSAC start needs.
    constexpr double kEdgeMarginPx = 8.0;
    double y0 = 0.0, y1 = 0.0, g0 = 0.0, g1 = 0.0;
    if (p.drop_leaving_by_model &&
        (ref_x - hw < kEdgeMarginPx || ref_x + hw > width - kEdgeMarginPx || ref_y - hh < kEdgeMarginPx ||
         ref_y + hh > height - kEdgeMarginPx) &&
        map.row_steps(ref_y, y0, y1, g0, g1) && y1 != y0 && g0 > 0.0)
      sc.edge.push_back(EdgePoint{sc.points.size(), ref_x, ref_y, hw, hh, 1.0 / (y1 - y0), 1.0 / g0,
                                  (ref_x - map.cu()) * (g1 - g0)});
    sc.points.push_back(pt);
    sc.motion_len.push_back(mx * mx + my * my);
    if (p.search_range_px > 0.0 && std::max(std::abs(mx), std::abs(my)) >= p.search_range_px - 1.0) ++at_limit;
  }
  return at_limit;
}

/// True when every current floor point lies within 1 micron of the first: no rotation information.
bool all_at_one_point(const std::vector<Point>& points) {
  // The largest squared distance from the first point (all within 1 micron of it means all
  // within 2 microns of each other).
  const Eigen::Vector2d first = points.front().cur;
  double spread = 0.0;
  for (const Point& pt : points) spread = std::max(spread, (pt.cur - first).squaredNorm());
  return spread < 1e-12;
}

/// Weighted Procrustes with the current weights (pt.w).
bool procrustes(const std::vector<Point>& points, Rigid& out) {
  double sw = 0.0;
  Eigen::Vector2d ca = Eigen::Vector2d::Zero();
  Eigen::Vector2d cb = Eigen::Vector2d::Zero();
  for (const Point& pt : points) {
    sw += pt.w;
    ca += pt.w * pt.cur;
    cb += pt.w * pt.prev;
  }
  if (!(sw > 0.0)) return false;
  ca /= sw;
  cb /= sw;
  double dot = 0.0;
  double cross = 0.0;
  for (const Point& pt : points) {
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
}

/// 2-point MSAC from `model` (deterministic LCG): the best start found.
Rigid msac_start(const std::vector<Point>& points, Rigid model, const PlanarParams& p) {
  const std::size_t n = points.size();
  const double thr2 = p.ransac_threshold_px * p.ransac_threshold_px;
  // Truncated quadratic (MSAC) cost over an evenly spread subset of at most 64 points
  // (the hypotheses only have to pick a start inside the inliers' basin; the IRLS then
  // uses every point); stops early once it exceeds `bound`.
  const std::size_t stride = (n + 63) / 64;
  const std::size_t scored = (n + stride - 1) / stride;
  auto cost = [&](const Rigid& r, double bound) {
    double c = 0.0;
    for (std::size_t k = 0; k < n; k += stride) {
      const Point& pt = points[k];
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
    const Eigen::Vector2d a = points[j].cur - points[i].cur;
    const Eigen::Vector2d b = points[j].prev - points[i].prev;
    if (a.squaredNorm() < 1e-4) continue;  // closer than 1 cm: a poor angle
    const double cr = a.x() * b.y() - a.y() * b.x(), dt = a.x() * b.x() + a.y() * b.y();
    Rigid r = make_rigid(std::atan2(cr, dt), Eigen::Vector2d::Zero());
    r.t = 0.5 * (points[i].prev + points[j].prev) - r.apply(0.5 * (points[i].cur + points[j].cur));
    const double c = cost(r, best);
    if (c < best) {
      best = c;
      r.yaw = std::atan2(r.s, r.c);
      model = r;
      budget = std::min(budget, needed(best));
    }
  }
  return model;
}

/// drop_leaving_by_model: removes the points the start model puts past the frame edge and
/// whose vector disagrees with it by more than the MSAC threshold (the model's reference =
/// the measured one + the floor residual mapped back through the local row and column steps,
/// x = offset + Y(v), y = -(u - cu) g(v)). Returns true when any was removed. The numbers
/// that chose the rule: docs/decisions.md.
bool drop_leaving(detail::PlanarScratch& sc, const Rigid& model, const PlanarParams& p, double width,
                  double height) {
  const double thr_edge2 = p.ransac_threshold_px * p.ransac_threshold_px;
  const double tol = p.leaving_tolerance_px;
  bool any = false;
  for (const EdgePoint& e : sc.edge) {
    Point& pt = sc.points[e.index];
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
  if (any)
    sc.points.erase(
        std::remove_if(sc.points.begin(), sc.points.end(), [](const Point& pt) { return pt.prior_w == 0.0; }),
        sc.points.end());
  return any;
}

/// The nonholonomic constraint c = ty - tx tan(yaw / 2) and its Jacobian in (tx, ty, yaw): a
/// robot driving a constant (v, w) arc over the frame moves its rotation centre along the
/// chord at half the turn.
double arc_constraint(const Rigid& r, Eigen::Vector3d* jac) {
  const double h = 0.5 * r.yaw;
  const double tn = std::tan(h);
  if (jac != nullptr) {
    const double ch = std::cos(h);
    *jac = Eigen::Vector3d(-tn, 1.0, -0.5 * r.t.x() / (ch * ch));
  }
  return r.t.y() - r.t.x() * tn;
}

/// One pass: Cauchy weights at `r` (stored in pt.w) and the normal equations of the weighted
/// problem there, over every `stride`-th point, plus lambda times the arc constraint.
void weighted_normal_equations(detail::PlanarScratch& sc, const Rigid& r, double cs, double lambda,
                               std::size_t stride) {
  double sw = 0.0, hxz = 0.0, hyz = 0.0, hzz = 0.0, gx = 0.0, gy = 0.0, gz = 0.0;
  const double inv_cs2 = 1.0 / (cs * cs);
  const std::size_t n = sc.points.size();
  for (std::size_t k = 0; k < n; k += stride) {
    Point& pt = sc.points[k];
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
  sc.H << sw, 0.0, hxz, 0.0, sw, hyz, hxz, hyz, hzz;
  sc.g << gx, gy, gz;
  if (lambda > 0.0) {
    Eigen::Vector3d jc;
    const double c = arc_constraint(r, &jc);
    sc.H.noalias() += lambda * jc * jc.transpose();
    sc.g.noalias() += lambda * c * jc;
  }
}

/// IRLS with a Cauchy loss on the pixel-equivalent residual, sigma from the median |e| at the
/// start; each iteration re-weights and takes one Gauss-Newton step on (tx, ty, yaw). With the
/// nonholonomic prior the objective also holds (sigma_px / nonholonomic_sigma_m)^2 c^2 (without
/// it, a yaw and a lateral shift move the floor ~1 m ahead almost alike and noisy fields trade
/// one for the other). Returns the iterations taken, 0 when a step was not finite.
int irls(detail::PlanarScratch& sc, Rigid& model, const PlanarParams& p) {
  const bool prior = p.nonholonomic_sigma_m > 0.0;
  double sigma = p.min_sigma_px;
  // The scale is taken once, at the MSAC start, then stays fixed so that the weighted problem
  // has a fixed point and the iteration stops (docs/decisions.md has the measurements).
  constexpr int kScaleIterations = 1;
  // Coarse to fine: the steps towards the optimum use every third point (the prior term
  // scaled alike) until they are below 10 um / 10 urad; the last steps use every point, down
  // to 1 um / 1 urad. Exact fields converge quadratically within irls_iterations.
  std::size_t stride = sc.points.size() >= 96 ? 3 : 1;
  int iterations = 0;
  for (int it = 0; it < p.irls_iterations; ++it) {
    if (it < kScaleIterations) {
      // Squared pixel-equivalent residuals (the median of e^2 is the square of the median of |e|).
      for (Point& pt : sc.points) pt.e2 = (pt.prev - model.apply(pt.cur)).squaredNorm() * pt.prior_w;
      sigma = std::max(p.min_sigma_px, sc.median_e() * kMedianToSigma2d);
    }
    const double lambda =
        prior ? (sigma * sigma) / (p.nonholonomic_sigma_m * p.nonholonomic_sigma_m) / static_cast<double>(stride)
              : 0.0;
    weighted_normal_equations(sc, model, p.cauchy_c * sigma, lambda, stride);
    const Eigen::Vector3d delta = sc.H.ldlt().solve(-sc.g);
    if (!delta.allFinite()) return 0;
    model = make_rigid(model.yaw + delta.z(), model.t + delta.head<2>());
    iterations = it + 1;
    const double step_tol = stride > 1 ? 1e-5 : 1e-6;
    if (it >= kScaleIterations && std::abs(delta.z()) < step_tol && delta.head<2>().norm() < step_tol) {
      if (stride == 1) break;
      stride = 1;
    }
  }
  return iterations;
}

/// The step's class from its size: stop, forward/backward, or a turn.
MotionClass dominant_motion(const PlanarStep& step, const PlanarParams& p) {
  const double trans = std::hypot(step.forward_m, step.lateral_m);
  const double turn = std::abs(step.yaw_rad) * p.lever_arm_m;
  if (trans < p.stop_threshold_m && turn < p.stop_threshold_m) return MotionClass::kStop;
  if (std::abs(step.forward_m) >= turn) return step.forward_m >= 0.0 ? MotionClass::kForward : MotionClass::kBackward;
  return step.yaw_rad > 0.0 ? MotionClass::kLeft : MotionClass::kRight;
}

/// Final residuals, the inliers, the covariance sigma^2 (J^T W J)^-1 (residual in m, weights
/// in 1/m^2 times the Cauchy weight, so sigma is in pixel-equivalent units) and the step's
/// image motion. False when the fit is degenerate.
bool finish(detail::PlanarScratch& sc, const Rigid& model, const PlanarParams& p,
            std::vector<PlanarVectorUse>* uses, PlanarStep& step) {
  double motion_sum = 0.0;  // of R q_cur + t - q_cur
  for (Point& pt : sc.points) {
    const double mx = model.c * pt.cur.x() - model.s * pt.cur.y() + model.t.x() - pt.cur.x();
    const double my = model.s * pt.cur.x() + model.c * pt.cur.y() + model.t.y() - pt.cur.y();
    const double ex = pt.prev.x() - pt.cur.x() - mx, ey = pt.prev.y() - pt.cur.y() - my;
    pt.e2 = (ex * ex + ey * ey) * pt.prior_w;
    motion_sum += (mx * mx + my * my) * pt.prior_w;
  }
  const double sigma = std::max(p.min_sigma_px, sc.median_e() * kMedianToSigma2d);
  const double cs = p.cauchy_c * sigma;
  const double inv_cs2 = 1.0 / (cs * cs);
  const double inlier_e2 = p.inlier_sigma * p.inlier_sigma * sigma * sigma;
  int inliers = 0;
  // dr/d(tx, ty, yaw) = -[I | perp(R q)], perp(x, y) = (-y, x): J^T W J summed as scalars.
  double sw = 0.0, hxz = 0.0, hyz = 0.0, hzz = 0.0;
  for (const Point& pt : sc.points) {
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
    for (const Point& pt : sc.points)
      (*uses)[pt.index] = pt.e2 < inlier_e2 ? PlanarVectorUse::kInlier : PlanarVectorUse::kOutlier;
  Eigen::Matrix3d& H = sc.H;
  H << sw, 0.0, hxz, 0.0, sw, hyz, hxz, hyz, hzz;
  if (p.nonholonomic_sigma_m > 0.0) {
    Eigen::Vector3d jc;
    (void)arc_constraint(model, &jc);
    H.noalias() += (sigma * sigma) / (p.nonholonomic_sigma_m * p.nonholonomic_sigma_m) * jc * jc.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(H);
  const Eigen::Vector3d ev = eig.eigenvalues();
  if (!(ev(2) > 0.0) || ev(0) < p.degenerate_ratio * ev(2)) return false;
  step.covariance = sigma * sigma * H.inverse();
  step.model_motion_px = std::sqrt(motion_sum / static_cast<double>(sc.points.size()));
  step.forward_m = model.t.x();
  step.lateral_m = model.t.y();
  step.yaw_rad = model.yaw;
  step.inliers = inliers;
  step.sigma_px = sigma;
  step.dominant = dominant_motion(step, p);
  return true;
}

}  // namespace

const std::vector<RowEntry>& detail::PlanarScratch::rows_for(const LookupTable& lut) {
  const auto ys = lut.distance_table_m();
  const auto gs = lut.lateral_table_m();
  if (!rows.empty() && rows_setup == lut.setup() && rows.size() == ys.size()) return rows;
  rows.assign(ys.size(), RowEntry{});
  const double offset_m = lut.geometry().offset_m;
  constexpr std::size_t kOnePx = LookupTable::kSubPel;
  for (std::size_t k = 0; k < ys.size() && k < gs.size(); ++k) {
    RowEntry& r = rows[k];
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
  rows_setup = lut.setup();
  return rows;
}

double detail::PlanarScratch::median_e() {
  scratch.clear();
  for (const Point& pt : points) scratch.push_back(pt.e2);
  return std::sqrt(detail::select_kth(scratch, scratch.size() / 2));
}

PlanarEstimator::PlanarEstimator(const PlanarParams& params) : params_(params), s_(std::make_unique<detail::PlanarScratch>()) {
  params_.validate();
}
PlanarEstimator::~PlanarEstimator() = default;
PlanarEstimator::PlanarEstimator(const PlanarEstimator& other)
    : params_(other.params_), s_(std::make_unique<detail::PlanarScratch>(*other.s_)) {}
PlanarEstimator& PlanarEstimator::operator=(const PlanarEstimator& other) {
  if (this != &other) {
    params_ = other.params_;
    s_ = std::make_unique<detail::PlanarScratch>(*other.s_);
  }
  return *this;
}
PlanarEstimator::PlanarEstimator(PlanarEstimator&&) noexcept = default;
PlanarEstimator& PlanarEstimator::operator=(PlanarEstimator&&) noexcept = default;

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
  detail::PlanarScratch& sc = *s_;
  // 1. Usable vectors -> floor point pairs.
  const int at_limit = collect_points(sc, field, lut, p);
  step.used = static_cast<int>(sc.points.size());
  if (step.used > 0)
    step.median_motion_px = std::sqrt(detail::select_kth(sc.motion_len, sc.points.size() / 2));
  if (step.used < p.min_vectors) {
    step.status = PlanarStatus::kTooFewVectors;
    return step;
  }
  // 2. Start: the prior-weighted fit, then 2-point MSAC.
  Rigid model;
  if (all_at_one_point(sc.points) || !procrustes(sc.points, model)) {
    step.status = PlanarStatus::kDegenerate;
    return step;
  }
  if (p.ransac_iterations > 0) model = msac_start(sc.points, model, p);
  // 2b. Blocks the start model puts past the frame edge.
  if (!sc.edge.empty() && drop_leaving(sc, model, p, field.width_px(), field.height_px())) {
    step.used = static_cast<int>(sc.points.size());
    if (step.used < p.min_vectors) {
      step.status = PlanarStatus::kTooFewVectors;
      return step;
    }
  }
  // 3. IRLS; 4. covariance and the step.
  step.iterations = irls(sc, model, p);
  if (step.iterations == 0 || !finish(sc, model, p, uses, step)) {
    step.status = PlanarStatus::kDegenerate;
    return step;
  }
  const auto n = static_cast<double>(sc.points.size());
  step.status = (p.search_range_px > 0.0 && static_cast<double>(at_limit) > p.at_limit_share * n)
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
