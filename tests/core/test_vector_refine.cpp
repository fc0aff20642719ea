#include "catch.hpp"
#include "block_sad.hpp"
#include "lk_block_sums.hpp"
#include "synthetic_field.hpp"

#include "mvnav/camera.hpp"
#include "mvnav/error.hpp"
#include "mvnav/geometry.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/pose2.hpp"
#include "mvnav/vector_refine.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

using mvnav::MotionField;
using mvnav::PictureType;

namespace {

/// One frame of a constant (v, w) arc: the chord (the planar fit's nonholonomic prior).
mvnav::Pose2 arc_step(double dx, double dpsi) { return {dx, dx * std::tan(dpsi / 2), dpsi}; }

/// The exact field of frame `index` whose past vectors span `span` frames of a constant
/// per-frame motion (dx, dpsi), with `future` extra future vectors of nonsense motion.
MotionField pattern_field(const mvnav::CameraModel& cam, std::int64_t index, PictureType type, int span, double dx,
                          double dpsi, int future = 0) {
  mvnav::Pose2 t{};
  for (int k = 0; k < span; ++k) t = mvnav::compose(t, arc_step(dx, dpsi));
  MotionField f = span > 0 ? mvnav::testing::exact_field(cam, t.x_m, t.y_m, t.yaw_rad, 4096, type)
                           : MotionField(cam.setup().width_px, cam.setup().height_px);
  f.set_frame_index(index);
  f.set_type(type);
  for (int i = 0; i < future; ++i) {
    mvnav::BlockVector v;
    v.source = 1;
    v.dst_x = static_cast<std::int16_t>(8 + 16 * i);
    v.dst_y = 200;
    v.motion_x = 4000 * 7;
    v.motion_scale = 4;
    f.add(v);
  }
  return f;
}

mvnav::Pose2 truth_after(int frames, double dx, double dpsi) {
  mvnav::Pose2 t{};
  for (int k = 0; k < frames; ++k) t = mvnav::compose(t, arc_step(dx, dpsi));
  return t;
}

/// Uniform noise box-filtered over 3x3 (smooth enough for Lucas-Kanade's linearisation);
/// clamped at the borders, or repeating across every w px.
class NoiseTexture {
 public:
  NoiseTexture(int w, int h, std::uint32_t seed, bool repeat_x = false)
      : w_(w), h_(h), repeat_x_(repeat_x), n_(static_cast<std::size_t>(w * h)) {
    for (auto& t : n_) {
      seed = seed * 1664525u + 1013904223u;
      t = static_cast<std::uint8_t>(seed >> 24);
    }
  }
  [[nodiscard]] std::uint8_t at(int x, int y) const {
    int s = 0;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int xx = repeat_x_ ? ((x + dx) % w_ + w_) % w_ : std::clamp(x + dx, 0, w_ - 1);
        s += n_[static_cast<std::size_t>(std::clamp(y + dy, 0, h_ - 1) * w_ + xx)];
      }
    return static_cast<std::uint8_t>(s / 9);
  }

 private:
  int w_, h_;
  bool repeat_x_;
  std::vector<std::uint8_t> n_;
};

/// Two 320x240 pictures of box-filtered noise: what `current` shows at (x, y), `previous`
/// showed (mx, my) px away.
struct ShiftedPair {
  mvnav::GrayImage previous{320, 240}, current{320, 240};
  ShiftedPair(std::uint32_t seed, int mx, int my) {
    const NoiseTexture tex(320 + 80, 240 + 80, seed);
    for (int y = 0; y < 240; ++y)
      for (int x = 0; x < 320; ++x) {
        previous.at(x, y) = tex.at(x + 10, y + 10);
        current.at(x, y) = tex.at(x + 10 + mx, y + 10 + my);
      }
  }
};

struct Pattern {
  std::string name;
  std::string types;  // display order, e.g. "IBBPBBP"
};

/// Two w x h pictures of uniform random grey levels (a linear congruential `state`), and views.
struct RandomPair {
  std::vector<std::uint8_t> a, b;
  mvnav::ImageView va, vb;
  RandomPair(int w, int h, std::uint32_t& state) : a(static_cast<std::size_t>(w * h)), b(a.size()) {
    for (std::size_t i = 0; i < a.size(); ++i) {
      a[i] = static_cast<std::uint8_t>((state = state * 1664525u + 1013904223u) >> 24);
      b[i] = static_cast<std::uint8_t>((state = state * 1664525u + 1013904223u) >> 24);
    }
    va.width_px = vb.width_px = w, va.height_px = vb.height_px = h;
    va.data[0] = a.data(), vb.data[0] = b.data(), va.stride[0] = vb.stride[0] = w;
  }
};

}  // namespace

