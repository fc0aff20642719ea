// SVG pictures: well-formed XML, the trajectory map's path extent equals the trajectory's,
// the end-point error, the charts' bars and lines.
#include "catch.hpp"

#include "mvnav/error.hpp"
#include "mvnav/viz/svg.hpp"

#include <fmt/format.h>

#include <cmath>
#include <map>
#include <numbers>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

using namespace mvnav;
using namespace mvnav::viz;

namespace {

/// One parsed element: name, attributes, and the text directly inside it.
struct Element {
  std::string name;
  std::map<std::string, std::string> attrs;
  std::string text;
};

/// A small XML 1.0 well-formedness checker (the subset SVG writers produce: a prolog,
/// elements, attributes in double or single quotes, character data, the five predefined
/// entities and numeric character references; no DTD, CDATA or processing instructions
/// other than the prolog). Fails the test on the first error; returns every element.
std::vector<Element> parse_xml(const std::string& s) {
  std::vector<Element> out;
  std::vector<std::string> stack;
  std::size_t i = 0;
  auto fail = [&](const std::string& why) { FAIL("XML error at offset " << i << ": " << why); };
  auto check_entities = [&](const std::string& t) {
    for (std::size_t k = t.find('&'); k != std::string::npos; k = t.find('&', k + 1)) {
      const std::size_t e = t.find(';', k);
      if (e == std::string::npos) fail("unterminated entity");
      const std::string ent = t.substr(k + 1, e - k - 1);
      if (!(ent == "amp" || ent == "lt" || ent == "gt" || ent == "quot" || ent == "apos" ||
            std::regex_match(ent, std::regex("#[0-9]+|#x[0-9a-fA-F]+"))))
        fail("unknown entity &" + ent + ";");
    }
  };
  const std::regex name_re("[A-Za-z_:][A-Za-z0-9_:.-]*");
  if (s.rfind("<?xml", 0) == 0) {
    i = s.find("?>");
    if (i == std::string::npos) fail("unterminated prolog");
    i += 2;
  }
  bool root_seen = false;
  while (i < s.size()) {
    const std::size_t lt = s.find('<', i);
    const std::string text = s.substr(i, lt == std::string::npos ? std::string::npos : lt - i);
    if (text.find('>') != std::string::npos) fail("'>' in character data");
    check_entities(text);
    if (stack.empty() && text.find_first_not_of(" \t\r\n") != std::string::npos) fail("text outside the root");
    if (!stack.empty() && !out.empty()) out.back().text += text;
    if (lt == std::string::npos) break;
    i = lt;
    const std::size_t gt = s.find('>', i);
    if (gt == std::string::npos) fail("unterminated tag");
    std::string tag = s.substr(i + 1, gt - i - 1);
    i = gt + 1;
    if (tag.rfind("!--", 0) == 0) continue;
    if (!tag.empty() && tag[0] == '/') {
      const std::string name = tag.substr(1);
      if (stack.empty() || stack.back() != name) fail("mismatched </" + name + ">");
      stack.pop_back();
      continue;
    }
    const bool self_closing = !tag.empty() && tag.back() == '/';
    if (self_closing) tag.pop_back();
    std::size_t k = 0;
    while (k < tag.size() && !std::isspace(static_cast<unsigned char>(tag[k]))) ++k;
    Element el;
    el.name = tag.substr(0, k);
    if (!std::regex_match(el.name, name_re)) fail("bad element name '" + el.name + "'");
    while (true) {
      while (k < tag.size() && std::isspace(static_cast<unsigned char>(tag[k]))) ++k;
      if (k >= tag.size()) break;
      const std::size_t eq = tag.find('=', k);
      if (eq == std::string::npos) fail("attribute without value in <" + el.name + ">");
      const std::string an = tag.substr(k, eq - k);
      if (!std::regex_match(an, name_re)) fail("bad attribute name '" + an + "'");
      if (eq + 1 >= tag.size() || (tag[eq + 1] != '"' && tag[eq + 1] != '\'')) fail("unquoted attribute " + an);
      const char q = tag[eq + 1];
      const std::size_t end = tag.find(q, eq + 2);
      if (end == std::string::npos) fail("unterminated attribute " + an);
      const std::string value = tag.substr(eq + 2, end - eq - 2);
      if (value.find('<') != std::string::npos) fail("'<' in attribute " + an);
      check_entities(value);
      if (el.attrs.count(an)) fail("duplicate attribute " + an);
      el.attrs[an] = value;
      k = end + 1;
    }
    if (stack.empty()) {
      if (root_seen) fail("second root element");
      root_seen = true;
    }
    out.push_back(el);
    if (!self_closing) stack.push_back(el.name);
  }
  if (!stack.empty()) fail("unclosed <" + stack.back() + ">");
  if (!root_seen) fail("no root element");
  return out;
}

const Element* by_id(const std::vector<Element>& els, const std::string& id) {
  for (const Element& e : els) {
    const auto it = e.attrs.find("id");
    if (it != e.attrs.end() && it->second == id) return &e;
  }
  return nullptr;
}

std::vector<std::pair<double, double>> parse_points(const std::string& pts) {
  std::vector<std::pair<double, double>> out;
  std::istringstream in(pts);
  std::string pair;
  while (in >> pair) {
    const auto comma = pair.find(',');
    out.emplace_back(std::stod(pair.substr(0, comma)), std::stod(pair.substr(comma + 1)));
  }
  return out;
}

/// The 6 numbers of transform="matrix(a b c d e f)".
std::vector<double> parse_matrix(const std::string& t) {
  std::smatch m;
  REQUIRE(std::regex_match(t, m, std::regex(R"(matrix\(([^ ]+) ([^ ]+) ([^ ]+) ([^ ]+) ([^ ]+) ([^ ]+)\))")));
  std::vector<double> v;
  for (std::size_t k = 1; k <= 6; ++k) v.push_back(std::stod(m[k]));
  return v;
}

}  // namespace

