#include "mvnav/planar.hpp"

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

[[nodiscard]] bool reference_leaves(const BlockVector& bv, int width_px, int height_px) noexcept {
  const Eigen::Vector2d ref = bv.reference_px();
  const double hw = bv.w / 2.0;
  const double hh = bv.h / 2.0;
  return ref.x() - hw < 0.0 || ref.x() + hw > width_px || ref.y() - hh < 0.0 || ref.y() + hh > height_px;
}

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
  if (!(stop_threshold_m >= 0.0) || !std::isfinite(stop_threshold_m))
    throw ConfigError(fmt::format("planar: stop_threshold_m must be >= 0, got {}", stop_threshold_m));
}

PlanarEstimator::PlanarEstimator(const PlanarParams& params) : params_(params) { params_.validate(); }

PlanarStep estimate_planar(const MotionField& field, const LookupTable& lut, const PlanarParams& params) {
  PlanarEstimator est(params);
  return est.estimate(field, lut);
}

PlanarStep PlanarEstimator::estimate(const MotionField& field, const LookupTable& lut) {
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

  // 1. Usable vectors -> floor point pairs.
  points_.clear();
  const double v_top = p.eval_top_fraction * field.height_px();
  int at_limit = 0;
  for (const BlockVector& bv : field.vectors()) {
    if (bv.direction() != RefDirection::kPast) continue;
    if (bv.dst_y < v_top) continue;
    if (p.drop_leaving_blocks && reference_leaves(bv, field.width_px(), field.height_px())) continue;
    const Eigen::Vector2d ref = bv.reference_px();
    const auto q_cur = lut.floor_point_robot(bv.center_px());
    const auto q_prev = lut.floor_point_robot(ref);
    if (!q_cur || !q_prev) continue;
    // Floor scale at the reference (where the sub-pel error sits): the floor displacement
    // of one pixel down the column and one pixel along the row, RMS. Measured with the
    // thesis rig (320x240, centre column): the row term is 8.7 mm/px at v = 104 (1.47 m)
    // and 2.4 mm/px at the bottom row v = 232 (0.88 m), the column term 2.3 and 1.2 mm/px;
    // the RMS scale goes 6.4 -> 1.9 mm/px, so the same quarter-pel error is 3.4x larger on
    // the floor at the top of the area, and 1/scale^2 weighs the bottom rows 11.5x more.
    // (Roughly 1/distance^3 here; 1/distance^2 would under-weight the near rows.)
    const auto q_down = lut.floor_point_robot(ref + Eigen::Vector2d(0.0, 1.0));
    const auto g = lut.lateral_m_per_px(ref.y());
    double scale = 0.0;
    if (q_down && g) {
      const double dv = (*q_down - *q_prev).norm();
      scale = std::sqrt(0.5 * (dv * dv + *g * *g));
    } else if (g) {
      scale = *g;
    }
    if (!(scale > 0.0) || !std::isfinite(scale)) continue;
    Point pt;
    pt.cur = *q_cur;
    pt.prev = *q_prev;
    pt.prior_w = p.scale_weighting ? 1.0 / (scale * scale) : 1.0 / (0.004 * 0.004);
    pt.w = pt.prior_w;
    pt.sqrt_prior_w = std::sqrt(pt.prior_w);
    points_.push_back(pt);
    if (p.search_range_px > 0.0) {
      const Eigen::Vector2d m = bv.motion_px();
      if (std::max(std::abs(m.x()), std::abs(m.y())) >= p.search_range_px - 1.0) ++at_limit;
    }
  }
  const std::size_t n = points_.size();
  step.used = static_cast<int>(n);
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
  auto residual_px = [](const Point& pt, const Rigid& r) {
    return (pt.prev - r.apply(pt.cur)).norm() * pt.sqrt_prior_w;
  };
  auto median_e = [this]() {
    scratch_.clear();
    for (const Point& pt : points_) scratch_.push_back(pt.e);
    const auto mid = scratch_.begin() + static_cast<std::ptrdiff_t>(scratch_.size() / 2);
    std::nth_element(scratch_.begin(), mid, scratch_.end());
    return *mid;
  };

  // Degeneracy of the point set: spread of the current floor points.
  {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const Point& pt : points_) mean += pt.cur;
    mean /= static_cast<double>(n);
    double spread = 0.0;
    for (const Point& pt : points_) spread = std::max(spread, (pt.cur - mean).squaredNorm());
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
    // Truncated quadratic (MSAC) cost; stops early once it exceeds `bound`.
    auto cost = [&](const Rigid& r, double bound) {
      double c = 0.0;
      for (const Point& pt : points_) {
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
    for (int it = 0; it < p.ransac_iterations; ++it) {
      const std::size_t i = next(n);
      const std::size_t j = next(n);
      if (i == j) continue;
      const Eigen::Vector2d a = points_[j].cur - points_[i].cur;
      const Eigen::Vector2d b = points_[j].prev - points_[i].prev;
      if (a.squaredNorm() < 1e-4) continue;  // closer than 1 cm: a poor angle
      const double yaw = std::atan2(a.x() * b.y() - a.y() * b.x(), a.x() * b.x() + a.y() * b.y());
      Rigid r = make_rigid(yaw, Eigen::Vector2d::Zero());
      r.t = 0.5 * (points_[i].prev + points_[j].prev) - r.apply(0.5 * (points_[i].cur + points_[j].cur));
      const double c = cost(r, best);
      if (c < best) {
        best = c;
        model = r;
      }
    }
  }

  // 3. IRLS, Cauchy loss on the pixel-equivalent residual, sigma from the median |e|.
  double sigma = p.min_sigma_px;
  for (int it = 0; it < p.irls_iterations; ++it) {
    for (Point& pt : points_) pt.e = residual_px(pt, model);
    sigma = std::max(p.min_sigma_px, median_e() * kMedianToSigma2d);
    const double cs = p.cauchy_c * sigma;
    for (Point& pt : points_) {
      const double u = pt.e / cs;
      pt.w = pt.prior_w / (1.0 + u * u);
    }
    Rigid next_model;
    if (!procrustes(next_model)) {
      step.status = PlanarStatus::kDegenerate;
      return step;
    }
    const double dyaw = std::abs(next_model.yaw - model.yaw);
    const double dt = (next_model.t - model.t).norm();
    model = next_model;
    step.iterations = it + 1;
    if (dyaw < 1e-10 && dt < 1e-10) break;  // 1e-10 m / rad: far below any tolerance
  }
  for (Point& pt : points_) pt.e = residual_px(pt, model);
  sigma = std::max(p.min_sigma_px, median_e() * kMedianToSigma2d);

  // 4. Covariance: sigma^2 (J^T W J)^-1, residual r = q_prev - (R q_cur + t) in m, weights in
  // 1/m^2 (prior) times the Cauchy weight, so sigma is in pixel-equivalent units.
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  const double cs = p.cauchy_c * sigma;
  int inliers = 0;
  for (const Point& pt : points_) {
    const double u = pt.e / cs;
    const double w = pt.prior_w / (1.0 + u * u);
    // dr/d(tx, ty, yaw) = -[I | perp(R q)], perp(x, y) = (-y, x).
    const double rx = model.c * pt.cur.x() - model.s * pt.cur.y();
    const double ry = model.s * pt.cur.x() + model.c * pt.cur.y();
    const Eigen::Vector3d jx(1.0, 0.0, -ry);
    const Eigen::Vector3d jy(0.0, 1.0, rx);
    H.noalias() += w * (jx * jx.transpose() + jy * jy.transpose());
    if (pt.e < p.inlier_sigma * sigma) ++inliers;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  eig.computeDirect(H);
  const Eigen::Vector3d ev = eig.eigenvalues();
  if (!(ev(2) > 0.0) || ev(0) < p.degenerate_ratio * ev(2)) {
    step.status = PlanarStatus::kDegenerate;
    return step;
  }
  step.covariance = sigma * sigma * H.inverse();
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

PlanarOdometry::PlanarOdometry(const CameraSetup& setup, const PlanarParams& params)
    : lut_(setup), estimator_(params) {
  last_.dominant = MotionClass::kStop;
}

const PlanarStep& PlanarOdometry::update(const MotionField& field) {
  PlanarStep s = estimator_.estimate(field, lut_);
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

}  // namespace mvnav