TEST_CASE("vector_refine: the tracker's distances follow the anchors in display order", "[core][refine]") {
  const mvnav::CameraModel cam(mvnav::CameraSetup{});
  mvnav::ReferenceTracker tr;
  const std::string types = "IBBPBBPPBP";
  const std::vector<int> expected = {1, 1, 2, 3, 1, 2, 3, 1, 1, 2};
  for (std::size_t i = 0; i < types.size(); ++i) {
    const PictureType t = mvnav::picture_type_from_char(types[i]);
    MotionField f(cam.setup().width_px, cam.setup().height_px);
    f.reset(static_cast<std::int64_t>(i), 0.1 * static_cast<double>(i), t, f.width_px(), f.height_px());
    CAPTURE(i, types[i]);
    CHECK(tr.past_distance(f) == expected[i]);
    tr.observe(f);
  }
}

TEST_CASE("vector_refine: IBBP, IBP and P-only fields of one motion give the same motion", "[core][refine]") {
  const mvnav::CameraSetup s{};
  const mvnav::CameraModel cam(s);
  const mvnav::LookupTable lut(s);
  // A straight run and an arc, 1.5 cm and 0.8 deg per frame.
  for (const auto& [dx, dpsi] : {std::pair{0.015, 0.0}, std::pair{0.015, 0.014}}) {
    for (const Pattern& pat : {Pattern{"P only", "IPPPPPPPPPPPP"}, Pattern{"IBP", "IBPBPBPBPBPBP"},
                               Pattern{"IBBP", "IBBPBBPBBPBBP"}}) {
      CAPTURE(pat.name, dx, dpsi);
      mvnav::ReferenceTracker tr;
      mvnav::PlanarOdometry odo(s);
      for (std::size_t i = 0; i < pat.types.size(); ++i) {
        const PictureType t = mvnav::picture_type_from_char(pat.types[i]);
        // What the encoder wrote: past vectors over the frames back to the last anchor.
        const int span = t == PictureType::kI ? 0 : tr.past_distance([&] {
          MotionField probe(s.width_px, s.height_px);
          probe.reset(static_cast<std::int64_t>(i), 0.0, t, s.width_px, s.height_px);
          return probe;
        }());
        const MotionField raw = pattern_field(cam, static_cast<std::int64_t>(i), t, span, dx, dpsi,
                                              t == PictureType::kB ? 6 : 0);
        const int k = tr.past_distance(raw);
        MotionField norm;
        const auto st = mvnav::normalise_field(raw, k, norm);
        tr.observe(raw);
        CHECK(st.future_dropped == (t == PictureType::kB ? 6 : 0));
        CHECK(norm.size() == raw.size() - static_cast<std::size_t>(st.future_dropped));
        // Without pictures: the planar fit of the k-frame step, then one frame's share of it.
        (void)odo.apply(mvnav::step_fraction(odo.measure(raw), k));
      }
      // 12 frames of motion after the I-frame, exactly (the fields are exact, 1/4096 px).
      CHECK(odo.distance_m() == Approx(12 * std::hypot(dx, dx * std::tan(dpsi / 2))).margin(1e-5));
      CHECK(odo.turn_rad() == Approx(12 * dpsi).margin(1e-5));
      CHECK(odo.pose().x_m == Approx(truth_after(12, dx, dpsi).x_m).margin(1e-5));
      CHECK(odo.pose().y_m == Approx(truth_after(12, dx, dpsi).y_m).margin(1e-5));
    }
  }
}

TEST_CASE("planar: step_fraction is the k-th root of a step on SE(2)", "[core][refine]") {
  mvnav::PlanarStep s;
  s.status = mvnav::PlanarStatus::kOk;
  const mvnav::Pose2 one{0.02, 0.001, 0.05};
  mvnav::Pose2 three{};
  for (int k = 0; k < 3; ++k) three = mvnav::compose(three, one);
  s.forward_m = three.x_m, s.lateral_m = three.y_m, s.yaw_rad = three.yaw_rad;
  s.covariance = Eigen::Matrix3d::Identity() * 9e-6;
  const auto f = mvnav::step_fraction(s, 3);
  CHECK(f.forward_m == Approx(one.x_m).margin(1e-12));
  CHECK(f.lateral_m == Approx(one.y_m).margin(1e-12));
  CHECK(f.yaw_rad == Approx(one.yaw_rad).margin(1e-12));
  CHECK(f.covariance(0, 0) == Approx(1e-6));
  CHECK(mvnav::step_fraction(s, 1).forward_m == s.forward_m);
  CHECK_THROWS_AS(mvnav::step_fraction(s, 0), mvnav::ConfigError);
}

TEST_CASE("vector_refine: normalising divides the motion exactly and keeps the metadata", "[core][refine]") {
  const mvnav::CameraModel cam(mvnav::CameraSetup{});
  MotionField raw = mvnav::testing::exact_field(cam, 0.03, 0.0, 0.0, 4, PictureType::kP);
  raw.set_frame_index(7);
  MotionField out;
  const auto st = mvnav::normalise_field(raw, 3, out);
  REQUIRE(out.size() == raw.size());
  CHECK(st.by_distance[3] == static_cast<int>(raw.size()));
  CHECK(out.frame_index() == 7);
  for (std::size_t i = 0; i < raw.size(); ++i) {
    CHECK(out.vectors()[i].motion_px().x() == Approx(raw.vectors()[i].motion_px().x() / 3).margin(1e-12));
    CHECK(out.vectors()[i].motion_px().y() == Approx(raw.vectors()[i].motion_px().y() / 3).margin(1e-12));
  }
  CHECK_THROWS_AS(mvnav::normalise_field(raw, 0, out), mvnav::ConfigError);
  mvnav::RefineParams bad;
  bad.max_residual_share = 0.0;
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("max_residual_share"));
}

