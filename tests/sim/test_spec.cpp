// A run's pieces as typed (spec.hpp): segments, rectangles and glare spots in cm, degrees and
// grey levels, every refusal naming the label, the text and the field; and the surface by name.
#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/sim/procedural.hpp"
#include "mvnav/sim/spec.hpp"

#include <numbers>

using Catch::Matchers::Contains;

TEST_CASE("parse_segment: cm/s, deg/s and seconds as m/s, rad/s and seconds", "[sim][spec]") {
  const mvnav::sim::Segment s = mvnav::sim::parse_segment("10, -90 ,2.5", "--segment");
  CHECK(s.v_m_s == Approx(0.1));
  CHECK(s.w_rad_s == Approx(-std::numbers::pi / 2));
  CHECK(s.duration_s == 2.5);
  CHECK_THROWS_WITH(mvnav::sim::parse_segment("10,abc,3", "--segment"),
                    "--segment '10,abc,3': W_DEG_S (field 2 of V_CM_S,W_DEG_S,SECONDS): expected a number, got 'abc'");
  CHECK_THROWS_WITH(mvnav::sim::parse_segment("10,3", "--segment"),
                    "--segment '10,3': expected V_CM_S,W_DEG_S,SECONDS (3 comma-separated numbers), got 2 fields");
  CHECK_THROWS_WITH(mvnav::sim::parse_segment("10,0,0", "seg"),
                    "seg '10,0,0': SECONDS must be a positive duration, got 0");
  CHECK_THROWS_WITH(mvnav::sim::parse_segment("1001,0,1", "seg"), Contains("V_CM_S must be within +-1000 cm/s"));
  CHECK_THROWS_WITH(mvnav::sim::parse_segment("0,-3601,1", "seg"), Contains("W_DEG_S must be within +-3600 deg/s"));
}

TEST_CASE("parse_rect: centre and sides in cm, the angle and grey optional", "[sim][spec]") {
  const mvnav::sim::FloorRect plain = mvnav::sim::parse_rect("60,-10,20,10", "--rect");
  CHECK(plain.center_x_m == Approx(0.6));
  CHECK(plain.center_y_m == Approx(-0.1));
  CHECK(plain.length_m == Approx(0.2));
  CHECK(plain.width_m == Approx(0.1));
  CHECK(plain.angle_rad == mvnav::sim::FloorRect{}.angle_rad);
  CHECK(plain.reflectance == mvnav::sim::FloorRect{}.reflectance);
  const mvnav::sim::FloorRect full = mvnav::sim::parse_rect("0,0,1,1,90,51", "--rect");
  CHECK(full.angle_rad == Approx(std::numbers::pi / 2));
  CHECK(full.reflectance == Approx(0.2f));
  CHECK_THROWS_WITH(mvnav::sim::parse_rect("1,2,3", "--rect"),
                    "--rect '1,2,3': expected X_CM,Y_CM,LENGTH_CM,WIDTH_CM,[ANGLE_DEG],[GREY] (4 to 6 comma-separated "
                    "numbers), got 3 fields");
  CHECK_THROWS_WITH(mvnav::sim::parse_rect("1,2,-3,4", "--rect"),
                    "--rect '1,2,-3,4': LENGTH_CM and WIDTH_CM must be positive");
  CHECK_THROWS_WITH(mvnav::sim::parse_rect("1,2,3,4,5,256", "--rect"),
                    Contains("GREY must be a grey level 0..255, got 256"));
}

TEST_CASE("parse_glare: centre, radius and strength", "[sim][spec]") {
  const mvnav::sim::GlareSpot g = mvnav::sim::parse_glare("80,40,10,60", "--glare");
  CHECK(g.u_px == 80.0);
  CHECK(g.v_px == 40.0);
  CHECK(g.radius_px == 10.0);
  CHECK(g.strength_levels == 60.0);
  CHECK_THROWS_WITH(mvnav::sim::parse_glare("1,2,0,4", "--glare"),
                    "--glare '1,2,0,4': RADIUS_PX must be positive, got 0");
  CHECK_THROWS_WITH(mvnav::sim::parse_glare("1,2,3,1001", "--glare"), Contains("STRENGTH must be 0..1000 grey levels"));
  CHECK_THROWS_WITH(mvnav::sim::parse_glare("1,2,3,4,5", "--glare"),
                    Contains("(4 comma-separated numbers), got 5 fields"));
}

TEST_CASE("parse_surface_kind: the four names, anything else refused with the label", "[sim][spec]") {
  CHECK(mvnav::sim::parse_surface_kind("tiles", "--surface") == mvnav::sim::SurfaceKind::kTiles);
  CHECK(mvnav::sim::parse_surface_kind("paper", "--surface") == mvnav::sim::SurfaceKind::kPaper);
  CHECK_THROWS_WITH(mvnav::sim::parse_surface_kind("wood", "--surface"),
                    "--surface 'wood': expected carpet, tiles, glossy or paper");
}
