#include "mvnav/mount_calibration.hpp"

#include "mvnav/error.hpp"
#include "mvnav/pose2.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

namespace mvnav {
namespace {

/// Median of |e| of a 2-D isotropic Gaussian residual is sigma * sqrt(2 ln 2).
constexpr double kMedianToSigma2d = 1.0 / 1.1774100225154747;
constexpr double kHalfPi = std::numbers::pi / 2;
/// Trial mount angles stay inside CameraSetup's +-45 degrees (with room for the derivative steps).
constexpr double kMaxMountAngleRad = 0.78;
constexpr double kMinPitchRad = 0.02;
/// Steps of the numeric derivatives: central differences, so the error is O(eps^2) and the
/// rounding error ~1e-16 * 300 px / eps stays far below 1e-6 of the derivative.
constexpr double kAngleEps = 1e-6;     // rad
constexpr double kLengthEps = 1e-6;    // m or unit heights
/// A Levenberg-Marquardt step below this (rad, m, unit heights) ends the fit.
constexpr double kConvergedStep = 1e-10;
/// ... and at max_iterations a step below this still counts (the reweighting's last wobble).
constexpr double kLooseStep = 1e-7;

/// One usable vector: its measured point now and where its content was in the previous frame.
struct Obs {
  Eigen::Vector2d cur_px;
  Eigen::Vector2d ref_px;
  int frame = 0;  ///< index of its measured frame (Observations)
};

/// The usable vectors of a run, grouped by measured frame (fields carrying a measurement).
struct Observations {
  std::vector<Obs> obs;
  std::vector<int> field_of;           ///< measured frame -> index of its field
  std::vector<std::size_t> begin{0};   ///< measured frame k owns obs[begin[k], begin[k + 1])
  [[nodiscard]] int frames() const noexcept { return static_cast<int>(field_of.size()); }
  [[nodiscard]] std::span<const Obs> frame(int k) const noexcept {
    const auto b = begin[static_cast<std::size_t>(k)];
    return std::span<const Obs>(obs).subspan(b, begin[static_cast<std::size_t>(k) + 1] - b);
  }
};

[[nodiscard]] bool carries_measurement(const MotionField& f) noexcept {
  return f.type() != PictureType::kI && !(f.empty() && f.type() == PictureType::kUnknown);
}

/// True when the vector's block touches the frame's left, right or bottom edge.
[[nodiscard]] bool on_border(const BlockVector& v, int width_px, int height_px) noexcept {
  return v.dst_x - v.w / 2 <= 0 || v.dst_x + v.w / 2 >= width_px || v.dst_y + v.h / 2 >= height_px;
}

/// True when the vector's reference block stays within the frame (encoders clip the others).
[[nodiscard]] bool reference_inside(const BlockVector& v, int width_px, int height_px, double tol_px) noexcept {
  const Eigen::Vector2d r = v.reference_px();
  const double hw = v.w / 2.0;
  const double hh = v.h / 2.0;
  return r.x() - hw >= -tol_px && r.x() + hw <= width_px + tol_px && r.y() - hh >= -tol_px &&
         r.y() + hh <= height_px + tol_px;
}

Observations collect(std::span<const MotionField> fields, const CameraSetup& setup, const MountCalibrationParams& p) {
  Observations out;
  std::vector<Obs> frame;
  for (std::size_t fi = 0; fi < fields.size(); ++fi) {
    const MotionField& f = fields[fi];
    if (f.width_px() != setup.width_px || f.height_px() != setup.height_px)
      throw ConfigError(fmt::format("mount calibration: field {} is {}x{}, the camera setup's frame {}x{}",
                                    f.frame_index(), f.width_px(), f.height_px(), setup.width_px, setup.height_px));
    if (!carries_measurement(f)) continue;
    frame.clear();
    const double top_px = p.eval_top_fraction * f.height_px();
    const bool centroids = f.has_centroids();
    const auto vectors = f.vectors();
    for (std::size_t i = 0; i < vectors.size(); ++i) {
      const BlockVector& v = vectors[i];
      if (v.direction() != RefDirection::kPast || v.dst_y < top_px) continue;
      if (!reference_inside(v, f.width_px(), f.height_px(), p.leaving_tolerance_px)) continue;
      if (!p.use_border_blocks && on_border(v, f.width_px(), f.height_px())) continue;
      Eigen::Vector2d cur = v.center_px();
      if (centroids) cur += Eigen::Vector2d(f.centroids()[i].dx_px, f.centroids()[i].dy_px);
      frame.push_back({cur, cur + v.motion_px(), out.frames()});
    }
    if (static_cast<int>(frame.size()) < p.min_vectors) continue;
    out.field_of.push_back(static_cast<int>(fi));
    out.obs.insert(out.obs.end(), frame.begin(), frame.end());
    out.begin.push_back(out.obs.size());
  }
  return out;
}

/// The observations of some measured frames only (re-indexed), for the split-half check.
Observations subset(const Observations& all, std::span<const int> frames) {
  Observations out;
  for (int k : frames) {
    for (Obs o : all.frame(k)) {
      o.frame = out.frames();
      out.obs.push_back(o);
    }
    out.field_of.push_back(all.field_of[static_cast<std::size_t>(k)]);
    out.begin.push_back(out.obs.size());
  }
  return out;
}

/// Where a point of the current robot frame lies in the previous one after a constant (v, w)
/// step of arc length s turning by w: T_prev_cur p = R(w) p + chord(s, w).
[[nodiscard]] Eigen::Vector2d arc_prev(const Eigen::Vector2d& p, double s, double w) noexcept {
  const double c = std::cos(w);
  const double sn = std::sin(w);
  double ax = s;
  double ay = 0.0;
  if (std::abs(w) < 1e-6) {  // series: exact to rounding for the angles of one frame
    ax = s * (1.0 - w * w / 6.0);
    ay = s * w / 2.0;
  } else {
    ax = s * sn / w;
    ay = s * (1.0 - c) / w;
  }
  return {c * p.x() - sn * p.y() + ax, sn * p.x() + c * p.y() + ay};
}

[[nodiscard]] Eigen::Vector2d rotate(double a, const Eigen::Vector2d& p) noexcept {
  const double c = std::cos(a);
  const double s = std::sin(a);
  return {c * p.x() - s * p.y(), s * p.x() + c * p.y()};
}

/// A motion model: the global parameters g and one parameter q_k per measured frame predict
/// where each observation's point was in the previous frame.
class Model {
 public:
  virtual ~Model() = default;
  [[nodiscard]] virtual bool admissible(const Eigen::VectorXd& g) const = 0;
  /// pred[i]: predicted reference pixel of observation i; ok[i] = 0 where there is none.
  virtual void predict(const Eigen::VectorXd& g, const Eigen::VectorXd& q, std::vector<Eigen::Vector2d>& pred,
                       std::vector<std::uint8_t>& ok) = 0;
};

/// The camera at unit height on the foot point, mounted as g = (pitch, roll, yaw[, ...]).
CameraSetup unit_setup(const CameraSetup& base, const Eigen::VectorXd& g) {
  CameraSetup s = base;
  s.height_m = 1.0;
  s.offset_m = 0.0;
  s.lateral_offset_m = 0.0;
  s.axis_distance_m = g(0) >= kHalfPi - 1e-12 ? 0.0 : 1.0 / std::tan(g(0));
  s.roll_rad = g(1);
  s.yaw_rad = g(2);
  return s;
}

/// Straight drive: g = (pitch, roll, yaw[, curvature per unit height]), q_k = the frame's step
/// in unit heights. Floor points at unit height relative to the camera's foot point.
class StraightModel final : public Model {
 public:
  StraightModel(const Observations& ob, const CameraSetup& base, const Eigen::Vector2d& centre_unit)
      : ob_(ob), base_(base), centre_(centre_unit) {}
  /// The curvature used while g has no fourth entry (the split-half fits keep the full fit's).
  void fix_curvature(double curvature_per_unit) { fixed_curvature_ = curvature_per_unit; }
  /// The joint fit of both drives: frames from `first` on are a turn in place (q = their
  /// rotation about the centre), and g = (pitch, roll, yaw, centre x, centre y[, curvature]),
  /// the centre in unit heights.
  void turn_from(int first) { turn_from_ = first; }