TEST_CASE("vector_refine: on pictures, a vector to the frame three back and a zero direct-mode vector are both "
          "measured as one frame of motion", "[core][refine]") {
  // A random texture moving 3 px right per frame: frame k is the texture shifted by 3k.
  const int W = 160, H = 128;
  std::vector<mvnav::GrayImage> pics;
  std::uint32_t seed = 12345;
  std::vector<float> tex(static_cast<std::size_t>((W + 64) * H));
  for (auto& t : tex) {
    seed = seed * 1664525u + 1013904223u;
    t = static_cast<float>(seed >> 24);
  }
  // A smooth texture (box-filtered noise) so Lucas-Kanade's linearisation holds over ~1 px.
  auto texel = [&](int x, int y) {
    float s = 0;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        s += tex[static_cast<std::size_t>(std::clamp(y + dy, 0, H - 1) * (W + 64) + std::clamp(x + dx, 0, W + 63))];
    return static_cast<std::uint8_t>(s / 9);
  };
  for (int k = 0; k < 4; ++k) {
    mvnav::GrayImage g(W, H);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) g.at(x, y) = texel(x + 40 - 3 * k, y);
    pics.push_back(std::move(g));
  }
  MotionField raw(W, H);
  raw.reset(3, 0.3, PictureType::kP, W, H);
  mvnav::BlockVector v3;  // references frame 0: content 9 px to the left there
  v3.dst_x = 72, v3.dst_y = 72, v3.motion_x = -9 * 4, v3.motion_scale = 4;
  mvnav::BlockVector zero;  // a B-frame direct-mode vector that is not the block's motion
  zero.dst_x = 104, zero.dst_y = 72;
  raw.add(v3);
  raw.add(zero);
  const std::vector<mvnav::PastPicture> past = {{2, pics[2].view()}, {1, pics[1].view()}, {0, pics[0].view()}};
  // The previous frame's flow: 3 px per frame everywhere (what the zero vector's block gets).
  MotionField prev_flow(W, H);
  prev_flow.reset(2, 0.2, PictureType::kP, W, H);
  for (int x = 8; x < W; x += 16)
    for (int y = 8; y < H; y += 16) {
      mvnav::BlockVector p;
      p.dst_x = static_cast<std::int16_t>(x), p.dst_y = static_cast<std::int16_t>(y), p.motion_x = -3 * 4,
      p.motion_scale = 4;
      prev_flow.add(p);
    }
  MotionField out;
  const auto st = mvnav::refine_field(raw, pics[3].view(), past, 1, {}, out, 0, &prev_flow);
  CHECK(st.by_distance[3] == 1);  // the vector's own reference, found by its match
  bool saw_v3 = false, saw_zero = false;
  for (const auto& o : out.vectors()) {
    if (o.dst_x == 72 && o.dst_y == 72) saw_v3 = true;
    if (o.dst_x == 104 && o.dst_y == 72) saw_zero = true;
    if ((o.dst_x == 72 || o.dst_x == 104) && o.dst_y == 72) {
      CHECK(o.motion_px().x() == Approx(-3.0).margin(0.05));
      CHECK(o.motion_px().y() == Approx(0.0).margin(0.05));
    }
  }
  CHECK(saw_v3);
  CHECK(saw_zero);
}

TEST_CASE("vector_refine: a motion beyond both seeds' reach, in an intra frame, is found by the coarse search",
          "[core][refine]") {
  // Box-filtered noise; what the current picture shows at (x, y) the previous one showed
  // 34 px left and 6 px up (a 3 deg/frame turn starting at once, in an I-frame at 10 fps).
  const int W = 320, H = 240;
  const int mx = -34, my = -6;  // current -> previous picture, px
  const ShiftedPair pair(777, mx, my);
  const mvnav::GrayImage &prev = pair.previous, &cur = pair.current;
  MotionField raw(W, H);
  raw.reset(5, 0.5, PictureType::kI, W, H);
  // The seed a standstill predicts: zero motion everywhere.
  MotionField still(W, H);
  still.reset(4, 0.4, PictureType::kP, W, H);
  for (int y = 8; y < H; y += 16)
    for (int x = 8; x < W; x += 16) {
      mvnav::BlockVector p;
      p.dst_x = static_cast<std::int16_t>(x), p.dst_y = static_cast<std::int16_t>(y);
      still.add(p);
    }
  const std::vector<mvnav::PastPicture> past = {{4, prev.view()}};
  MotionField out;
  const auto st = mvnav::refine_field(raw, cur.view(), past, 1, {}, out, 0, &still);
  CHECK(st.searched == 1);
  // Blocks whose match lies inside the previous picture: all but the left three columns.
  CHECK(st.refined >= 15 * 16);
  int wrong = 0;
  for (const auto& o : out.vectors())
    if (std::abs(o.motion_px().x() - mx) > 0.1 || std::abs(o.motion_px().y() - my) > 0.1) {
      ++wrong;
      UNSCOPED_INFO(o.dst_x << "," << o.dst_y << ": " << o.motion_px().transpose());
    }
  CHECK(wrong == 0);
  // Without the search the seeds (zero, and +-16 px around it) cannot reach the motion.
  mvnav::RefineParams no_search;
  no_search.search_radius_px = 0;
  const auto st0 = mvnav::refine_field(raw, cur.view(), past, 1, no_search, out, 0, &still);
  CHECK(st0.searched == 0);
  CHECK(st0.refined < 10);
}