TEST_CASE("xml_escape and the checker agree", "[viz][svg]") {
  CHECK(xml_escape("a<b>&\"c'\x01") == "a&lt;b&gt;&amp;&quot;c&apos;?");
  parse_xml("<a x=\"" + xml_escape("<&>\"") + "\">" + xml_escape("1 < 2 & 3") + "</a>");
}

TEST_CASE("nice_ticks cover the range with round steps", "[viz][svg]") {
  for (const auto& [lo, hi] : {std::pair{0.0, 1.0}, std::pair{-3.2, 17.9}, std::pair{0.013, 0.0171}, std::pair{5.0, 5.0},
                              std::pair{-250.0, 1234.0}}) {
    const auto t = nice_ticks(lo, hi, 8);
    REQUIRE(t.size() >= 2);
    CHECK(t.size() <= 12);
    const double step = t[1] - t[0];
    CHECK(t.front() <= lo + 1e-9 * step);  // a tick on lo counts, to rounding
    CHECK(t.back() >= hi - 1e-9 * step);
    const double mant = step / std::pow(10.0, std::floor(std::log10(step)));
    CHECK((std::abs(mant - 1) < 1e-9 || std::abs(mant - 2) < 1e-9 || std::abs(mant - 5) < 1e-9 ||
           std::abs(mant - 10) < 1e-9));
  }
}

TEST_CASE("trajectory map: well-formed, the path's extent is the trajectory's", "[viz][svg]") {
  // An arc: 60 cm forward while turning 90 deg left, then 20 cm straight; truth slightly longer.
  TrajectoryMap map;
  map.title = "arc <test> & map";
  Pose2 p{}, t{};
  map.estimate.push_back(p);
  map.truth.push_back(t);
  for (int k = 0; k < 80; ++k) {
    const double ds = 0.01, dpsi = k < 60 ? std::numbers::pi / 2 / 60 : 0.0;
    p = compose(p, Pose2{ds, 0.0, dpsi});
    t = compose(t, Pose2{ds * 1.02, 0.0, dpsi});
    map.estimate.push_back(p);
    map.truth.push_back(t);
  }
  const std::string svg = trajectory_map_svg(map);
  const auto els = parse_xml(svg);
  REQUIRE(els.front().name == "svg");
  const Element* est = by_id(els, "estimate");
  const Element* tru = by_id(els, "truth");
  const Element* grp = by_id(els, "map");
  REQUIRE(est != nullptr);
  REQUIRE(tru != nullptr);
  REQUIRE(grp != nullptr);
  const auto pts = parse_points(est->attrs.at("points"));
  REQUIRE(pts.size() == map.estimate.size());
  double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9, txmin = 1e9, txmax = -1e9, tymin = 1e9, tymax = -1e9;
  for (std::size_t k = 0; k < pts.size(); ++k) {
    xmin = std::min(xmin, pts[k].first);
    xmax = std::max(xmax, pts[k].first);
    ymin = std::min(ymin, pts[k].second);
    ymax = std::max(ymax, pts[k].second);
    txmin = std::min(txmin, map.estimate[k].x_m * 100);
    txmax = std::max(txmax, map.estimate[k].x_m * 100);
    tymin = std::min(tymin, map.estimate[k].y_m * 100);
    tymax = std::max(tymax, map.estimate[k].y_m * 100);
  }
  CHECK(xmin == Approx(txmin).margin(1e-3));
  CHECK(xmax == Approx(txmax).margin(1e-3));
  CHECK(ymin == Approx(tymin).margin(1e-3));
  CHECK(ymax == Approx(tymax).margin(1e-3));
  // The group's transform: equal scale on both axes, y up, and the path inside the picture.
  const auto m = parse_matrix(grp->attrs.at("transform"));
  CHECK(m[0] > 0);
  CHECK(m[3] == Approx(-m[0]));
  CHECK(m[1] == 0);
  CHECK(m[2] == 0);
  const double w = std::stod(els.front().attrs.at("width")), h = std::stod(els.front().attrs.at("height"));
  for (const auto& [x, y] : pts) {
    const double px = m[0] * x + m[4], py = m[3] * y + m[5];
    CHECK((px > 0 && px < w && py > 0 && py < h));
  }
  // The grid spans at least the thesis' 100 x 100 cm: (w - margins) / scale >= 100.
  CHECK((w - 94) / m[0] >= 100.0);
  // End-point error: stated in the legend, equal to the distance of the last poses.
  const double err = std::hypot(map.estimate.back().x_m - map.truth.back().x_m,
                                map.estimate.back().y_m - map.truth.back().y_m) * 100;
  bool stated = false;
  for (const Element& e : els)
    if (e.name == "text" && e.text.find("end-point error") != std::string::npos) {
      stated = true;
      CHECK(e.text.find(fmt::format("{:.2f}", err)) != std::string::npos);
    }
  CHECK(stated);
  CHECK(svg.find("arc &lt;test&gt; &amp; map") != std::string::npos);
  CHECK(by_id(els, "end-error") != nullptr);
  // Axis units.
  CHECK(svg.find("x (cm)") != std::string::npos);
  CHECK(svg.find("y (cm)") != std::string::npos);
}