  [[nodiscard]] bool admissible(const Eigen::VectorXd& g) const override {
    const bool angles = g(0) >= kMinPitchRad && g(0) <= kHalfPi && std::abs(g(1)) <= kMaxMountAngleRad &&
                        std::abs(g(2)) <= kMaxMountAngleRad;
    if (joint()) return angles && g.segment<2>(3).norm() < 30.0 && (g.size() < 6 || std::abs(g(5)) < 1.0);
    return angles && (g.size() < 4 || std::abs(g(3)) < 1.0);
  }

  void predict(const Eigen::VectorXd& g, const Eigen::VectorXd& q, std::vector<Eigen::Vector2d>& pred,
               std::vector<std::uint8_t>& ok) override {
    place(g);
    const std::size_t n = ob_.obs.size();
    pred.resize(n);
    ok.assign(n, 0);
    if (!camera_) return;
    const Eigen::Index ci = joint() ? 5 : 3;  // where the curvature is, when fitted
    const double curvature = g.size() > ci ? g(ci) : fixed_curvature_;
    const Eigen::Vector2d c = joint() ? Eigen::Vector2d(g.segment<2>(3)) : centre_;
    for (std::size_t i = 0; i < n; ++i) {
      if (!floor_[i]) continue;
      const int k = ob_.obs[i].frame;
      const Eigen::Vector2d p = *floor_[i] + c;
      const Eigen::Vector2d prev =
          (k >= turn_from_ ? Eigen::Vector2d(rotate(q(k), p)) : arc_prev(p, q(k), curvature * q(k))) - c;
      const auto px = camera_->project_robot({prev.x(), prev.y(), 0.0});
      if (!px) continue;
      pred[i] = *px;
      ok[i] = 1;
    }
  }

 private:
  [[nodiscard]] bool joint() const noexcept { return turn_from_ != std::numeric_limits<int>::max(); }
  /// The floor points of the measured points for mount g (kept while g stays the same).
  void place(const Eigen::VectorXd& g) {
    const Eigen::Vector3d angles = g.head<3>();
    if (placed_ && angles == angles_) return;
    placed_ = true;
    angles_ = angles;
    floor_.assign(ob_.obs.size(), std::nullopt);
    camera_.reset();
    try {
      camera_.emplace(unit_setup(base_, g));
    } catch (const ConfigError&) {
      return;  // no view of the floor at these angles: nothing predicted
    }
    for (std::size_t i = 0; i < ob_.obs.size(); ++i) floor_[i] = camera_->floor_point_robot(ob_.obs[i].cur_px);
  }

  const Observations& ob_;
  CameraSetup base_;
  Eigen::Vector2d centre_;
  double fixed_curvature_ = 0.0;
  int turn_from_ = std::numeric_limits<int>::max();
  bool placed_ = false;
  Eigen::Vector3d angles_ = Eigen::Vector3d::Zero();
  std::optional<CameraModel> camera_;
  std::vector<std::optional<Eigen::Vector2d>> floor_;
};

/// Turn in place: g = the rotation centre c (the foot point in the robot frame), q_k = the
/// frame's rotation; floor points in m relative to the foot point.
class TurnModel final : public Model {
 public:
  TurnModel(const Observations& ob, const CameraModel& camera) : ob_(ob), camera_(camera) {
    floor_.reserve(ob.obs.size());
    for (const Obs& o : ob.obs) floor_.push_back(camera.floor_point_robot(o.cur_px));
  }
  [[nodiscard]] bool admissible(const Eigen::VectorXd& g) const override { return g.norm() < 10.0; }
  void predict(const Eigen::VectorXd& g, const Eigen::VectorXd& q, std::vector<Eigen::Vector2d>& pred,
               std::vector<std::uint8_t>& ok) override {
    const std::size_t n = ob_.obs.size();
    pred.resize(n);
    ok.assign(n, 0);
    const Eigen::Vector2d c = g.head<2>();
    for (std::size_t i = 0; i < n; ++i) {
      if (!floor_[i]) continue;
      const Eigen::Vector2d prev = rotate(q(ob_.obs[i].frame), *floor_[i] + c) - c;
      const auto px = camera_.project_robot({prev.x(), prev.y(), 0.0});
      if (!px) continue;
      pred[i] = *px;
      ok[i] = 1;
    }
  }

 private:
  const Observations& ob_;
  const CameraModel& camera_;
  std::vector<std::optional<Eigen::Vector2d>> floor_;
};

/// Normal equations of the weighted least squares in (g, q): [A B; B^T diag(D)], gradient (a, d).
struct Normal {
  Eigen::MatrixXd A;
  Eigen::MatrixXd B;
  Eigen::VectorXd D;
  Eigen::VectorXd a;
  Eigen::VectorXd d;
};

struct Fit {
  Eigen::VectorXd g;
  Eigen::VectorXd q;
  Normal normal;                      ///< at the solution, undamped, final weights
  Eigen::MatrixXd cov_g;              ///< covariance of g (frame parameters marginalised)
  std::vector<Eigen::Vector2d> pred;  ///< at the solution
  std::vector<std::uint8_t> ok;
  std::vector<double> weight;         ///< final robust weight / sigma^2 of each observation
  std::vector<double> sigma_px;       ///< each frame's robust residual sigma
  int iterations = 0;
  bool converged = false;
};

/// Levenberg-Marquardt over (g, q) with the per-frame parameters eliminated (Schur
/// complement), reweighted each iteration with a Cauchy loss on each frame's robust sigma.
class Solver {
 public:
  Solver(Model& model, const Observations& ob, const MountCalibrationParams& p, Eigen::VectorXd g_eps, double q_eps)
      : model_(model), ob_(ob), p_(p), g_eps_(std::move(g_eps)), q_eps_(q_eps) {}

  [[nodiscard]] Fit solve(Eigen::VectorXd g, Eigen::VectorXd q) {
    Fit fit;
    std::vector<Eigen::Vector2d> pred, trial;
    std::vector<std::uint8_t> ok, trial_ok;
    model_.predict(g, q, pred, ok);
    double lambda = 1e-4;
    double last_step = std::numeric_limits<double>::infinity();
    for (int it = 0; it < p_.max_iterations; ++it) {
      weigh(pred, ok, fit.weight, fit.sigma_px);
      const Normal n = linearise(g, q, pred, ok, fit.weight);
      const double c0 = cost(pred, ok, fit.weight, pred, ok);
      bool accepted = false;
      for (int tries = 0; tries < 12 && !accepted; ++tries, lambda *= 10.0) {
        Eigen::VectorXd dg, dq;
        if (!damped_step(n, lambda, dg, dq)) continue;
        const Eigen::VectorXd g1 = g + dg;
        const Eigen::VectorXd q1 = q + dq;
        if (!model_.admissible(g1)) continue;
        model_.predict(g1, q1, trial, trial_ok);
        if (cost(trial, trial_ok, fit.weight, pred, ok) > c0) continue;
        accepted = true;
        last_step = std::max(dg.lpNorm<Eigen::Infinity>(), dq.size() ? dq.lpNorm<Eigen::Infinity>() : 0.0);
        g = g1;
        q = q1;
        std::swap(pred, trial);
        std::swap(ok, trial_ok);
        lambda = std::max(lambda * 0.01, 1e-10);  // * 10 by the loop
      }
      fit.iterations = it + 1;
      // No step lowers the cost: at the minimum (to rounding).
      if (!accepted || last_step < kConvergedStep) {
        fit.converged = true;
        break;
      }
    }
    if (!fit.converged) fit.converged = last_step < kLooseStep;
    weigh(pred, ok, fit.weight, fit.sigma_px);
    fit.normal = linearise(g, q, pred, ok, fit.weight);
    fit.cov_g = marginal_covariance(fit.normal);
    fit.g = std::move(g);
    fit.q = std::move(q);
    fit.pred = std::move(pred);
    fit.ok = std::move(ok);
    return fit;
  }

