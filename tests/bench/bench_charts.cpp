#include "bench_charts.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <stdexcept>

namespace mvnav::bench {

void write_svg_file(const std::string& path, const std::string& svg) {
  const std::string part = path + ".part";
  {
    std::ofstream out(part, std::ios::binary | std::ios::trunc);
    out << svg;
    out.flush();
    if (!out) {
      std::remove(part.c_str());
      throw std::runtime_error(fmt::format("cannot write '{}'", path));
    }
  }
  if (std::rename(part.c_str(), path.c_str()) != 0) {
    std::remove(part.c_str());
    throw std::runtime_error(fmt::format("cannot create '{}'", path));
  }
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

}  // namespace mvnav::bench