TEST_CASE("trajectory map without truth, and bad input", "[viz][svg]") {
  TrajectoryMap map;
  map.estimate = {Pose2{}, Pose2{0.5, 0.0, 0.0}};
  const auto els = parse_xml(trajectory_map_svg(map));
  CHECK(by_id(els, "truth") == nullptr);
  CHECK(by_id(els, "end-error") == nullptr);
  map.estimate.clear();
  CHECK_THROWS_AS(trajectory_map_svg(map), ConfigError);
  map.estimate = {Pose2{std::nan(""), 0, 0}};
  CHECK_THROWS_AS(trajectory_map_svg(map), ConfigError);
}

TEST_CASE("bar chart: one bar per finite value, negative bars below the zero line", "[viz][svg]") {
  BarChart c;
  c.title = "MAE per speed";
  c.x_label = "speed (cm/s)";
  c.y_label = "error (%)";
  c.series_names = {"brick", "carpet"};
  c.group_labels = {"5", "10", "15"};
  c.values = {{1.0, -0.5}, {2.0, std::nan("")}, {0.5, 0.25}};
  const auto els = parse_xml(bar_chart_svg(c));
  std::vector<const Element*> bars;
  for (const Element& e : els)
    if (e.name == "rect" && e.attrs.count("class") && e.attrs.at("class") == "bar") bars.push_back(&e);
  REQUIRE(bars.size() == 5);
  // Heights proportional to |value|: bar 0 (1.0) is twice bar 4 (0.5)... bar order = groups then series.
  auto height = [](const Element* e) { return std::stod(e->attrs.at("height")); };
  CHECK(height(bars[0]) == Approx(2 * height(bars[3])).epsilon(1e-3));
  CHECK(height(bars[1]) == Approx(height(bars[3])).epsilon(1e-3));
  // The negative bar starts where the positive ones end (the zero line).
  const double zero_y = std::stod(bars[0]->attrs.at("y")) + height(bars[0]);
  CHECK(std::stod(bars[1]->attrs.at("y")) == Approx(zero_y).margin(1e-2));
  c.values.pop_back();
  CHECK_THROWS_AS(bar_chart_svg(c), ConfigError);
}

TEST_CASE("line chart: one polyline per series, gaps at NaN", "[viz][svg]") {
  LineChart c;
  c.title = "std of error";
  c.x_label = "speed (cm/s)";
  c.y_label = "std (%)";
  c.series = {{"brick", {{5, 1.0}, {10, 0.7}, {15, 1.1}}}, {"tile", {{5, 2.0}, {10, std::nan("")}, {15, 1.5}}}};
  const auto els = parse_xml(line_chart_svg(c));
  int lines = 0;
  for (const Element& e : els)
    if (e.name == "polyline" && e.attrs.count("class") && e.attrs.at("class") == "series") ++lines;
  CHECK(lines == 3);  // brick whole; tile split by its NaN
  c.series = {{"none", {{1, std::nan("")}}}};
  CHECK_THROWS_AS(line_chart_svg(c), ConfigError);
}