 private:
  void weigh(const std::vector<Eigen::Vector2d>& pred, const std::vector<std::uint8_t>& ok, std::vector<double>& w,
             std::vector<double>& sigma) const {
    w.assign(ob_.obs.size(), 0.0);
    sigma.assign(static_cast<std::size_t>(ob_.frames()), p_.min_sigma_px);
    std::vector<double> norms;
    for (int k = 0; k < ob_.frames(); ++k) {
      norms.clear();
      const std::size_t b = ob_.begin[static_cast<std::size_t>(k)];
      const std::size_t e = ob_.begin[static_cast<std::size_t>(k) + 1];
      for (std::size_t i = b; i < e; ++i)
        if (ok[i]) norms.push_back((ob_.obs[i].ref_px - pred[i]).norm());
      if (norms.empty()) continue;
      auto mid = norms.begin() + static_cast<std::ptrdiff_t>(norms.size() / 2);
      std::nth_element(norms.begin(), mid, norms.end());
      const double s = std::max(p_.min_sigma_px, *mid * kMedianToSigma2d);
      sigma[static_cast<std::size_t>(k)] = s;
      const double cs = p_.cauchy_c * s;
      for (std::size_t i = b; i < e; ++i) {
        if (!ok[i]) continue;
        const double u2 = (ob_.obs[i].ref_px - pred[i]).squaredNorm() / (cs * cs);
        w[i] = 1.0 / (s * s * (1.0 + u2));
      }
    }
  }

  /// Weighted squared residuals; an observation the trial cannot predict counts as before.
  [[nodiscard]] double cost(const std::vector<Eigen::Vector2d>& pred, const std::vector<std::uint8_t>& ok,
                            const std::vector<double>& w, const std::vector<Eigen::Vector2d>& before,
                            const std::vector<std::uint8_t>& ok_before) const {
    double c = 0.0;
    for (std::size_t i = 0; i < ob_.obs.size(); ++i) {
      if (ok[i])
        c += w[i] * (ob_.obs[i].ref_px - pred[i]).squaredNorm();
      else if (ok_before[i])
        c += w[i] * (ob_.obs[i].ref_px - before[i]).squaredNorm();
    }
    return c;
  }

  /// Predictions at g with parameter j moved by `delta` (nullopt when outside the model's range).
  bool predict_moved(const Eigen::VectorXd& g, const Eigen::VectorXd& q, int j, double delta,
                     std::vector<Eigen::Vector2d>& pred, std::vector<std::uint8_t>& ok) {
    if (j < 0) {
      model_.predict(g, (q.array() + delta).matrix(), pred, ok);
      return true;
    }
    Eigen::VectorXd gm = g;
    gm(j) += delta;
    if (!model_.admissible(gm)) return false;
    model_.predict(gm, q, pred, ok);
    return true;
  }

  /// Jacobian column of parameter j (-1: every frame's q at once, as each observation depends
  /// on its own frame's q only), by central differences (one-sided at the range's edge).
  void column(const Eigen::VectorXd& g, const Eigen::VectorXd& q, int j, double eps,
              const std::vector<Eigen::Vector2d>& pred, const std::vector<std::uint8_t>& ok,
              std::vector<Eigen::Vector2d>& col, std::vector<std::uint8_t>& col_ok) {
    std::vector<Eigen::Vector2d> plus, minus;
    std::vector<std::uint8_t> ok_plus, ok_minus;
    const bool has_plus = predict_moved(g, q, j, eps, plus, ok_plus);
    const bool has_minus = predict_moved(g, q, j, -eps, minus, ok_minus);
    const std::size_t n = ob_.obs.size();
    col.assign(n, Eigen::Vector2d::Zero());
    col_ok.assign(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
      if (!ok[i]) continue;
      // d(residual)/dx = -d(prediction)/dx.
      if (has_plus && has_minus && ok_plus[i] && ok_minus[i])
        col[i] = -(plus[i] - minus[i]) / (2.0 * eps);
      else if (has_plus && ok_plus[i])
        col[i] = -(plus[i] - pred[i]) / eps;
      else if (has_minus && ok_minus[i])
        col[i] = -(pred[i] - minus[i]) / eps;
      else
        continue;
      col_ok[i] = 1;
    }
  }

  Normal linearise(const Eigen::VectorXd& g, const Eigen::VectorXd& q, const std::vector<Eigen::Vector2d>& pred,
                   const std::vector<std::uint8_t>& ok, const std::vector<double>& w) {
    const int G = static_cast<int>(g.size());
    const int K = ob_.frames();
    const std::size_t n = ob_.obs.size();
    std::vector<std::vector<Eigen::Vector2d>> jg(static_cast<std::size_t>(G));
    std::vector<std::uint8_t> use(ok);
    std::vector<std::uint8_t> col_ok;
    for (int j = 0; j < G; ++j) {
      column(g, q, j, g_eps_(j), pred, ok, jg[static_cast<std::size_t>(j)], col_ok);
      for (std::size_t i = 0; i < n; ++i) use[i] = use[i] && col_ok[i];
    }
    std::vector<Eigen::Vector2d> jq;
    column(g, q, -1, q_eps_, pred, ok, jq, col_ok);
    Normal nm{Eigen::MatrixXd::Zero(G, G), Eigen::MatrixXd::Zero(G, K), Eigen::VectorXd::Zero(K),
              Eigen::VectorXd::Zero(G), Eigen::VectorXd::Zero(K)};
    Eigen::VectorXd row_x(G), row_y(G);
    for (std::size_t i = 0; i < n; ++i) {
      if (!use[i] || !col_ok[i] || w[i] == 0.0) continue;
      const int k = ob_.obs[i].frame;
      const Eigen::Vector2d r = ob_.obs[i].ref_px - pred[i];
      for (int j = 0; j < G; ++j) {
        row_x(j) = jg[static_cast<std::size_t>(j)][i].x();
        row_y(j) = jg[static_cast<std::size_t>(j)][i].y();
      }
      nm.A.noalias() += w[i] * (row_x * row_x.transpose() + row_y * row_y.transpose());
      nm.B.col(k).noalias() += w[i] * (row_x * jq[i].x() + row_y * jq[i].y());
      nm.D(k) += w[i] * jq[i].squaredNorm();
      nm.a.noalias() += w[i] * (row_x * r.x() + row_y * r.y());
      nm.d(k) += w[i] * jq[i].dot(r);
    }
    return nm;
  }

  /// The Schur-reduced system in g: (A - B D^-1 B^T) and its right-hand side, damped by lambda.
  static bool damped_step(const Normal& n, double lambda, Eigen::VectorXd& dg, Eigen::VectorXd& dq) {
    const Eigen::Index G = n.A.rows();
    const Eigen::Index K = n.D.size();
    Eigen::MatrixXd S = n.A;
    S.diagonal() += lambda * n.A.diagonal() + Eigen::VectorXd::Constant(G, 1e-300);
    Eigen::VectorXd rhs = -n.a;
    Eigen::VectorXd dd = n.D * (1.0 + lambda);
    for (Eigen::Index k = 0; k < K; ++k) {
      if (!(dd(k) > 0.0)) continue;
      S.noalias() -= n.B.col(k) * n.B.col(k).transpose() / dd(k);
      rhs.noalias() += n.B.col(k) * (n.d(k) / dd(k));
    }
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(S);
    if (ldlt.info() != Eigen::Success) return false;
    dg = ldlt.solve(rhs);
    dq = Eigen::VectorXd::Zero(K);
    for (Eigen::Index k = 0; k < K; ++k)
      if (dd(k) > 0.0) dq(k) = (-n.d(k) - n.B.col(k).dot(dg)) / dd(k);
    return dg.allFinite() && dq.allFinite();
  }

