#include "mvnav/io/truth_csv.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <numbers>
#include <string_view>

namespace mvnav::io {

namespace {

std::vector<std::string_view> split_row(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.push_back(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (comma == std::string_view::npos) return out;
    start = comma + 1;
  }
}

}  // namespace

std::vector<TruthRow> read_truth_csv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(fmt::format("cannot open the truth file '{}': no such file or not readable", path));
  std::string line;
  if (!std::getline(in, line)) throw FormatError(fmt::format("truth file '{}' is empty", path));
  if (!line.empty() && line.back() == '\r') line.pop_back();
  static constexpr std::array<std::string_view, 5> kNames = {"frame", "time_s", "x_cm", "y_cm", "yaw_deg"};
  std::array<std::size_t, 5> col{};
  const auto header = split_row(line);
  for (std::size_t k = 0; k < kNames.size(); ++k) {
    std::size_t i = 0;
    while (i < header.size() && header[i] != kNames[k]) ++i;
    if (i == header.size())
      throw FormatError(fmt::format("truth file '{}':1: no column '{}' (expected the header of mvnav-sim --truth: "
                                    "frame,time_s,x_cm,y_cm,yaw_deg)",
                                    path, kNames[k]));
    col[k] = i;
  }
  std::vector<TruthRow> rows;
  std::size_t line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const auto cells = split_row(line);
    std::array<double, 5> v{};
    for (std::size_t k = 0; k < kNames.size(); ++k) {
      if (col[k] >= cells.size())
        throw FormatError(fmt::format("truth file '{}':{}: expected {} columns, got {}", path, line_no, header.size(),
                                      cells.size()));
      const std::string_view cell = cells[col[k]];
      const auto r = std::from_chars(cell.data(), cell.data() + cell.size(), v[k]);
      if (r.ec != std::errc() || r.ptr != cell.data() + cell.size() || !std::isfinite(v[k]))
        throw FormatError(fmt::format("truth file '{}':{}: column '{}': expected a finite number, got '{}'", path,
                                      line_no, kNames[k], cell));
    }
    TruthRow row;
    row.frame = static_cast<std::int64_t>(std::llround(v[0]));
    row.time_s = v[1];
    row.pose = Pose2{v[2] / 100.0, v[3] / 100.0, v[4] * std::numbers::pi / 180.0};
    if (!rows.empty() && row.frame <= rows.back().frame)
      throw FormatError(fmt::format("truth file '{}':{}: frame {} does not follow frame {}", path, line_no, row.frame,
                                    rows.back().frame));
    rows.push_back(row);
  }
  if (in.bad()) throw IoError(fmt::format("cannot read the truth file '{}'", path));
  if (rows.empty()) throw FormatError(fmt::format("truth file '{}' holds a header but no rows", path));
  return rows;
}

std::vector<Pose2> read_truth_poses(const std::string& path) {
  std::vector<Pose2> poses;
  for (const TruthRow& r : read_truth_csv(path)) poses.push_back(r.pose);
  return poses;
}

}  // namespace mvnav::io
