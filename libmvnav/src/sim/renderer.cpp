#include "mvnav/sim/renderer.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace mvnav::sim {

namespace {

// Per-sample modes of the general (non-plain) render path.
enum : std::uint8_t { kUpper = 0, kLower = 1, kBeyond = 2, kFace = 3, kSky = 4, kRect0 = 5 };
constexpr std::size_t kMaxRects = 250 - kRect0;

void check_unit(float v, const char* what) {
  if (!(v >= 0.0f && v <= 1.0f)) throw ConfigError(fmt::format("{} must be in [0, 1], got {}", what, v));
}

/// Floor-plane (z = plane_z) point of a pixel and the floor-plane derivatives of that point
/// along u and v (m per px), all in the robot frame. False when the ray misses the plane.
/// With ray d(u, v) = R [(u - cx)/fx, (v - cy)/fy, 1] and P = C + t d, t = (z - Cz)/dz:
/// dP/du = t (d_u - (d_u.z / d.z) d), d_u = R col 0 / fx (likewise for v).
bool floor_jacobian(const CameraModel& cam, const Eigen::Vector2d& px, double plane_z, Eigen::Vector2d& p,
                    Eigen::Vector2d& du, Eigen::Vector2d& dv) {
  const auto hit = cam.intersect_plane_robot(px, plane_z);
  if (!hit) return false;
  if (cam.distorts()) {  // central differences over half a pixel: the footprint needs no more
    const auto u0 = cam.intersect_plane_robot(px - Eigen::Vector2d(0.25, 0.0), plane_z);
    const auto u1 = cam.intersect_plane_robot(px + Eigen::Vector2d(0.25, 0.0), plane_z);
    const auto v0 = cam.intersect_plane_robot(px - Eigen::Vector2d(0.0, 0.25), plane_z);
    const auto v1 = cam.intersect_plane_robot(px + Eigen::Vector2d(0.0, 0.25), plane_z);
    if (!u0 || !u1 || !v0 || !v1) return false;
    p = hit->head<2>();
    du = 2.0 * (*u1 - *u0).head<2>();
    dv = 2.0 * (*v1 - *v0).head<2>();
    return true;
  }
  const Eigen::Vector3d d = *cam.ray_robot(px);
  const double t = (plane_z - cam.position_robot_m().z()) / d.z();
  const Eigen::Vector3d d_u = cam.R_robot_camera().col(0) / cam.fx_px();
  const Eigen::Vector3d d_v = cam.R_robot_camera().col(1) / cam.fy_px();
  const Eigen::Vector3d j_u = t * (d_u - (d_u.z() / d.z()) * d);
  const Eigen::Vector3d j_v = t * (d_v - (d_v.z() / d.z()) * d);
  p = hit->head<2>();
  du = j_u.head<2>();
  dv = j_v.head<2>();
  return true;
}

}  // namespace

void RenderQuality::validate() const {
  if (samples_u < 1 || samples_u > 8)
    throw ConfigError(fmt::format("render quality: samples across a pixel must be in 1..8, got {}", samples_u));
  if (max_samples_v < 1 || max_samples_v > 32)
    throw ConfigError(fmt::format("render quality: max samples down a pixel must be in 1..32, got {}", max_samples_v));
}

void FloorEdge::validate() const {
  if (!std::isfinite(distance_m))
    throw ConfigError(fmt::format("floor edge: distance must be a finite number of metres, got {}", distance_m));
  if (!std::isfinite(angle_rad)) throw ConfigError("floor edge: angle must be finite");
  if (kind == EdgeKind::kDrop && (!(drop_m > 0.0) || !std::isfinite(drop_m)))
    throw ConfigError(fmt::format("floor edge: drop depth must be a positive number of metres, got {}", drop_m));
  check_unit(lower_gain, "floor edge: lower floor gain");
  check_unit(void_reflectance, "floor edge: void reflectance");
  check_unit(paper_reflectance, "floor edge: paper reflectance");
  check_unit(face_reflectance, "floor edge: face reflectance");
}