  static Eigen::MatrixXd marginal_covariance(const Normal& n) {
    Eigen::MatrixXd S = n.A;
    for (Eigen::Index k = 0; k < n.D.size(); ++k)
      if (n.D(k) > 0.0) S.noalias() -= n.B.col(k) * n.B.col(k).transpose() / n.D(k);
    const Eigen::FullPivLU<Eigen::MatrixXd> lu(S);
    if (!lu.isInvertible())
      return Eigen::MatrixXd::Constant(S.rows(), S.cols(), std::numeric_limits<double>::infinity());
    return lu.inverse();
  }

  Model& model_;
  const Observations& ob_;
  const MountCalibrationParams& p_;
  Eigen::VectorXd g_eps_;
  double q_eps_;
};

/// Smallest eigenvalue of the correlation matrix of a covariance: ~0 when two parameters
/// cannot be told apart.
[[nodiscard]] double min_correlation_eigenvalue(const Eigen::MatrixXd& cov) {
  if (!cov.allFinite()) return 0.0;
  const Eigen::VectorXd sd = cov.diagonal().cwiseMax(0.0).cwiseSqrt();
  if ((sd.array() <= 0.0).any()) return 0.0;
  const Eigen::MatrixXd corr = sd.cwiseInverse().asDiagonal() * cov * sd.cwiseInverse().asDiagonal();
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(corr).eigenvalues().minCoeff();
}

/// RMS residual of the inliers and their count (among observations [first, last)).
std::pair<double, int> inlier_rms(const Observations& ob, const Fit& fit, double inlier_sigma, std::size_t first = 0,
                                  std::size_t last = std::numeric_limits<std::size_t>::max()) {
  double sum = 0.0;
  int n = 0;
  for (std::size_t i = first; i < std::min(last, ob.obs.size()); ++i) {
    if (!fit.ok[i]) continue;
    const double e2 = (ob.obs[i].ref_px - fit.pred[i]).squaredNorm();
    const double s = fit.sigma_px[static_cast<std::size_t>(ob.obs[i].frame)] * inlier_sigma;
    if (e2 >= s * s) continue;
    sum += e2;
    ++n;
  }
  return {n > 0 ? std::sqrt(sum / n) : 0.0, n};
}

/// RMS image displacement the fitted motion predicts in frame k, px.
[[nodiscard]] double model_motion_px(const Observations& ob, const Fit& fit, int k) {
  double sum = 0.0;
  int n = 0;
  const std::size_t b = ob.begin[static_cast<std::size_t>(k)];
  for (std::size_t i = b; i < ob.begin[static_cast<std::size_t>(k) + 1]; ++i) {
    if (!fit.ok[i]) continue;
    sum += (fit.pred[i] - ob.obs[i].cur_px).squaredNorm();
    ++n;
  }
  return n > 0 ? std::sqrt(sum / n) : 0.0;
}

/// One frame's free rigid motion prev = R(theta) cur + t of floor points (m, camera foot
/// point frame), fitted robustly on reprojection residuals.
struct RigidStep {
  bool ok = false;
  double theta_rad = 0.0;
  Eigen::Vector2d t_m = Eigen::Vector2d::Zero();
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();  ///< of (theta, tx, ty)
};

/// Closed-form (Procrustes) start of fit_rigid(): floor points of both ends, equal weights.
[[nodiscard]] std::optional<RigidStep> procrustes(const CameraModel& cam, std::span<const Obs> obs) {
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> pairs;
  for (const Obs& o : obs) {
    const auto a = cam.floor_point_robot(o.cur_px);
    const auto b = cam.floor_point_robot(o.ref_px);
    if (a && b) pairs.emplace_back(*a, *b);
  }
  if (pairs.size() < 3) return std::nullopt;
  Eigen::Vector2d ma = Eigen::Vector2d::Zero(), mb = Eigen::Vector2d::Zero();
  for (const auto& [a, b] : pairs) ma += a, mb += b;
  ma /= static_cast<double>(pairs.size());
  mb /= static_cast<double>(pairs.size());
  double sc = 0.0, ss = 0.0;
  for (const auto& [a, b] : pairs) {
    const Eigen::Vector2d u = a - ma, v = b - mb;
    sc += u.dot(v);
    ss += u.x() * v.y() - u.y() * v.x();
  }
  RigidStep r;
  r.ok = true;
  r.theta_rad = std::atan2(ss, sc);
  r.t_m = mb - rotate(r.theta_rad, ma);
  return r;
}

RigidStep fit_rigid(const CameraModel& cam, std::span<const Obs> obs, const RigidStep& start,
                    const MountCalibrationParams& p) {
  std::vector<std::optional<Eigen::Vector2d>> floor;
  for (const Obs& o : obs) floor.push_back(cam.floor_point_robot(o.cur_px));
  auto predict = [&](const Eigen::Vector3d& x, std::size_t i) -> std::optional<Eigen::Vector2d> {
    if (!floor[i]) return std::nullopt;
    const Eigen::Vector2d q = rotate(x(0), *floor[i]) + x.tail<2>();
    return cam.project_robot({q.x(), q.y(), 0.0});
  };
  Eigen::Vector3d x(start.theta_rad, start.t_m.x(), start.t_m.y());
  const double eps[3] = {kAngleEps, kLengthEps, kLengthEps};
  RigidStep out;
  std::vector<double> norms;
  for (int it = 0; it < 20; ++it) {
    Eigen::Matrix3d N = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    norms.clear();
    std::vector<std::optional<Eigen::Vector2d>> pred(obs.size());
    for (std::size_t i = 0; i < obs.size(); ++i)
      if ((pred[i] = predict(x, i))) norms.push_back((obs[i].ref_px - *pred[i]).norm());
    if (norms.size() < 3) return out;
    auto mid = norms.begin() + static_cast<std::ptrdiff_t>(norms.size() / 2);
    std::nth_element(norms.begin(), mid, norms.end());
    const double s = std::max(p.min_sigma_px, *mid * kMedianToSigma2d);
    for (std::size_t i = 0; i < obs.size(); ++i) {
      if (!pred[i]) continue;
      Eigen::Matrix<double, 2, 3> J;
      bool good = true;
      for (int j = 0; j < 3 && good; ++j) {
        Eigen::Vector3d xp = x, xm = x;
        xp(j) += eps[j];
        xm(j) -= eps[j];
        const auto a = predict(xp, i), c = predict(xm, i);
        good = a && c;
        if (good) J.col(j) = -(*a - *c) / (2.0 * eps[j]);
      }
      if (!good) continue;
      const Eigen::Vector2d r = obs[i].ref_px - *pred[i];
      const double w = 1.0 / (s * s * (1.0 + r.squaredNorm() / (p.cauchy_c * p.cauchy_c * s * s)));
      N.noalias() += w * J.transpose() * J;
      b.noalias() += w * J.transpose() * r;
    }
    const Eigen::FullPivLU<Eigen::Matrix3d> lu(N);
    if (!lu.isInvertible()) return out;
    const Eigen::Vector3d dx = -lu.solve(b);
    x += dx;
    out.cov = lu.inverse();
    if (dx.lpNorm<Eigen::Infinity>() < kConvergedStep) break;
  }
  out.ok = x.allFinite();
  out.theta_rad = x(0);
  out.t_m = x.tail<2>();
  return out;
}

/// The camera on its foot point (offsets 0), metric: floor points relative to the foot point.
[[nodiscard]] CameraSetup foot_setup(CameraSetup s) {
  s.offset_m = 0.0;
  s.lateral_offset_m = 0.0;
  return s;
}

}  // namespace

const char* to_string(CalibrationStatus status) noexcept {
  switch (status) {
    case CalibrationStatus::kOk: return "ok";
    case CalibrationStatus::kTooFewFrames: return "too few frames";
    case CalibrationStatus::kTooShort: return "too short";
    case CalibrationStatus::kNotStraight: return "not straight";
    case CalibrationStatus::kTurnTooSmall: return "turn too small";
    case CalibrationStatus::kNotInPlace: return "not in place";
    case CalibrationStatus::kDegenerate: return "degenerate";
    case CalibrationStatus::kNoConvergence: return "no convergence";
  }
  return "?";
}

void MountCalibrationParams::validate() const {
  auto positive = [](const char* name, double v) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw ConfigError(fmt::format("mount calibration: {} must be a positive finite number, got {}", name, v));
  };
  if (!(eval_top_fraction >= 0.0 && eval_top_fraction < 1.0))
    throw ConfigError(fmt::format("mount calibration: eval_top_fraction must be in [0, 1), got {}", eval_top_fraction));
  if (min_vectors < 3)
    throw ConfigError(fmt::format("mount calibration: min_vectors must be at least 3, got {}", min_vectors));
  if (!(leaving_tolerance_px >= 0.0) || !std::isfinite(leaving_tolerance_px))
    throw ConfigError(
        fmt::format("mount calibration: leaving_tolerance_px must be >= 0, got {}", leaving_tolerance_px));
  if (min_moving_frames < 2)
    throw ConfigError(
        fmt::format("mount calibration: min_moving_frames must be at least 2, got {}", min_moving_frames));
  if (max_iterations < 1)
    throw ConfigError(fmt::format("mount calibration: max_iterations must be at least 1, got {}", max_iterations));
  positive("min_motion_px", min_motion_px);
  positive("min_distance_m", min_distance_m);
  positive("max_heading_change_rad", max_heading_change_rad);
  positive("max_lateral_deviation", max_lateral_deviation);
  positive("min_turn_rad", min_turn_rad);
  positive("max_centre_drift_m", max_centre_drift_m);
  positive("max_centre_shift_m", max_centre_shift_m);
  positive("cauchy_c", cauchy_c);
  positive("min_sigma_px", min_sigma_px);
  positive("inlier_sigma", inlier_sigma);
}

