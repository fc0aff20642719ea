#include "bench_charts.hpp"

#include "mvnav/io/output_target.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <stdexcept>
#include <tuple>

namespace mvnav::bench {

void write_svg_file(const std::string& path, const std::string& svg) {
  mvnav::io::write_whole_file(path, svg.data(), svg.size());
}

namespace {

std::string slug(std::string s) {
  for (char& c : s) c = std::isalnum(static_cast<unsigned char>(c)) ? static_cast<char>(std::tolower(c)) : '_';
  return s;
}

}  // namespace

std::vector<std::string> write_odometry_charts(const std::string& dir, const std::vector<ErrorRecord>& records,
                                               const std::string& filter, bool calibrated, const std::string& prefix) {
  std::vector<std::string> written;
  std::vector<std::string> surfaces;  // in first-seen order
  for (const ErrorRecord& r : records)
    if (std::find(surfaces.begin(), surfaces.end(), r.surface) == surfaces.end()) surfaces.push_back(r.surface);
  const std::string cal = calibrated ? "calibrated" : "uncalibrated";
  for (const std::string kind : {"forward", "backward", "left", "right"}) {
    const bool translation = kind == "forward" || kind == "backward";
    const std::string x_label = translation ? "speed (cm/s)" : "rotation (deg)";
    // (surface, level) -> errors in run order.
    std::map<std::pair<std::string, int>, std::vector<std::pair<int, double>>> cells;
    std::set<int> levels;
    for (const ErrorRecord& r : records)
      if (r.kind == kind && r.filter == filter && r.calibrated == calibrated) {
        cells[{r.surface, r.level}].emplace_back(r.run, r.error_pct);
        levels.insert(r.level);
      }
    if (cells.empty()) continue;
    // Error % per run on the first surface, one line per level.
    viz::LineChart runs;
    runs.title = fmt::format("Error per run, {} on {} ({} filter, {})", kind, surfaces.front(), filter, cal);
    runs.x_label = "run";
    runs.y_label = "error (%)";
    for (const int level : levels) {
      auto it = cells.find({surfaces.front(), level});
      if (it == cells.end()) continue;
      auto pts = it->second;
      std::sort(pts.begin(), pts.end());
      viz::Series s{fmt::format("{} {}", level, translation ? "cm/s" : "deg"), {}};
      for (const auto& [run, e] : pts) s.points.emplace_back(run + 1, e);
      runs.series.push_back(std::move(s));
    }
    if (!runs.series.empty()) {
      const std::string path = fmt::format("{}/{}error_{}_{}.svg", dir, prefix, kind, slug(surfaces.front()));
      write_svg_file(path, viz::line_chart_svg(runs));
      written.push_back(path);
    }
    // Standard deviation and MAE per level, one line per surface.
    for (const bool mae : {false, true}) {
      viz::LineChart c;
      c.title = fmt::format("{} of error, {} ({} filter, {})", mae ? "Mean |error|" : "Std", kind, filter, cal);
      c.x_label = x_label;
      c.y_label = mae ? "mean |error| (%)" : "std of error (%)";
      for (const std::string& surface : surfaces) {
        viz::Series s{surface, {}};
        for (const int level : levels) {
          const auto it = cells.find({surface, level});
          if (it == cells.end() || it->second.empty()) continue;
          double sum = 0, abs_sum = 0;
          for (const auto& [run, e] : it->second) {
            sum += e;
            abs_sum += std::abs(e);
          }
          const double n = static_cast<double>(it->second.size());
          double v = abs_sum / n;
          if (!mae) {
            double ss = 0;
            for (const auto& [run, e] : it->second) ss += (e - sum / n) * (e - sum / n);
            v = n > 1 ? std::sqrt(ss / (n - 1)) : std::nan("");
          }
          s.points.emplace_back(level, v);
        }
        if (!s.points.empty()) c.series.push_back(std::move(s));
      }
      bool any = false;
      for (const auto& s : c.series)
        for (const auto& p : s.points) any = any || std::isfinite(p.second);
      if (!any) continue;
      const std::string path = fmt::format("{}/{}{}_{}.svg", dir, prefix, mae ? "mae" : "std", kind);
      write_svg_file(path, viz::line_chart_svg(c));
      written.push_back(path);
    }
  }
  return written;
}

std::vector<std::string> write_precipice_charts(const std::string& dir, const std::vector<StopRecord>& records,
                                                const std::string& prefix) {
  std::vector<std::string> written;
  std::vector<std::string> edges, methods;  // first-seen order
  for (const StopRecord& r : records) {
    if (std::find(edges.begin(), edges.end(), r.edge) == edges.end()) edges.push_back(r.edge);
    if (std::find(methods.begin(), methods.end(), r.method) == methods.end()) methods.push_back(r.method);
  }
  struct Cell {
    int runs = 0;
    int panics = 0;
    double panic_sum = 0.0;
    double stop_sum = 0.0;
    [[nodiscard]] double mean(bool standstill) const {
      return panics > 0 ? (standstill ? stop_sum : panic_sum) / panics : std::nan("");
    }
  };
  for (const std::string& edge : edges) {
    // (method, approach, speed) -> cell
    std::map<std::tuple<std::string, std::string, int>, Cell> cells;
    std::set<int> speeds;
    for (const StopRecord& r : records) {
      if (r.edge != edge) continue;
      Cell& c = cells[{r.method, r.approach, r.speed_cm_s}];
      ++c.runs;
      if (r.panicked && std::isfinite(r.panic_cm)) {
        ++c.panics;
        c.panic_sum += r.panic_cm;
        c.stop_sum += r.standstill_cm;
      }
      if (r.approach == "front") speeds.insert(r.speed_cm_s);
    }
    auto missed = [&](const std::string& method, const std::string& approach, const std::vector<int>& levels) {
      int m = 0;
      for (const int v : levels) {
        const auto it = cells.find({method, approach, v});
        if (it != cells.end()) m += it->second.runs - it->second.panics;
      }
      return m;
    };
    // Distance per speed, head on.
    viz::LineChart chart;
    chart.title = fmt::format("Distance to the edge per speed, head on, {} (mean of the runs)", edge);
    chart.x_label = "speed (cm/s)";
    chart.y_label = "camera foot point to the edge (cm)";
    chart.width_px = 900.0;  // room for the legend's names
    const std::vector<int> levels(speeds.begin(), speeds.end());
    for (const std::string& method : methods)
      for (const bool standstill : {false, true}) {
        const int miss = missed(method, "front", levels);
        viz::Series s{fmt::format("{} {}{}", method, standstill ? "standstill" : "at PANIC",
                                  miss > 0 ? fmt::format(" ({} missed)", miss) : ""),
                      {}};
        for (const int v : levels) {
          const auto it = cells.find({method, "front", v});
          s.points.emplace_back(v, it == cells.end() ? std::nan("") : it->second.mean(standstill));
        }
        chart.series.push_back(std::move(s));
      }
    bool any = false;
    for (const auto& s : chart.series)
      for (const auto& p : s.points) any = any || std::isfinite(p.second);
    if (any) {
      const std::string path = fmt::format("{}/{}{}_speed.svg", dir, prefix, slug(edge));
      write_svg_file(path, viz::line_chart_svg(chart));
      written.push_back(path);
    }
    // Side approaches at 15 cm/s.
    viz::BarChart bars;
    bars.title = fmt::format("Distance to the edge by approach, 15 cm/s, {} (mean of the runs)", edge);
    bars.x_label = "approach (edge at 40 deg for left / right)";
    bars.y_label = "camera foot point to the edge (cm)";
    bars.width_px = 900.0;
    const std::vector<std::string> approaches = {"left", "front", "right"};
    bars.group_labels = {"Left", "Front", "Right"};
    for (const std::string& method : methods)
      for (const bool standstill : {false, true}) {
        int miss = 0;
        for (const auto& a : approaches) miss += missed(method, a, {15});
        bars.series_names.push_back(fmt::format("{} {}{}", method, standstill ? "standstill" : "at PANIC",
                                                miss > 0 ? fmt::format(" ({} missed)", miss) : ""));
      }
    bool any_bar = false;
    for (const auto& a : approaches) {
      std::vector<double> row;
      for (const std::string& method : methods)
        for (const bool standstill : {false, true}) {
          const auto it = cells.find({method, a, 15});
          row.push_back(it == cells.end() ? std::nan("") : it->second.mean(standstill));
          any_bar = any_bar || std::isfinite(row.back());
        }
      bars.values.push_back(std::move(row));
    }
    if (any_bar) {
      const std::string path = fmt::format("{}/{}{}_side.svg", dir, prefix, slug(edge));
      write_svg_file(path, viz::bar_chart_svg(bars));
      written.push_back(path);
    }
  }
  return written;
}

}  // namespace mvnav::bench
