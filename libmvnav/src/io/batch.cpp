#include "mvnav/io/batch.hpp"

#include "mvnav/camera.hpp"
#include "mvnav/error.hpp"
#include "mvnav/trajectory_metrics.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <iterator>
#include <mutex>
#include <thread>
#include <unordered_map>

namespace mvnav::io {

void run_jobs(int jobs, std::size_t count, const std::function<void(std::size_t)>& job,
              const std::function<void(std::size_t)>& done) {
  if (jobs < 1) throw ConfigError(fmt::format("jobs must be >= 1, got {}", jobs));
  std::vector<std::exception_ptr> errors(count);
  std::atomic<std::size_t> next{0};
  std::mutex done_mutex;
  const auto worker = [&] {
    for (std::size_t i = next++; i < count; i = next++) {
      try {
        job(i);
      } catch (...) {
        errors[i] = std::current_exception();
      }
      if (done) {
        const std::lock_guard lock(done_mutex);
        done(i);
      }
    }
  };
  const auto threads = static_cast<std::size_t>(jobs) < count ? static_cast<std::size_t>(jobs) : count;
  std::vector<std::jthread> pool;
  for (std::size_t t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();  // the caller's thread is one of them
  pool.clear();
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
}

std::optional<std::filesystem::path> truth_file_next_to(const std::filesystem::path& video) {
  const auto truth = video.parent_path() / (video.stem().string() + "_truth.csv");
  std::error_code ec;
  if (std::filesystem::is_regular_file(truth, ec)) return truth;
  return std::nullopt;
}

TruthScore score_against_truth(std::span<const OdometryRow> rows, std::span<const TruthRow> truth,
                               const std::string& truth_name) {
  std::unordered_map<std::int64_t, Pose2> by_frame;
  for (const TruthRow& t : truth) by_frame.emplace(t.frame, t.pose);
  std::vector<Pose2> estimate, reference;
  for (const OdometryRow& r : rows)
    if (const auto it = by_frame.find(r.frame); it != by_frame.end()) {
      estimate.push_back(r.pose);
      reference.push_back(it->second);
    }
  if (estimate.size() < 2)
    throw FormatError(fmt::format("'{}': {} of the run's {} frames are in the truth file (need 2 or more)", truth_name,
                                  estimate.size(), rows.size()));
  TruthScore s;
  s.poses = estimate.size();
  const ApeResult ape = absolute_pose_error(estimate, reference);
  s.ape_rmse_m = ape.translation_stats_m.rmse;
  s.ape_max_m = ape.translation_stats_m.max;
  const RpeResult rpe = relative_pose_error(estimate, reference, 0.10);
  s.rpe_mean_pct = rpe.translation_stats_pct.mean;
  s.rpe_mean_deg_per_m = rpe.rotation_stats_deg_per_m.mean;
  return s;
}

namespace {

constexpr const char* kColumns[] = {"file",        "frames",     "distance_cm", "angle_deg",
                                    "x_cm",        "y_cm",       "yaw_deg",     "ape_rmse_cm",
                                    "ape_max_cm",  "rpe_pct",    "rpe_deg_per_m", "error"};

/// The cells of one entry, in the header's order (empty where there is nothing to say).
std::vector<std::string> cells(const BatchEntry& e) {
  if (!e.error.empty()) {  // a failed recording has no numbers to show, only why
    std::vector<std::string> c(std::size(kColumns));
    c.front() = e.file;
    c.back() = e.error;
    return c;
  }
  const auto num = [](double v, int decimals) { return std::isfinite(v) ? fmt::format("{:.{}f}", v, decimals) : ""; };
  std::vector<std::string> c{e.file, std::to_string(e.frames), num(e.distance_m * 100.0, 2),
                             num(rad_to_deg(e.turn_rad), 2), num(e.end_pose.x_m * 100.0, 2),
                             num(e.end_pose.y_m * 100.0, 2), num(rad_to_deg(e.end_pose.yaw_rad), 2)};
  if (e.score) {
    c.insert(c.end(), {num(e.score->ape_rmse_m * 100.0, 3), num(e.score->ape_max_m * 100.0, 3),
                       num(e.score->rpe_mean_pct, 3), num(e.score->rpe_mean_deg_per_m, 3)});
  } else {
    c.insert(c.end(), 4, "");
  }
  c.push_back(e.error);
  return c;
}


/// A CSV field, quoted when it holds a comma, quote or line break.
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (const char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

/// A Markdown table cell: pipes escaped, line breaks as spaces.
std::string md_cell(std::string s) {
  std::string out;
  for (const char ch : s) out += ch == '|' ? std::string("\\|") : ch == '\n' || ch == '\r' ? std::string(" ") : std::string(1, ch);
  return out;
}

}  // namespace

std::string batch_summary_csv(std::span<const BatchEntry> entries) {
  std::string out;
  for (std::size_t i = 0; i < std::size(kColumns); ++i) out += (i ? "," : "") + std::string(kColumns[i]);
  out += '\n';
  for (const BatchEntry& e : entries) {
    const auto c = cells(e);
    for (std::size_t i = 0; i < c.size(); ++i) out += (i ? "," : "") + csv_field(c[i]);
    out += '\n';
  }
  return out;
}

std::string batch_summary_markdown(std::span<const BatchEntry> entries) {
  std::string out = "|";
  for (const char* col : kColumns) out += fmt::format(" {} |", col);
  out += "\n|";
  for (std::size_t i = 0; i < std::size(kColumns); ++i) out += i == 0 || i == std::size(kColumns) - 1 ? "---|" : "---:|";
  out += '\n';
  for (const BatchEntry& e : entries) {
    out += "|";
    for (const std::string& c : cells(e)) out += fmt::format(" {} |", md_cell(c));
    out += '\n';
  }
  return out;
}

}  // namespace mvnav::io