namespace {

/// Each field's step from the measured frames' q: fields without a measurement inside the
/// drive are interpolated between their measured neighbours, those before the first or after
/// the last measured field are 0. Returns the sum; `weights` = d(sum)/d(q_k).
double total_step(const Observations& ob, const Eigen::VectorXd& q, Eigen::VectorXd& weights, int& interpolated) {
  weights = Eigen::VectorXd::Zero(ob.frames());
  interpolated = 0;
  double sum = 0.0;
  for (int k = 0; k < ob.frames(); ++k) {
    sum += q(k);
    weights(k) += 1.0;
    if (k == 0) continue;
    const int a = ob.field_of[static_cast<std::size_t>(k) - 1];
    const int b = ob.field_of[static_cast<std::size_t>(k)];
    for (int j = a + 1; j < b; ++j) {
      const double f = static_cast<double>(j - a) / (b - a);
      sum += (1.0 - f) * q(k - 1) + f * q(k);
      weights(k - 1) += 1.0 - f;
      weights(k) += f;
      ++interpolated;
    }
  }
  return sum;
}

/// Variance of sum_k a_k q_k, with the global parameters' covariance `cov_g` (possibly widened):
/// cov(q) = D^-1 + D^-1 B^T cov_g B D^-1 (the Schur complement's inverse, block q).
double linear_variance(const Normal& n, const Eigen::MatrixXd& cov_g, const Eigen::VectorXd& a) {
  double v = 0.0;
  Eigen::VectorXd u = Eigen::VectorXd::Zero(n.A.rows());
  for (Eigen::Index k = 0; k < n.D.size(); ++k) {
    if (!(n.D(k) > 0.0)) continue;
    v += a(k) * a(k) / n.D(k);
    u += n.B.col(k) * (a(k) / n.D(k));
  }
  return v + u.dot(cov_g * u);
}

/// Each measured frame's forward step at unit height under the starting mount: the median
/// floor displacement along x (a start for the fit, robust to bad vectors).
Eigen::VectorXd initial_steps(const Observations& ob, const CameraSetup& unit) {
  const CameraModel cam(unit);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(ob.frames());
  std::vector<double> dx;
  for (int k = 0; k < ob.frames(); ++k) {
    dx.clear();
    for (const Obs& o : ob.frame(k)) {
      const auto a = cam.floor_point_robot(o.cur_px);
      const auto b = cam.floor_point_robot(o.ref_px);
      if (a && b) dx.push_back(b->x() - a->x());
    }
    if (dx.empty()) continue;
    auto mid = dx.begin() + static_cast<std::ptrdiff_t>(dx.size() / 2);
    std::nth_element(dx.begin(), mid, dx.end());
    q(k) = *mid;
  }
  return q;
}

Fit solve_straight(const Observations& ob, const CameraSetup& initial, const Eigen::VectorXd& g0,
                   const Eigen::VectorXd& q0, const Eigen::Vector2d& centre_unit, double fixed_curvature,
                   const MountCalibrationParams& p) {
  StraightModel model(ob, initial, centre_unit);
  model.fix_curvature(fixed_curvature);
  Solver solver(model, ob, p, Eigen::VectorXd::Constant(g0.size(), kAngleEps), kLengthEps);
  return solver.solve(g0, q0);
}

/// Half the difference of (pitch, roll, yaw) fitted on the first and the second half of the
/// moving frames (the curvature held at the full fit's): a spread the fit's covariance
/// cannot see (errors that persist over frames).
Eigen::Vector3d half_spread(const Observations& ob, const Fit& full, const CameraSetup& initial,
                            const Eigen::Vector2d& centre_unit, std::span<const int> moving,
                            const MountCalibrationParams& p) {
  const std::size_t half = moving.size() / 2;
  Eigen::Vector3d angles[2];
  for (int h = 0; h < 2; ++h) {
    const auto part = h == 0 ? moving.first(half) : moving.subspan(half);
    const Observations sub = subset(ob, part);
    Eigen::VectorXd q0(sub.frames());
    for (std::size_t i = 0; i < part.size(); ++i) q0(static_cast<Eigen::Index>(i)) = full.q(part[i]);
    const double curvature = full.g.size() > 3 ? full.g(3) : 0.0;
    const Fit f = solve_straight(sub, initial, full.g.head<3>(), q0, centre_unit, curvature, p);
    angles[h] = f.g.head<3>();
  }
  return (angles[0] - angles[1]).cwiseAbs() / 2.0;
}

/// Heading change and largest distance from the chord of the camera's path over the drive,
/// from free rigid fits of each measured frame (metric camera on its foot point).
std::pair<double, double> path_shape(const Observations& ob, const Fit& fit, const CameraSetup& metric, double height_m,
                                     const MountCalibrationParams& p) {
  const CameraModel cam(foot_setup(metric));
  Pose2 pose;
  double heading = 0.0;
  std::vector<Eigen::Vector2d> path{Eigen::Vector2d::Zero()};
  for (int k = 0; k < ob.frames(); ++k) {
    RigidStep start;
    start.t_m = {fit.q(k) * height_m, 0.0};
    const RigidStep st = fit_rigid(cam, ob.frame(k), start, p);
    if (!st.ok) continue;
    heading += st.theta_rad;
    pose = compose(pose, Pose2{st.t_m.x(), st.t_m.y(), st.theta_rad});
    path.emplace_back(pose.x_m, pose.y_m);
  }
  const Eigen::Vector2d chord = path.back() - path.front();
  double deviation = 0.0;
  if (chord.norm() > 1e-9) {
    const Eigen::Vector2d dir = chord.normalized();
    for (const Eigen::Vector2d& q : path) {
      const Eigen::Vector2d d = q - path.front();
      deviation = std::max(deviation, std::abs(dir.x() * d.y() - dir.y() * d.x()));
    }
  }
  return {heading, deviation};
}

/// The measured frames whose fitted motion moves the image by at least min_motion_px.
std::vector<int> moving_frames(const Observations& ob, const Fit& fit, const MountCalibrationParams& p) {
  std::vector<int> moving;
  for (int k = 0; k < ob.frames(); ++k)
    if (model_motion_px(ob, fit, k) >= p.min_motion_px) moving.push_back(k);
  return moving;
}

template <class Estimate>
Estimate refuse(Estimate est, CalibrationStatus status, std::string detail) {
  est.status = status;
  est.detail = std::move(detail);
  return est;
}

/// The estimate's uncertainties: the fit's, widened to the split-half spread, and the height's
/// from the total step (which the pitch shares).
void straight_sigmas(MountEstimate& est, const Observations& ob, const Fit& fit, const Eigen::Vector3d& spread,
                     double sum_unit, const Eigen::VectorXd& weights, double height_m) {
  const Eigen::Index G = fit.g.size();
  Eigen::VectorXd widen = Eigen::VectorXd::Ones(G);
  for (int j = 0; j < 3; ++j) {
    const double s = std::sqrt(std::max(0.0, fit.cov_g(j, j)));
    if (s > 0.0 && spread(j) > s) widen(j) = spread(j) / s;
  }
  const Eigen::MatrixXd cov = widen.asDiagonal() * fit.cov_g * widen.asDiagonal();
  est.covariance = fit.cov_g.topLeftCorner<3, 3>();
  est.sigma.pitch_rad = std::sqrt(std::max(0.0, cov(0, 0)));
  est.sigma.roll_rad = std::sqrt(std::max(0.0, cov(1, 1)));
  est.sigma.yaw_rad = std::sqrt(std::max(0.0, cov(2, 2)));
  const double var_sum = linear_variance(fit.normal, cov, weights);
  est.sigma.height_m = height_m * std::sqrt(std::max(0.0, var_sum)) / std::abs(sum_unit);
  (void)ob;
}

}  // namespace

