#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/sim/sensor.hpp"

#include <cmath>
#include <vector>

using namespace mvnav;
using namespace mvnav::sim;

TEST_CASE("An ideal sensor maps reflectance to grey levels with rounding", "[sim][sensor]") {
  const Sensor s({}, 4, 2, 1);
  const std::vector<float> r = {0.0f, 1.0f, 0.5f, 0.25f, 0.998f, 0.002f, 1.5f, -0.1f};
  GrayImage out;
  s.expose(r, 0, out);
  REQUIRE(out.width_px == 4);
  REQUIRE(out.height_px == 2);
  CHECK(out.pixels == std::vector<std::uint8_t>{0, 255, 128, 64, 254, 1, 255, 0});
}

TEST_CASE("Sensor noise is Gaussian with the given sigma and reproducible per frame", "[sim][sensor]") {
  SensorParams p;
  p.noise_sigma_levels = 4.0;
  const int w = 320, h = 240;
  const Sensor s(p, w, h, 99);
  const std::vector<float> grey(static_cast<std::size_t>(w * h), 0.5f);
  GrayImage a, b, c;
  s.expose(grey, 3, a);
  s.expose(grey, 3, b);
  s.expose(grey, 4, c);
  CHECK(a.pixels == b.pixels);
  CHECK(a.pixels != c.pixels);
  double sum = 0.0, sum2 = 0.0;
  for (const std::uint8_t v : a.pixels) {
    sum += v;
    sum2 += static_cast<double>(v) * v;
  }
  const double n = static_cast<double>(a.pixels.size());
  const double mean = sum / n;
  const double sd = std::sqrt(sum2 / n - mean * mean);
  CHECK(mean == Approx(127.5).margin(0.1));
  // Rounding to integers adds 1/12 of a level^2 of variance.
  CHECK(sd == Approx(std::sqrt(16.0 + 1.0 / 12.0)).epsilon(0.02));
}

TEST_CASE("Flicker scales each frame by a gain within the amplitude", "[sim][sensor]") {
  SensorParams p;
  p.flicker_amplitude = 0.1;
  const Sensor s(p, 8, 8, 5);
  double lo = 2.0, hi = 0.0;
  for (int f = 0; f < 200; ++f) {
    const double g = s.gain(f);
    CHECK(g == s.gain(f));
    lo = std::min(lo, g);
    hi = std::max(hi, g);
  }
  CHECK(lo >= 0.9);
  CHECK(hi <= 1.1);
  CHECK(hi - lo > 0.15);  // it does vary
  const std::vector<float> grey(64, 0.5f);
  GrayImage out;
  s.expose(grey, 17, out);
  CHECK(out.pixels[10] == static_cast<std::uint8_t>(std::lround(127.5 * s.gain(17))));
  CHECK(Sensor({}, 8, 8, 5).gain(17) == 1.0);
}

TEST_CASE("The glare spot is camera-fixed, peaks at its centre and falls off as a Gaussian", "[sim][sensor]") {
  SensorParams p;
  GlareSpot g;
  g.u_px = 20.5;
  g.v_px = 10.5;
  g.radius_px = 4.0;
  g.strength_levels = 100.0;
  p.glare = g;
  const Sensor s(p, 40, 30, 1);
  const std::vector<float> black(40 * 30, 0.0f);
  GrayImage out;
  s.expose(black, 0, out);
  CHECK(out.at(20, 10) == 100);
  CHECK(out.at(24, 10) == static_cast<std::uint8_t>(std::lround(100.0 * std::exp(-0.5))));
  CHECK(out.at(0, 29) == 0);
  GrayImage later;
  s.expose(black, 50, later);
  CHECK(later.pixels == out.pixels);
}

TEST_CASE("Exposure sub-frame times are centred on the frame time", "[sim][sensor]") {
  SensorParams p;
  CHECK(Sensor(p, 4, 4, 1).exposure_offsets_s(0.1) == std::vector<double>{0.0});
  p.exposure_fraction = 0.5;
  p.blur_subframes = 4;
  const std::vector<double> t = Sensor(p, 4, 4, 1).exposure_offsets_s(0.1);
  REQUIRE(t.size() == 4);
  CHECK(t[0] == Approx(-0.01875));
  CHECK(t[3] == Approx(0.01875));
  CHECK(t[0] + t[1] + t[2] + t[3] == Approx(0.0).margin(1e-15));
}

TEST_CASE("Sensor parameters out of range are refused", "[sim][sensor]") {
  SensorParams p;
  p.noise_sigma_levels = -1.0;
  CHECK_THROWS_AS(Sensor(p, 4, 4, 1), ConfigError);
  p = {};
  p.flicker_amplitude = 1.0;
  CHECK_THROWS_AS(Sensor(p, 4, 4, 1), ConfigError);
  p = {};
  p.exposure_fraction = 1.5;
  CHECK_THROWS_AS(Sensor(p, 4, 4, 1), ConfigError);
  p = {};
  p.glare = GlareSpot{};
  p.glare->radius_px = 0.0;
  CHECK_THROWS_AS(Sensor(p, 4, 4, 1), ConfigError);
  CHECK_THROWS_AS(Sensor({}, 0, 4, 1), ConfigError);
}
