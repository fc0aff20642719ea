// Numbers and lists as typed (text.hpp), the odometry method by name (pipeline.hpp) and the
// LOST row of a cliff watch's CSV (cliff_watch.hpp).
#include "catch.hpp"

#include "mvnav/cliff_watch.hpp"
#include "mvnav/error.hpp"
#include "mvnav/pipeline.hpp"
#include "mvnav/text.hpp"

#include <string>
#include <vector>

TEST_CASE("split_commas: parts trimmed of blanks, empty parts kept", "[core][text]") {
  CHECK(mvnav::split_commas(" a, b\t,,c ") == std::vector<std::string>{"a", "b", "", "c"});
  CHECK(mvnav::split_commas("") == std::vector<std::string>{""});
  CHECK(mvnav::split_commas("x y") == std::vector<std::string>{"x y"});
}

TEST_CASE("parse_number: the whole text as a finite number, or an error quoting it", "[core][text]") {
  CHECK(mvnav::parse_number("+1.5", "w") == 1.5);
  CHECK(mvnav::parse_number("-2e3", "w") == -2000.0);
  CHECK_THROWS_WITH(mvnav::parse_number("1.5x", "--size width"), "--size width: expected a number, got '1.5x'");
  CHECK_THROWS_AS(mvnav::parse_number("", "w"), mvnav::ConfigError);
  CHECK_THROWS_AS(mvnav::parse_number("1e999", "w"), mvnav::ConfigError);  // not finite
  CHECK_THROWS_AS(mvnav::parse_number("nan", "w"), mvnav::ConfigError);
}

TEST_CASE("parse_odometry_method: planar or thesis, anything else named", "[core][text]") {
  CHECK(mvnav::parse_odometry_method("planar", "--method") == mvnav::OdometryMethod::kPlanar);
  CHECK(mvnav::parse_odometry_method("thesis", "--method") == mvnav::OdometryMethod::kThesis);
  CHECK_THROWS_WITH(mvnav::parse_odometry_method("Planar", "--method"), "--method Planar: expected planar or thesis");
}

TEST_CASE("format_cliff_lost_row: the next frame, LOST, the last flags, PANIC for the lost input", "[core][text]") {
  mvnav::PrecipiceReport last;
  last.watching = true;
  last.warning = false;
  CHECK(mvnav::format_cliff_lost_row(12, 1.25, last, 3.5) == "12,1.250000,LOST,1,0,1,PANIC,input lost,3.500");
}