TEST_CASE("vector_refine: measure_back searches the whole picture only when asked", "[core][refine]") {
  // The current picture shows what the key picture showed 34 px left and 6 px up; the
  // prediction (a standstill) leads every block 34 px away from its match.
  const int W = 320, H = 240;
  const int mx = -34, my = -6;
  const ShiftedPair pair(4242, mx, my);
  const mvnav::GrayImage &key = pair.previous, &cur = pair.current;
  mvnav::CameraSetup setup;
  setup.width_px = W, setup.height_px = H;
  for (const bool search : {true, false}) {
    mvnav::MotionNormaliser norm;
    norm.set_camera(setup);
    MotionField raw(W, H), out;
    raw.reset(0, 0.0, PictureType::kI, W, H);
    (void)norm.process(raw, &key, out);
    raw.reset(1, 0.1, PictureType::kI, W, H);
    (void)norm.process(raw, &cur, out);
    MotionField back;
    const bool measured = norm.measure_back(1, mvnav::Pose2{}, back, 0, search);
    int right = 0;
    for (const auto& o : back.vectors())
      right += std::abs(o.motion_px().x() - mx) < 0.1 && std::abs(o.motion_px().y() - my) < 0.1;
    INFO("whole-picture search " << search << ": " << back.size() << " blocks, " << right << " at the motion");
    if (search) {
      CHECK(measured);
      CHECK(right >= 17 * 14);  // all but the left columns and the top row, whose match is outside the key
    } else {
      CHECK_FALSE(measured);  // nothing found: the caller keeps its one-frame step
      CHECK(back.empty());
    }
  }
}

TEST_CASE("vector_refine: a held key picture is measured against beyond the kept ones", "[core][refine]") {
  // One picture kept (history 1); the key (frame 0) is held, frame 1 is unrelated, frame 2 shows
  // what the key showed 34 px left and 6 px up.
  const int W = 320, H = 240;
  const int mx = -34, my = -6;
  const ShiftedPair pair(4242, mx, my);
  const mvnav::GrayImage &key = pair.previous, &cur = pair.current;
  const NoiseTexture other(W, H, 99);
  mvnav::GrayImage middle(W, H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) middle.at(x, y) = other.at(x, y);
  mvnav::CameraSetup setup;
  setup.width_px = W, setup.height_px = H;
  mvnav::MotionNormaliser norm({}, 1);
  norm.set_camera(setup);
  CHECK_FALSE(norm.hold_key());  // no picture yet
  MotionField raw(W, H), out, back;
  raw.reset(0, 0.0, PictureType::kI, W, H);
  (void)norm.process(raw, &key, out);
  REQUIRE(norm.hold_key());
  raw.reset(1, 0.1, PictureType::kI, W, H);
  (void)norm.process(raw, &middle, out);
  raw.reset(2, 0.2, PictureType::kI, W, H);
  (void)norm.process(raw, &cur, out);
  CHECK_FALSE(norm.measure_back(1, mvnav::Pose2{}, back, 0, true));  // frame 1 is not kept
  REQUIRE(norm.measure_back(2, mvnav::Pose2{}, back, 0, true));
  int right = 0;
  for (const auto& o : back.vectors())
    right += std::abs(o.motion_px().x() - mx) < 0.1 && std::abs(o.motion_px().y() - my) < 0.1;
  CHECK(right >= 17 * 14);
  // A field without a picture forgets the key.
  raw.reset(3, 0.3, PictureType::kP, W, H);
  (void)norm.process(raw, nullptr, out);
  raw.reset(4, 0.4, PictureType::kI, W, H);
  (void)norm.process(raw, &cur, out);
  CHECK_FALSE(norm.measure_back(4, mvnav::Pose2{}, back, 0, true));
}