double FloorEdge::signed_distance_m(const Eigen::Vector2d& p_start_m, double camera_offset_m) const noexcept {
  const double nx = std::cos(angle_rad);
  const double ny = std::sin(angle_rad);
  return distance_m - (nx * (p_start_m.x() - camera_offset_m) + ny * p_start_m.y());
}

void FloorRect::validate() const {
  if (!std::isfinite(center_x_m) || !std::isfinite(center_y_m) || !std::isfinite(angle_rad))
    throw ConfigError("floor rectangle: centre and angle must be finite");
  if (!(length_m > 0.0) || !(width_m > 0.0) || !std::isfinite(length_m) || !std::isfinite(width_m))
    throw ConfigError(fmt::format("floor rectangle: length and width must be positive metres, got {} x {}", length_m,
                                  width_m));
  check_unit(reflectance, "floor rectangle: reflectance");
}

bool FloorRect::contains(double x_m, double y_m) const noexcept {
  const double c = std::cos(angle_rad);
  const double s = std::sin(angle_rad);
  const double dx = x_m - center_x_m;
  const double dy = y_m - center_y_m;
  return std::abs(c * dx + s * dy) <= 0.5 * length_m && std::abs(-s * dx + c * dy) <= 0.5 * width_m;
}

void SceneParams::validate() const {
  camera.validate();
  quality.validate();
  if (edge) edge->validate();
  if (rects.size() > kMaxRects)
    throw ConfigError(fmt::format("scene: at most {} floor rectangles, got {}", kMaxRects, rects.size()));
  for (const FloorRect& r : rects) r.validate();
  check_unit(sky_reflectance, "scene: sky reflectance");
}

FloorRenderer::FloorRenderer(const SceneParams& scene, std::shared_ptr<const Surface> surface)
    : scene_(scene), camera_(scene.camera), surface_(std::move(surface)) {
  scene_.validate();
  if (!surface_) throw ConfigError("floor renderer: no surface");
  width_ = scene_.camera.width_px;
  height_ = scene_.camera.height_px;
  const int nu = scene_.quality.samples_u;
  const bool drop = scene_.edge && scene_.edge->kind == EdgeKind::kDrop;
  const double lower_z = drop ? -scene_.edge->drop_m : 0.0;

  row_begin_.resize(static_cast<std::size_t>(height_) + 1);
  row_spp_.resize(static_cast<std::size_t>(height_));
  row_has_sky_.assign(static_cast<std::size_t>(height_), 0);
  std::size_t total = 0;
  for (int r = 0; r < height_; ++r) {
    // Anisotropy of the row's floor footprint at the image centre column: how much longer
    // a pixel's footprint is down the image than across it. Samples down the pixel follow
    // it (see RenderQuality for the rule and what it does to the pixel's response).
    Eigen::Vector2d p, du, dv;
    int nv = scene_.quality.max_samples_v;
    if (floor_jacobian(camera_, {0.5 * width_, r + 0.5}, 0.0, p, du, dv)) {
      const double aniso = dv.norm() / std::max(du.norm(), 1e-12);
      nv = static_cast<int>(std::lround(0.5 * nu * aniso));
    }
    nv = std::clamp(nv, 1, scene_.quality.max_samples_v);
    row_spp_[static_cast<std::size_t>(r)] = nu * nv;
    row_begin_[static_cast<std::size_t>(r)] = total;
    total += static_cast<std::size_t>(width_) * static_cast<std::size_t>(nu * nv);
  }
  row_begin_[static_cast<std::size_t>(height_)] = total;

  rx_.resize(total);
  ry_.resize(total);
  rkey_.resize(total);
  sky_.assign(total, 0);
  if (drop) {
    lx_.resize(total);
    ly_.resize(total);
    lkey_.resize(total);
  }
  std::size_t max_row = 0;
  for (int r = 0; r < height_; ++r) {
    const int spp = row_spp_[static_cast<std::size_t>(r)];
    const int nv = spp / nu;
    std::size_t k = row_begin_[static_cast<std::size_t>(r)];
    max_row = std::max(max_row, row_begin_[static_cast<std::size_t>(r) + 1] - k);
    for (int c = 0; c < width_; ++c) {
      for (int b = 0; b < nv; ++b) {
        for (int a = 0; a < nu; ++a, ++k) {
          // Stratified grid over the pixel square [c, c+1) x [r, r+1).
          const Eigen::Vector2d px(c + (a + 0.5) / nu, r + (b + 0.5) / nv);
          Eigen::Vector2d p, du, dv;
          if (!floor_jacobian(camera_, px, 0.0, p, du, dv)) {
            sky_[k] = 1;
            row_has_sky_[static_cast<std::size_t>(r)] = 1;
            rx_[k] = ry_[k] = 0.0f;
            rkey_[k] = surface_->filter_key(0.0f);
            if (drop) {
              lx_[k] = ly_[k] = 0.0f;
              lkey_[k] = rkey_[k];
            }
            continue;
          }
          // The sample stands for a (1/nu) x (1/nv) px cell; filter over its larger side.
          const double foot = std::max(du.norm() / nu, dv.norm() / nv);
          rx_[k] = static_cast<float>(p.x());
          ry_[k] = static_cast<float>(p.y());
          rkey_[k] = surface_->filter_key(static_cast<float>(foot));
          if (drop) {
            // A ray that reaches z = 0 also reaches the lower plane, further out.
            floor_jacobian(camera_, px, lower_z, p, du, dv);
            lx_[k] = static_cast<float>(p.x());
            ly_[k] = static_cast<float>(p.y());
            lkey_[k] = surface_->filter_key(static_cast<float>(std::max(du.norm() / nu, dv.norm() / nv)));
          }
        }
      }
    }
  }
  for (const FloorRect& rc : scene_.rects)
    rects_.push_back({static_cast<float>(rc.center_x_m), static_cast<float>(rc.center_y_m),
                      static_cast<float>(std::cos(rc.angle_rad)), static_cast<float>(std::sin(rc.angle_rad)),
                      static_cast<float>(0.5 * rc.length_m), static_cast<float>(0.5 * rc.width_m)});
  wx_.resize(max_row);
  wy_.resize(max_row);
  wkey_.resize(max_row);
  val_.resize(max_row);
  mode_.resize(max_row);
}