namespace {

/// What the joint fit starts from: a stage's observations and fit.
struct StageState {
  Observations ob;
  Fit fit;
  Eigen::Vector3d spread = Eigen::Vector3d::Zero();  ///< straight: the split-half spread of the angles
};

MountEstimate straight_stage(std::span<const MotionField> fields, const CameraSetup& initial, double distance_m,
                             const MountCalibrationParams& p, StageState* state) {
  p.validate();
  initial.validate();
  if (!(distance_m > 0.0) || !std::isfinite(distance_m))
    throw ConfigError(fmt::format("mount calibration: the distance driven must be a positive number of metres, got {}",
                                  distance_m));
  MountEstimate est;
  est.setup = initial;
  est.frames = static_cast<int>(fields.size());
  const Observations ob = collect(fields, initial, p);
  est.frames_used = ob.frames();
  est.vectors = static_cast<int>(ob.obs.size());
  if (distance_m < p.min_distance_m)
    return refuse(est, CalibrationStatus::kTooShort,
                  fmt::format("a straight drive of {:.1f} cm is too short: at least {:.1f} cm are needed",
                              distance_m * 100, p.min_distance_m * 100));
  if (ob.frames() < p.min_moving_frames)
    return refuse(est, CalibrationStatus::kTooFewFrames,
                  fmt::format("only {} of the {} frames have {} usable vectors below row {:.0f}; at least {} needed",
                              ob.frames(), fields.size(), p.min_vectors, p.eval_top_fraction * initial.height_px,
                              p.min_moving_frames));
  Eigen::VectorXd g0(p.fit_curvature ? 4 : 3);
  g0.head<3>() << std::clamp(initial.pitch_rad(), kMinPitchRad, kHalfPi), initial.roll_rad, initial.yaw_rad;
  if (p.fit_curvature) g0(3) = 0.0;
  const Eigen::Vector2d centre_m(initial.offset_m, initial.lateral_offset_m);
  Fit fit = solve_straight(ob, initial, g0, initial_steps(ob, unit_setup(initial, g0)),
                           centre_m / initial.height_m, 0.0, p);
  Eigen::VectorXd weights;
  double sum = total_step(ob, fit.q, weights, est.frames_interpolated);
  // The curvature's lever arm is the offset in unit heights: again with the height found.
  if (p.fit_curvature && fit.converged && std::abs(sum) > 0.0) {
    fit = solve_straight(ob, initial, fit.g, fit.q, centre_m * std::abs(sum) / distance_m, 0.0, p);
    sum = total_step(ob, fit.q, weights, est.frames_interpolated);
  }
  est.iterations = fit.iterations;
  std::tie(est.rms_px, est.inliers) = inlier_rms(ob, fit, p.inlier_sigma);
  const std::vector<int> moving = moving_frames(ob, fit, p);
  est.moving_frames = static_cast<int>(moving.size());
  if (est.moving_frames < p.min_moving_frames)
    return refuse(est, CalibrationStatus::kTooShort,
                  fmt::format("the image moved by {} px or more in only {} frames; at least {} moving frames needed",
                              p.min_motion_px, est.moving_frames, p.min_moving_frames));
  if (!fit.converged)
    return refuse(est, CalibrationStatus::kNoConvergence,
                  fmt::format("the fit did not converge in {} iterations", fit.iterations));
  if (min_correlation_eigenvalue(fit.cov_g.topLeftCorner<3, 3>()) < 1e-6)
    return refuse(est, CalibrationStatus::kDegenerate,
                  fmt::format("pitch, roll and mount yaw cannot be told apart from this drive (the camera looks down "
                              "at {:.1f} deg; straight down, roll and yaw are the same rotation)",
                              rad_to_deg(fit.g(0))));
  const double height_m = distance_m / std::abs(sum);
  est.curvature_per_m = p.fit_curvature ? fit.g(3) / height_m : 0.0;
  CameraSetup& s = est.setup;
  s.height_m = height_m;
  s.set_pitch_rad(std::min(fit.g(0), kHalfPi));
  s.roll_rad = fit.g(1);
  s.yaw_rad = fit.g(2);
  const Eigen::Vector2d centre_unit = centre_m / height_m;
  const Eigen::Vector3d spread = half_spread(ob, fit, initial, centre_unit, moving, p);
  straight_sigmas(est, ob, fit, spread, sum, weights, height_m);
  std::tie(est.heading_change_rad, est.lateral_deviation_m) = path_shape(ob, fit, s, height_m, p);
  if (std::abs(est.heading_change_rad) > p.max_heading_change_rad)
    return refuse(est, CalibrationStatus::kNotStraight,
                  fmt::format("not a straight drive: the heading changed by {:.2f} deg (at most {:.2f} deg allowed)",
                              rad_to_deg(est.heading_change_rad), rad_to_deg(p.max_heading_change_rad)));
  if (est.lateral_deviation_m > p.max_lateral_deviation * distance_m)
    return refuse(est, CalibrationStatus::kNotStraight,
                  fmt::format("not a straight drive: the path left the straight line by {:.2f} cm (at most {:.2f} cm "
                              "allowed over {:.1f} cm)",
                              est.lateral_deviation_m * 100, p.max_lateral_deviation * distance_m * 100,
                              distance_m * 100));
  est.status = CalibrationStatus::kOk;
  if (state != nullptr) *state = StageState{ob, fit, spread};
  return est;
}

}  // namespace