TEST_CASE("vector_refine: a field whose pictures match nowhere carries no motion, one that matches does",
          "[core][refine]") {
  const int W = 320, H = 240;
  auto noise = [&](std::uint32_t seed, int shift) {  // the texture shifted `shift` px to the right
    const NoiseTexture tex(W + 8, H, seed);
    mvnav::GrayImage g(W, H);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) g.at(x, y) = tex.at(x + 4 - shift, y);
    return g;
  };
  auto zero_field = [&](std::int64_t index, PictureType type) {
    MotionField f(W, H);
    f.reset(index, 0.1 * static_cast<double>(index), type, W, H);
    for (int y = 8; y < H; y += 16)
      for (int x = 8; x < W; x += 16) {
        mvnav::BlockVector v;
        v.dst_x = static_cast<std::int16_t>(x), v.dst_y = static_cast<std::int16_t>(y);
        f.add(v);
      }
    return f;
  };
  const mvnav::GrayImage first = noise(1, 0), moved = noise(1, 2), unrelated = noise(99, 0);
  for (const bool related : {true, false}) {
    mvnav::MotionNormaliser norm;
    MotionField out;
    (void)norm.process(zero_field(0, PictureType::kI), &first, out);
    const auto& st = norm.process(zero_field(1, PictureType::kP), related ? &moved : &unrelated, out);
    CHECK(st.textured > 200);
    if (related) {
      CHECK(out.type() == PictureType::kP);
      CHECK(st.refined > 200);
    } else {
      CHECK(out.type() == PictureType::kI);  // nothing measured: the estimators carry the last step
      CHECK(st.refined < st.textured / 4);
    }
  }
}

TEST_CASE("vector_refine: where the decoded vector and the predicted motion both match, the prediction wins",
          "[core][refine]") {
  // A texture repeating every 12 px across: a block matches at its motion and 12 px beside
  // it. The encoder chose the wrong copy (+9 px); the motion is -3 px, as predicted.
  const int W = 160, H = 128, period = 12, mx = -3;
  const NoiseTexture tex(period, H, 4242, true);
  auto texel = [&](int x, int y) { return tex.at(x, y); };
  mvnav::GrayImage prev(W, H), cur(W, H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) prev.at(x, y) = texel(x, y), cur.at(x, y) = texel(x + mx, y);
  MotionField raw(W, H), predicted(W, H);
  raw.reset(1, 0.1, PictureType::kP, W, H);
  predicted.reset(0, 0.0, PictureType::kP, W, H);
  mvnav::BlockVector v;
  v.dst_x = 72, v.dst_y = 72, v.motion_x = (mx + period) * 4, v.motion_scale = 4;
  raw.add(v);
  for (int y = 8; y < H; y += 16)  // the prediction: -3 px everywhere
    for (int x = 8; x < W; x += 16) {
      mvnav::BlockVector p;
      p.dst_x = static_cast<std::int16_t>(x), p.dst_y = static_cast<std::int16_t>(y), p.motion_x = mx * 4;
      p.motion_scale = 4;
      predicted.add(p);
    }
  const std::vector<mvnav::PastPicture> past = {{0, prev.view()}};
  MotionField out;
  (void)mvnav::refine_field(raw, cur.view(), past, 1, {}, out, 0, &predicted);
  REQUIRE(out.size() >= 1);
  CHECK(out.vectors()[0].motion_px().x() == Approx(mx).margin(0.05));
  // Without a prediction (nor the whole-picture search, which this texture would fool) the
  // decoded vector's match stands.
  mvnav::RefineParams no_search;
  no_search.search_radius_px = 0;
  (void)mvnav::refine_field(raw, cur.view(), past, 1, no_search, out, 0, nullptr);
  REQUIRE(out.size() >= 1);
  CHECK(out.vectors()[0].motion_px().x() == Approx(mx + period).margin(0.05));
}

TEST_CASE("Lucas-Kanade block sums: the SIMD versions equal the portable one", "[core][refine]") {
  // 20 x 40 bytes around a 16x16 block and its reference, random and full-swing (0/255: the
  // largest gradients and differences, which the 32-bit lanes must hold), 1..16 rows, every
  // sub-pixel weight from 0 to 128.
  namespace d = mvnav::detail;
  constexpr int kStride = 40;
  std::vector<std::uint8_t> cur(static_cast<std::size_t>(kStride * 20)), ref(cur.size());
  std::uint32_t state = 7u;
  auto rnd = [&state] { return (state = state * 1664525u + 1013904223u) >> 24; };
  std::int64_t largest_e2 = 0;
  for (int trial = 0; trial < 24; ++trial) {
    for (std::size_t i = 0; i < cur.size(); ++i) {
      cur[i] = static_cast<std::uint8_t>(trial % 2 == 0 ? rnd() : ((rnd() & 1) != 0 ? 255 : 0));
      ref[i] = static_cast<std::uint8_t>(trial % 3 == 0 ? 255 - cur[i] : rnd());
    }
    const std::uint8_t* p = cur.data() + kStride + 1;
    for (int rows = 1; rows <= 16; rows += trial % 5 + 1) {
      INFO("trial " << trial << " rows " << rows);
      std::vector<std::int16_t> g[3], h[3];
      for (auto& v : g) v.assign(256, 0);
      for (auto& v : h) v.assign(256, 0);
      // The window's lanes: all 16, an edge block's 15 (either side), an 8-px block's 8.
      const d::LkLanes lanes = std::array<d::LkLanes, 5>{{{0, 16}, {1, 15}, {0, 15}, {8, 8}, {3, 7}}}[static_cast<std::size_t>(trial % 5)];
      d::LkMoments want_m, got_m;
      d::lk_prepare16_scalar(p, kStride, rows, lanes, g[0].data(), g[1].data(), g[2].data(), want_m);
      d::lk_prepare16(p, kStride, rows, lanes, h[0].data(), h[1].data(), h[2].data(), got_m, d::cpu_has_avx2());
      CHECK(got_m == want_m);
      for (int k = 0; k < 3; ++k) CHECK(h[k] == g[k]);
      if (lanes.width < 16) CHECK(g[2][static_cast<std::size_t>(lanes.lead == 0 ? 15 : 0)] == 0);  // outside: 0
#if defined(MVNAV_CENTROID_X86)
      d::lk_prepare16_sse2(p, kStride, rows, lanes, h[0].data(), h[1].data(), h[2].data(), got_m);
      CHECK(got_m == want_m);
      for (int k = 0; k < 3; ++k) CHECK(h[k] == g[k]);
#endif
      for (const int fx : {0, 1, 37, 64, 127, 128})
        for (const int fy : {0, 5, 64, 100, 128}) {
          const d::LkWeights w{fx, fy};
          const std::uint8_t* q = ref.data() + 1 + trial % 3;
          const d::LkSums want =
              d::lk_evaluate16_scalar(q, kStride, rows, lanes, g[0].data(), g[1].data(), g[2].data(), w);
          largest_e2 = std::max(largest_e2, want.e2);
          CHECK(d::lk_evaluate16(q, kStride, rows, lanes, g[0].data(), g[1].data(), g[2].data(), w,
                                 d::cpu_has_avx2()) == want);
#if defined(MVNAV_CENTROID_X86)
          CHECK(d::lk_evaluate16_sse2(q, kStride, rows, lanes, g[0].data(), g[1].data(), g[2].data(), w) == want);
          if (d::cpu_has_avx2())
            CHECK(d::lk_evaluate16_avx2(q, kStride, rows, lanes, g[0].data(), g[1].data(), g[2].data(), w) == want);
#endif
        }
    }
  }
  CHECK(largest_e2 > (std::int64_t{1} << 31));  // beyond one 32-bit sum: the lanes' split was exercised
}