int FloorRenderer::samples_per_pixel(int v) const noexcept {
  if (v < 0 || v >= height_) return 0;
  return row_spp_[static_cast<std::size_t>(v)];
}

void FloorRenderer::render(const Pose2& pose, std::vector<float>& out) { render(std::span<const Pose2>(&pose, 1), out); }

void FloorRenderer::render(std::span<const Pose2> poses, std::vector<float>& out) {
  out.assign(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_), 0.0f);
  if (poses.empty()) return;
  const float weight = 1.0f / static_cast<float>(poses.size());
  for (const Pose2& p : poses) render_add(p, weight, out);
}

void FloorRenderer::render_add(const Pose2& pose, float weight, std::vector<float>& acc) {
  const float c = static_cast<float>(std::cos(pose.yaw_rad));
  const float s = static_cast<float>(std::sin(pose.yaw_rad));
  const float tx = static_cast<float>(pose.x_m);
  const float ty = static_cast<float>(pose.y_m);
  const bool has_edge = scene_.edge.has_value();
  const bool drop = has_edge && scene_.edge->kind == EdgeKind::kDrop;
  float nx = 0.0f, ny = 0.0f, e0 = 0.0f, beyond_value = 0.0f;
  if (has_edge) {
    const FloorEdge& e = *scene_.edge;
    nx = static_cast<float>(std::cos(e.angle_rad));
    ny = static_cast<float>(std::sin(e.angle_rad));
    // Beyond the edge where n . p > e0 (start frame).
    e0 = static_cast<float>(e.distance_m + std::cos(e.angle_rad) * scene_.camera.offset_m);
    beyond_value = e.kind == EdgeKind::kVoid ? e.void_reflectance : e.paper_reflectance;
  }
  const bool plain_scene = !has_edge && scene_.rects.empty();

  for (int r = 0; r < height_; ++r) {
    const std::size_t b0 = row_begin_[static_cast<std::size_t>(r)];
    const std::size_t n = row_begin_[static_cast<std::size_t>(r) + 1] - b0;
    const float* rx = rx_.data() + b0;
    const float* ry = ry_.data() + b0;
    float* wx = wx_.data();
    float* wy = wy_.data();
    for (std::size_t k = 0; k < n; ++k) {
      wx[k] = c * rx[k] - s * ry[k] + tx;
      wy[k] = s * rx[k] + c * ry[k] + ty;
    }
    const std::span<const float> xs(wx, n), ys(wy, n);
    const std::span<float> vals(val_.data(), n);
    if (plain_scene && !row_has_sky_[static_cast<std::size_t>(r)]) {
      surface_->sample_many(xs, ys, std::span<const float>(rkey_.data() + b0, n), vals);
    } else {
      std::uint8_t* mode = mode_.data();
      float* key = wkey_.data();
      std::copy(rkey_.data() + b0, rkey_.data() + b0 + n, key);
      std::fill(mode, mode + n, kUpper);
      if (has_edge) {
        for (std::size_t k = 0; k < n; ++k) {
          if (nx * wx[k] + ny * wy[k] <= e0) continue;  // the upper floor exists here
          if (!drop) {
            mode[k] = kBeyond;
            continue;
          }
          // The ray's z = 0 hit lies beyond the edge, so the ray passed over the edge (it
          // descends monotonically): it goes on down to the lower floor, unless between
          // z = 0 and the lower plane it crosses back over the edge line into the face
          // (possible only when the camera itself is beyond the edge).
          const float lx = lx_[b0 + k];
          const float ly = ly_[b0 + k];
          const float qx = c * lx - s * ly + tx;
          const float qy = s * lx + c * ly + ty;
          if (nx * qx + ny * qy > e0) {
            wx[k] = qx;
            wy[k] = qy;
            key[k] = lkey_[b0 + k];
            mode[k] = kLower;
          } else {
            mode[k] = kFace;
          }
        }
      }
      if (!rects_.empty()) {
        for (std::size_t k = 0; k < n; ++k) {
          if (mode[k] != kUpper) continue;
          for (std::size_t i = rects_.size(); i-- > 0;) {
            const RectTest& t = rects_[i];
            const float dx = wx[k] - t.cx, dy = wy[k] - t.cy;
            if (std::abs(t.c * dx + t.s * dy) <= t.half_length && std::abs(t.c * dy - t.s * dx) <= t.half_width) {
              mode[k] = static_cast<std::uint8_t>(kRect0 + i);
              break;
            }
          }
        }
      }
      if (row_has_sky_[static_cast<std::size_t>(r)])
        for (std::size_t k = 0; k < n; ++k)
          if (sky_[b0 + k]) mode[k] = kSky;
      surface_->sample_many(xs, ys, std::span<const float>(key, n), vals);
      for (std::size_t k = 0; k < n; ++k) {
        switch (mode[k]) {
          case kUpper: break;
          case kLower: vals[k] *= scene_.edge->lower_gain; break;
          case kBeyond: vals[k] = beyond_value; break;
          case kFace: vals[k] = scene_.edge->face_reflectance; break;
          case kSky: vals[k] = scene_.sky_reflectance; break;
          default: vals[k] = scene_.rects[mode[k] - kRect0].reflectance; break;
        }
      }
    }
    // Box filter: each pixel is the mean of its samples.
    const int spp = row_spp_[static_cast<std::size_t>(r)];
    const float w = weight / static_cast<float>(spp);
    float* out = acc.data() + static_cast<std::size_t>(r) * static_cast<std::size_t>(width_);
    const float* v = val_.data();
    for (int col = 0; col < width_; ++col) {
      float sum = 0.0f;
      for (int k = 0; k < spp; ++k) sum += v[k];
      v += spp;
      out[col] += w * sum;
    }
  }
}

}  // namespace mvnav::sim