MountEstimate calibrate_mount_straight(std::span<const MotionField> fields, const CameraSetup& initial,
                                       double distance_m, const MountCalibrationParams& p) {
  return straight_stage(fields, initial, distance_m, p, nullptr);
}

namespace {

/// The rotation centre that best explains every frame's free rigid step as a rotation about
/// it: t_k = (R_k - I) c, weighted by each step's translation covariance.
std::optional<Eigen::Vector2d> centre_from_steps(std::span<const RigidStep> steps) {
  Eigen::Matrix2d N = Eigen::Matrix2d::Zero();
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  for (const RigidStep& st : steps) {
    if (!st.ok) continue;
    const double c = std::cos(st.theta_rad) - 1.0;
    const double s = std::sin(st.theta_rad);
    Eigen::Matrix2d M;
    M << c, -s, s, c;
    const Eigen::Matrix2d cov_t = st.cov.bottomRightCorner<2, 2>();
    if (!(cov_t.determinant() > 0.0)) continue;
    const Eigen::Matrix2d W = cov_t.inverse();
    N.noalias() += M.transpose() * W * M;
    b.noalias() += M.transpose() * W * st.t_m;
  }
  if (!(N.determinant() > 1e-12 * N.squaredNorm())) return std::nullopt;
  return Eigen::Vector2d(N.inverse() * b);
}

/// Farthest the rotation centre got from its start: each frame's step less the rotation about c.
double centre_drift_m(std::span<const RigidStep> steps, const Eigen::Vector2d& c) {
  Pose2 pose;
  double drift = 0.0;
  for (const RigidStep& st : steps) {
    if (!st.ok) continue;
    const Eigen::Vector2d u = st.t_m - (rotate(st.theta_rad, c) - c);
    pose = compose(pose, Pose2{u.x(), u.y(), st.theta_rad});
    drift = std::max(drift, std::hypot(pose.x_m, pose.y_m));
  }
  return drift;
}

Fit solve_turn(const Observations& ob, const CameraSetup& mount, const Eigen::VectorXd& c0, const Eigen::VectorXd& q0,
               const MountCalibrationParams& p) {
  const CameraModel cam(foot_setup(mount));
  TurnModel model(ob, cam);
  Solver solver(model, ob, p, Eigen::VectorXd::Constant(2, kLengthEps), kAngleEps);
  return solver.solve(c0, q0);
}

/// The mount's share of the centre's covariance: the fit again with the height, pitch, roll
/// and yaw each one sigma off (independently), the centre's shifts summed as outer products.
Eigen::Matrix2d mount_share(const Observations& ob, const CameraSetup& mount, const MountSigma& sigma, const Fit& fit,
                            const MountCalibrationParams& p) {
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  const double pitch = mount.pitch_rad();
  // One sigma toward the horizon for the pitch when one sigma down would pass the nadir.
  const double pitch_step = pitch + sigma.pitch_rad <= kHalfPi ? sigma.pitch_rad : -sigma.pitch_rad;
  const double steps[4] = {sigma.height_m, pitch_step, sigma.roll_rad, sigma.yaw_rad};
  for (int j = 0; j < 4; ++j) {
    const double d = steps[j];
    if (!(d != 0.0) || !std::isfinite(d)) continue;
    CameraSetup m = mount;
    try {
      if (j == 0) {
        m.height_m += d;
        m.set_pitch_rad(pitch);
      } else if (j == 1) {
        m.set_pitch_rad(pitch + d);
      } else if (j == 2) {
        m.roll_rad += d;
      } else {
        m.yaw_rad += d;
      }
      m.validate();
    } catch (const ConfigError&) {
      continue;  // one sigma off leaves the valid mounts: no share from it
    }
    const Fit moved = solve_turn(ob, m, fit.g, fit.q, p);
    const Eigen::Vector2d shift = moved.g.head<2>() - fit.g.head<2>();
    cov.noalias() += shift * shift.transpose();
  }
  return cov;
}

CentreEstimate turn_stage(std::span<const MotionField> fields, const CameraSetup& mount,
                          const MountCalibrationParams& p, const MountSigma* mount_sigma, StageState* state) {
  p.validate();
  mount.validate();
  CentreEstimate est;
  est.setup = mount;
  est.frames = static_cast<int>(fields.size());
  const Observations ob = collect(fields, mount, p);
  est.frames_used = ob.frames();
  est.vectors = static_cast<int>(ob.obs.size());
  if (ob.frames() < 2)
    return refuse(est, CalibrationStatus::kTooFewFrames,
                  fmt::format("only {} of the {} frames have {} usable vectors below row {:.0f}", ob.frames(),
                              fields.size(), p.min_vectors, p.eval_top_fraction * mount.height_px));
  const CameraModel cam(foot_setup(mount));
  std::vector<RigidStep> steps(static_cast<std::size_t>(ob.frames()));
  Eigen::VectorXd q0 = Eigen::VectorXd::Zero(ob.frames());
  for (int k = 0; k < ob.frames(); ++k) {
    const auto start = procrustes(cam, ob.frame(k));
    if (!start) continue;
    RigidStep& st = steps[static_cast<std::size_t>(k)];
    st = fit_rigid(cam, ob.frame(k), *start, p);
    if (st.ok) q0(k) = st.theta_rad;
  }
  Eigen::VectorXd weights;
  int interpolated = 0;
  est.turn_rad = total_step(ob, q0, weights, interpolated);
  if (std::abs(est.turn_rad) < p.min_turn_rad)
    return refuse(est, CalibrationStatus::kTurnTooSmall,
                  fmt::format("the turn measured {:.1f} deg; at least {:.1f} deg are needed", rad_to_deg(est.turn_rad),
                              rad_to_deg(p.min_turn_rad)));
  const auto c0 = centre_from_steps(steps);
  if (!c0)
    return refuse(est, CalibrationStatus::kDegenerate, "the frames' rotations do not determine a rotation centre");
  const Fit fit = solve_turn(ob, mount, *c0, q0, p);
  est.iterations = fit.iterations;
  std::tie(est.rms_px, est.inliers) = inlier_rms(ob, fit, p.inlier_sigma);
  est.turn_rad = total_step(ob, fit.q, weights, interpolated);
  if (!fit.converged)
    return refuse(est, CalibrationStatus::kNoConvergence,
                  fmt::format("the fit did not converge in {} iterations", fit.iterations));
  const Eigen::Vector2d c = fit.g.head<2>();
  est.covariance = fit.cov_g.topLeftCorner<2, 2>();
  if (mount_sigma != nullptr) est.covariance += mount_share(ob, mount, *mount_sigma, fit, p);
  est.offset_sigma_m = std::sqrt(std::max(0.0, est.covariance(0, 0)));
  est.lateral_offset_sigma_m = std::sqrt(std::max(0.0, est.covariance(1, 1)));
  est.setup.offset_m = c.x();
  est.setup.lateral_offset_m = c.y();
  est.centre_drift_m = centre_drift_m(steps, c);
  if (est.centre_drift_m > p.max_centre_drift_m)
    return refuse(est, CalibrationStatus::kNotInPlace,
                  fmt::format("not a turn in place: the rotation centre moved {:.2f} cm during the turn (at most "
                              "{:.2f} cm allowed; turning while driving?)",
                              est.centre_drift_m * 100, p.max_centre_drift_m * 100));
  const double shift = (c - Eigen::Vector2d(mount.offset_m, mount.lateral_offset_m)).norm();
  if (shift > p.max_centre_shift_m)
    return refuse(est, CalibrationStatus::kNotInPlace,
                  fmt::format("the rotation centre came out {:.1f} cm from the configured one (offset {:.1f} cm, "
                              "lateral {:.1f} cm; at most {:.1f} cm allowed): driving on an arc while turning looks "
                              "like a turn about a point off to the side",
                              shift * 100, c.x() * 100, c.y() * 100, p.max_centre_shift_m * 100));
  est.status = CalibrationStatus::kOk;
  if (state != nullptr) *state = StageState{ob, fit, Eigen::Vector3d::Zero()};
  return est;
}

}  // namespace