TEST_CASE("block SAD: inside, over the border and beyond it, as the plain clamped sum", "[core][refine]") {
  // 40 x 24 random pictures; blocks of 16x16, 16x8, 8x8 and 15 px at every offset that reaches
  // inside, across and wholly beyond the reference's border (which repeats its edge pixels).
  constexpr int kW = 40, kH = 24;
  std::uint32_t state = 11u;
  const RandomPair pics(kW, kH, state);
  const std::vector<std::uint8_t>&a = pics.a, &b = pics.b;
  const mvnav::ImageView &cur = pics.va, &ref = pics.vb;
  auto px = [](const std::vector<std::uint8_t>& p, int x, int y) {
    return int{p[static_cast<std::size_t>(std::clamp(y, 0, kH - 1) * kW + std::clamp(x, 0, kW - 1))]};
  };
  int over_border = 0, checked = 0;
  for (const auto& [w, h] : std::array<std::pair<int, int>, 4>{{{16, 16}, {16, 8}, {8, 8}, {15, 16}}})
    for (const auto& [x0, y0] : std::array<std::pair<int, int>, 4>{{{0, 0}, {12, 4}, {kW - w, kH - h}, {-3, 2}}})
      for (int oy = -20; oy <= 20; oy += 3)
        for (int ox = -30; ox <= 30; ox += 3) {
          std::uint32_t want = 0;
          for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
              want += static_cast<std::uint32_t>(std::abs(px(a, x0 + x, y0 + y) - px(b, x0 + ox + x, y0 + oy + y)));
          INFO(w << "x" << h << " at " << x0 << "," << y0 << " moved " << ox << "," << oy);
          REQUIRE(mvnav::detail::block_sad(cur, ref, x0, y0, w, h, ox, oy) == want);
          ++checked;
          if (x0 >= 0 && (x0 + ox < 0 || y0 + oy < 0 || x0 + ox + w > kW || y0 + oy + h > kH)) ++over_border;
        }
  CHECK(checked == 4 * 4 * 14 * 21);
  CHECK(over_border > checked / 2);  // the border path carried most of them
}

TEST_CASE("coarse search: quarter-resolution means and band MADs, as the plain sums", "[core][refine]") {
  // Random pictures of a size that leaves SIMD remainders (86 x 41: 21 x 10 quarter pixels) and
  // of the usual 320 x 240; bands and shifts that leave every column count's tail.
  namespace d = mvnav::detail;
  std::uint32_t state = 5u;
  for (const auto& [w, h] : std::array<std::pair<int, int>, 2>{{{86, 41}, {320, 240}}}) {
    const RandomPair pics(w, h, state);
    const std::vector<std::uint8_t>& a = pics.a;
    const d::Quarter qa(pics.va), qb(pics.vb);
    REQUIRE(qa.w == w / 4);
    REQUIRE(qa.h == h / 4);
    for (int y = 0; y < qa.h; ++y)
      for (int x = 0; x < qa.w; ++x) {
        int sum = 0;
        for (int j = 0; j < 4; ++j)
          for (int i = 0; i < 4; ++i) sum += a[static_cast<std::size_t>((4 * y + j) * w + 4 * x + i)];
        INFO(w << "x" << h << " quarter pixel " << x << "," << y);
        REQUIRE(qa.at(x, y) == (sum + 8) / 16);
      }
    int finite = 0;
    for (const auto& [y0, y1] : std::array<std::pair<int, int>, 3>{{{0, qa.h}, {2, 5}, {qa.h / 2, qa.h}}})
      for (int dy = -4; dy <= 4; dy += 2)
        for (int dx = -qa.w / 2; dx <= qa.w / 2; ++dx) {
          long sad = 0, n = 0;
          for (int y = y0; y < y1; ++y)
            for (int x = 0; x < qa.w; ++x)
              if (x + dx >= 0 && x + dx < qb.w && y + dy >= 0 && y + dy < qb.h) {
                sad += std::abs(qa.at(x, y) - qb.at(x + dx, y + dy));
                ++n;
              }
          const double got = d::band_mad(qa, qb, y0, y1, dx, dy);
          INFO(w << "x" << h << " rows " << y0 << ".." << y1 << " moved " << dx << "," << dy);
          if (n * 10 < static_cast<long>(qa.w) * (y1 - y0) * 4) {
            CHECK(std::isinf(got));  // under 40 % overlapping
          } else {
            REQUIRE(got == static_cast<double>(sad) / static_cast<double>(n));
            ++finite;
          }
        }
    CHECK(finite > 50);
  }
}

TEST_CASE("vector_refine: blocks whose match reaches over the picture's edge are measured like the others",
          "[core][refine]") {
  // What the current picture shows, the previous showed 3 px right and 2 px up: the right
  // column's and top row's windows reach past the previous picture's border (the samples
  // there are left out). Decoded vectors half a pixel off in each axis seed every block.
  const ShiftedPair pair(4242, 3, -2);
  mvnav::RefineParams p;
  p.iterations = 6;  // to convergence: what is left is the sums' own error
  p.converged_px = 0.001;
  mvnav::MotionNormaliser norm(p);
  MotionField raw(320, 240), out;
  raw.reset(0, 0.0, PictureType::kI, 320, 240);
  (void)norm.process(raw, &pair.previous, out);
  raw.reset(1, 0.1, PictureType::kP, 320, 240);
  for (int row = 0; row < 15; ++row)
    for (int col = 0; col < 20; ++col) {
      mvnav::BlockVector v;
      v.dst_x = static_cast<std::int16_t>(16 * col + 8), v.dst_y = static_cast<std::int16_t>(16 * row + 8);
      v.motion_x = 5, v.motion_y = -3, v.motion_scale = 2;  // (2.5, -1.5) px
      raw.add(v);
    }
  const mvnav::RefineStats& st = norm.process(raw, &pair.current, out);
  CHECK(st.refined >= 280);
  int edge = 0;
  double worst_edge = 0.0, worst_inner = 0.0;
  for (const auto& o : out.vectors()) {
    const double err = std::hypot(o.motion_px().x() - 3.0, o.motion_px().y() + 2.0);
    const bool at_edge = o.dst_x > 300 || o.dst_y < 16;
    (at_edge ? worst_edge : worst_inner) = std::max(at_edge ? worst_edge : worst_inner, err);
    edge += at_edge ? 1 : 0;
  }
  INFO(edge << " edge blocks, worst " << worst_edge << " px; inner worst " << worst_inner << " px");
  CHECK(edge >= 30);  // all but the corner (under 75 % of its match inside)
  CHECK(worst_edge < 0.02);  // (the border's samples taken in: 0.14 px)
  CHECK(worst_inner < 0.02);
}

TEST_CASE("SearchOdds: searches that keep failing are made in every probe-th field, one that helps resets", "[core][refine]") {
  using mvnav::RefineStats;
  using mvnav::SearchOdds;
  RefineStats missed, helped, none;
  missed.search_tried = 1;
  helped.search_tried = 1;
  helped.searched = 1;
  for (const auto& [misses, probe] : {std::pair{4, 8}, std::pair{8, 4}}) {
    INFO("misses " << misses << " probe " << probe);
    SearchOdds odds(misses, probe);
    // Fields without a search (the seeds measured enough) count neither way.
    for (int i = 0; i < 20; ++i) {
      REQUIRE(odds.worth());
      odds.record(none);
    }
    for (int i = 0; i < misses; ++i) {
      REQUIRE(odds.worth());
      odds.record(missed);
    }
    int granted = 0;
    for (int asked = 0; asked < 4 * probe; ++asked)
      if (odds.worth()) {
        ++granted;
        odds.record(missed);
      }
    CHECK(granted == 4);  // one in probe
    // A probe that helps: every field searches again.
    while (!odds.worth()) {
    }
    odds.record(helped);
    for (int i = 0; i < misses; ++i) CHECK(odds.worth());
  }
}