CentreEstimate calibrate_rotation_centre(std::span<const MotionField> fields, const CameraSetup& mount,
                                         const MountCalibrationParams& p, const MountSigma* mount_sigma) {
  return turn_stage(fields, mount, p, mount_sigma, nullptr);
}

namespace {

/// The two drives' observations as one problem: the turn's frames after the straight's.
Observations merge(const Observations& a, const Observations& b) {
  Observations out = a;
  for (Obs o : b.obs) {
    o.frame += a.frames();
    out.obs.push_back(o);
  }
  for (int k = 0; k < b.frames(); ++k) {
    out.field_of.push_back(b.field_of[static_cast<std::size_t>(k)]);
    out.begin.push_back(out.begin.back() + b.frame(k).size());
  }
  return out;
}

/// Covariance of the centre (entries 3, 4) once the angles' (0..2) is widened from the fit's:
/// the centre follows the angles by its regression on them, C_ca C_aa^-1.
Eigen::Matrix2d widened_centre_cov(const Eigen::MatrixXd& fit_cov, const Eigen::Matrix3d& widened_angles) {
  const Eigen::Matrix3d caa = fit_cov.topLeftCorner<3, 3>();
  const Eigen::Matrix<double, 2, 3> cca = fit_cov.block<2, 3>(3, 0);
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(caa);
  Eigen::Matrix2d c = fit_cov.block<2, 2>(3, 3);
  if (!lu.isInvertible()) return c;
  const Eigen::Matrix<double, 2, 3> reg = cca * lu.inverse();
  return c + reg * (widened_angles - caa) * reg.transpose();
}

/// Both drives in one fit (MountCalibrationParams::joint_fit), from the separate fits: the
/// turn adds its view of the pitch and roll, and the centre moves with them. Refines `cal`;
/// false (cal untouched) when the fit does not converge.
bool joint_refine(const StageState& st, const StageState& tu, const CameraSetup& initial, double distance_m,
                  const MountCalibrationParams& p, MountCalibration& cal) {
  const Observations both = merge(st.ob, tu.ob);
  const int k1 = st.ob.frames();
  const Eigen::Index G = p.fit_curvature ? 6 : 5;
  Eigen::VectorXd g0(G);
  g0.head<3>() = st.fit.g.head<3>();
  g0.segment<2>(3) = Eigen::Vector2d(cal.setup.offset_m, cal.setup.lateral_offset_m) / cal.mount.setup.height_m;
  if (G == 6) g0(5) = st.fit.g(3);
  Eigen::VectorXd q0(both.frames());
  q0 << st.fit.q, tu.fit.q;
  StraightModel model(both, initial, Eigen::Vector2d::Zero());
  model.turn_from(k1);
  Solver solver(model, both, p, Eigen::VectorXd::Constant(G, kAngleEps), kLengthEps);
  const Fit fit = solver.solve(g0, q0);
  Eigen::VectorXd a;
  int interpolated = 0;
  const double sum = total_step(st.ob, fit.q.head(k1), a, interpolated);
  if (!fit.converged || !(std::abs(sum) > 0.0) || !fit.cov_g.allFinite()) return false;
  const double h = distance_m / std::abs(sum);
  MountEstimate& m = cal.mount;
  m.setup.height_m = h;
  m.setup.set_pitch_rad(std::min(fit.g(0), kHalfPi));
  m.setup.roll_rad = fit.g(1);
  m.setup.yaw_rad = fit.g(2);
  m.curvature_per_m = G == 6 ? fit.g(5) / h : 0.0;
  m.iterations = fit.iterations;
  std::tie(m.rms_px, m.inliers) = inlier_rms(both, fit, p.inlier_sigma, 0, st.ob.obs.size());
  // The fit's covariance, its angles widened to the straight drive's split-half spread.
  Eigen::VectorXd widen = Eigen::VectorXd::Ones(G);
  for (int j = 0; j < 3; ++j)
    if (const double sd = std::sqrt(std::max(0.0, fit.cov_g(j, j))); sd > 0.0 && st.spread(j) > sd)
      widen(j) = st.spread(j) / sd;
  const Eigen::MatrixXd cov = widen.asDiagonal() * fit.cov_g * widen.asDiagonal();
  m.covariance = fit.cov_g.topLeftCorner<3, 3>();
  m.sigma.pitch_rad = std::sqrt(std::max(0.0, cov(0, 0)));
  m.sigma.roll_rad = std::sqrt(std::max(0.0, cov(1, 1)));
  m.sigma.yaw_rad = std::sqrt(std::max(0.0, cov(2, 2)));
  Eigen::VectorXd weights = Eigen::VectorXd::Zero(both.frames());
  weights.head(k1) = a;
  m.sigma.height_m = h * std::sqrt(std::max(0.0, linear_variance(fit.normal, cov, weights))) / std::abs(sum);
  // The centre in metres: c = c_unit h; its covariance from both factors (taken independent).
  const Eigen::Vector2d cu = fit.g.segment<2>(3);
  CentreEstimate& ce = *cal.centre;
  ce.covariance = h * h * widened_centre_cov(fit.cov_g, cov.topLeftCorner<3, 3>()) +
                  cu * cu.transpose() * (m.sigma.height_m * m.sigma.height_m);
  ce.offset_sigma_m = std::sqrt(std::max(0.0, ce.covariance(0, 0)));
  ce.lateral_offset_sigma_m = std::sqrt(std::max(0.0, ce.covariance(1, 1)));
  ce.turn_rad = total_step(tu.ob, fit.q.tail(tu.ob.frames()), a, interpolated);
  ce.iterations = fit.iterations;
  std::tie(ce.rms_px, ce.inliers) = inlier_rms(both, fit, p.inlier_sigma, st.ob.obs.size());
  ce.setup = m.setup;
  ce.setup.offset_m = cu.x() * h;
  ce.setup.lateral_offset_m = cu.y() * h;
  cal.setup = ce.setup;
  return true;
}

}  // namespace

MountCalibration calibrate_mount(std::span<const MotionField> straight, std::span<const MotionField> turn,
                                 const CameraSetup& initial, double distance_m, const MountCalibrationParams& params,
                                 int rounds) {
  if (rounds < 1) throw ConfigError(fmt::format("mount calibration: rounds must be at least 1, got {}", rounds));
  MountCalibration out;
  CameraSetup guess = initial;
  StageState st, tu;
  for (int r = 0; r < rounds; ++r) {
    out.mount = straight_stage(straight, guess, distance_m, params, &st);
    out.setup = out.mount.setup;
    if (out.mount.status != CalibrationStatus::kOk || turn.empty()) break;
    out.centre = turn_stage(turn, out.mount.setup, params, &out.mount.sigma, &tu);
    if (out.centre->status != CalibrationStatus::kOk) break;
    out.setup = out.centre->setup;
    // The next round starts from this one's result; the straight fit keeps the lens as given.
    guess = out.setup;
  }
  if (out.ok() && out.centre && params.joint_fit) (void)joint_refine(st, tu, initial, distance_m, params, out);
  return out;
}

}  // namespace mvnav