TEST_CASE("vector_refine: measurements against a key take more steps, to where the block matches", "[core][refine]") {
  // The current picture shows what the key showed 1 px right and 1 px down; the prediction (a
  // standstill) starts every block 1.4 px from its match. Two Gauss-Newton steps leave part of
  // that on this texture, the key measurement's four steps (or fewer, once converged) not.
  const ShiftedPair pair(777, 1, 1);
  mvnav::CameraSetup setup;
  auto measured = [&](const mvnav::RefineParams& p, double& worst) {
    mvnav::MotionNormaliser norm(p);
    norm.set_camera(setup);
    MotionField raw(320, 240), out, back;
    raw.reset(0, 0.0, PictureType::kI, 320, 240);
    (void)norm.process(raw, &pair.previous, out);
    raw.reset(1, 0.1, PictureType::kI, 320, 240);
    (void)norm.process(raw, &pair.current, out);
    REQUIRE(norm.measure_back(1, mvnav::Pose2{}, back, 0, false));
    std::vector<double> err;
    for (const auto& o : back.vectors()) err.push_back(std::hypot(o.motion_px().x() - 1.0, o.motion_px().y() - 1.0));
    std::sort(err.begin(), err.end());
    worst = err[err.size() * 9 / 10];  // the 90th percentile
    return back.size();
  };
  mvnav::RefineParams two;
  two.key_iterations = 0;  // the field's own two steps
  double worst_two = 0.0, worst_key = 0.0;
  const std::size_t n_two = measured(two, worst_two), n_key = measured({}, worst_key);
  INFO("two steps: " << n_two << " blocks, 90th percentile error " << worst_two << " px; key steps: " << n_key
                     << " blocks, " << worst_key << " px");
  CHECK(n_key >= 250);
  CHECK(n_key >= n_two);
  CHECK(worst_key < 0.02);
  CHECK(worst_key < worst_two / 2);
  mvnav::RefineParams bad;
  bad.key_iterations = 11;
  CHECK_THROWS_AS(mvnav::MotionNormaliser(bad), mvnav::ConfigError);
  bad = {};
  bad.converged_px = -0.1;
  CHECK_THROWS_AS(mvnav::MotionNormaliser(bad), mvnav::ConfigError);
}

TEST_CASE("vector_refine: a macroblock's partitions that moved alike are measured as one block", "[core][refine]") {
  // H.264-style 8x8 partitions over every macroblock of a picture that moved 3 px left and 2 up;
  // in one macroblock a partition points 3 px elsewhere (a wrong or repeated match).
  const int W = 320, H = 240, mx = 3, my = 2;
  const ShiftedPair pair(31337, mx, my);
  MotionField raw(W, H);
  raw.reset(1, 0.1, PictureType::kP, W, H);
  const int odd_col = 7, odd_row = 6;
  for (int row = 0; row < H / 16; ++row)
    for (int col = 0; col < W / 16; ++col)
      for (int q = 0; q < 4; ++q) {
        mvnav::BlockVector v;
        v.w = v.h = 8;
        v.dst_x = static_cast<std::int16_t>(col * 16 + (q % 2) * 8 + 4);
        v.dst_y = static_cast<std::int16_t>(row * 16 + (q / 2) * 8 + 4);
        const bool odd = col == odd_col && row == odd_row && q == 3;
        v.motion_x = (mx + (odd ? 3 : 0)) * 4, v.motion_y = my * 4, v.motion_scale = 4;
        raw.add(v);
      }
  const std::vector<mvnav::PastPicture> past = {{0, pair.previous.view()}};
  MotionField out;
  const auto st = mvnav::refine_field(raw, pair.current.view(), past, 1, {}, out, 0);
  int whole = 0, parts = 0, odd_parts = 0;
  for (const auto& o : out.vectors()) {
    (o.w == 16 ? whole : parts) += 1;
    if (o.w == 8 && o.dst_x / 16 == odd_col && o.dst_y / 16 == odd_row) ++odd_parts;
    // every measured block at the motion (the odd partition's block too, from its seed 3 px off or dropped)
    if (o.motion_scale == 0 || o.w != 16) continue;
    CHECK(o.motion_px().x() == Approx(mx).margin(0.05));
    CHECK(o.motion_px().y() == Approx(my).margin(0.05));
    CHECK(o.dst_x % 16 == 8);
    CHECK(o.dst_y % 16 == 8);
  }
  INFO(whole << " whole blocks, " << parts << " partitions, " << st.refined << " refined");
  // All macroblocks but the odd one (and the edge ones whose match leaves the picture) as one block.
  CHECK(whole >= (W / 16 - 1) * (H / 16 - 1) - 1);
  CHECK(whole <= (W / 16) * (H / 16) - 1);
  CHECK(odd_parts >= 3);  // the odd macroblock's partitions stay apart
  CHECK(parts == odd_parts);
  // Not merged (mount calibration): every partition measured on its own.
  mvnav::RefineParams apart;
  apart.merge_partitions = false;
  MotionField separate;
  (void)mvnav::refine_field(raw, pair.current.view(), past, 1, apart, separate, 0);
  CHECK(std::none_of(separate.vectors().begin(), separate.vectors().end(), [](const auto& o) { return o.w == 16; }));
  CHECK(separate.size() * 100 >= 4 * static_cast<std::size_t>(whole) * 95);  // the edges' partitions may leave the picture
}
