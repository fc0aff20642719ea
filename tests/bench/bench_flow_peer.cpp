// bench_flow_peer: the library's default motion path next to the optical flow a user would
// otherwise compute on the decoded frames (OpenCV), each feeding the same floor fit.
//
//   build/tests/bench/mvnav_bench_flow_peer VIDEO... [--truth FILE] [--csv FILE]
//   build/tests/bench/mvnav_bench_flow_peer --runs-dir DIR [--encoders a,b,...] [--csv FILE]
//       [--methods ours_pipeline,ours,farneback,lk,dis_fast,dis_medium] [--direction backward|forward]
//       [--farneback-levels N] [--trace FILE]
//
// Built only when OpenCV (core, imgproc, video) is found; OpenCV is a bench-only package
// (tests/bench/bench-packages.txt), never a dependency of the library, the tools or the tests.
//
// Inputs: video files written from simulated runs, each with its ground truth as mvnav-sim
// writes it (frame,time_s,x_cm,y_cm,yaw_deg): NAME_truth.csv next to NAME.ext, or --truth FILE
// for every video given. --runs-dir walks DIR/*/ for a truth.csv and *.mp4 beside it (the
// layout tests/bench/foreign_encoders.sh writes: CASE-FPS/ENCODER.mp4).
//
// Per input, each frame is decoded once (MvSource: the motion field and the luma), and every
// method measures that frame's motion in turn, so all timings are taken side by side:
//  ours_pipeline  mvnav-odom's whole default path: OdometryPipeline (the measurement below,
//              long baselines for slow frames, anchors and key frames); its time includes
//              its planar fits;
//  ours        the default path's one-frame measurement: MotionNormaliser (vector_refine.hpp)
//              on the decoded field and luma, then compute_texture_centroids() on the result;
//  ours_iter0  the same with RefineParams::iterations = 0 (mvnav-odom --refine-iterations 0:
//              the decoded vectors with their reference identified, no Lucas-Kanade; asked
//              for with --methods, not in the default list);
//  farneback   cv::calcOpticalFlowFarneback (pyr 0.5, 3 levels, window 15, 3 iterations,
//              poly_n 5, sigma 1.2: OpenCV's sample values), sampled at each block centre;
//  lk          cv::calcOpticalFlowPyrLK (window 21, 3 pyramid levels: OpenCV's defaults) of a
//              point at each block centre of the evaluated area; lost points are dropped;
//  dis_fast    cv::DISOpticalFlow, PRESET_FAST, sampled at each block centre;
//  dis_medium  the same, PRESET_MEDIUM.
// A peer's flow sample becomes a BlockVector of a synthetic field (dst = block centre, 16x16,
// past reference, motion in 1/4096 px), with the decoded frame's index and time, type P except
// for the first frame (I, no vectors). Every method's field then goes through its own
// PlanarOdometry with the default PlanarParams (what mvnav-odom uses for mpeg4 and h264), so
// only the source of the motion differs. The peers get no texture centroids: a dense flow
// sample is the motion at the sampled point already.
//
// Flow direction. BlockVector's motion is the displacement from a block centre in the current
// frame to where its content sits in the previous one. --direction backward (the default)
// computes exactly that: the flow from the current luma to the previous one, sampled at the
// block centre. --direction forward computes the flow previous -> current and takes minus the
// flow sampled at the block centre; that is the motion of the previous frame's point at the
// centre, not of the current frame's, off by about J * flow where the flow varies across the
// image (perspective), so it biases the peers; it is kept to show how much.
//
// Timing, µs/frame, medians over the frames that have a previous frame: "flow" is the motion
// measurement alone (ours: MotionNormaliser + centroids, including the copy of the luma it
// keeps; a peer: the OpenCV call + sampling + building the field), "planar" the
// PlanarOdometry update of that field. Decoding is shared and not counted (the encoder's
// vectors come with it). cv::setNumThreads(1): every method runs on one thread. Dense flows
// are computed on the whole frame; LK tracks only the points the fit uses.
//
// Errors, from the truth (the run is classified by it): rotation when the path is shorter than
// 2 cm, translation when |yaw| < 1 deg, else arc. Translation: (distance - path) / path;
// rotation: (turn - yaw) / |yaw|; arc: |end point - true end point| / path; all in %.
// Prints a Markdown table per input and a summary per method; --csv FILE writes one row per
// input and method, --trace FILE one row per frame and method (the planar step).
#include "mvnav/av/ffmpeg_log.hpp"
#include "mvnav/av/mv_source.hpp"
#include "mvnav/camera.hpp"
#include "mvnav/io/output_target.hpp"
#include "mvnav/pipeline.hpp"
#include "mvnav/planar.hpp"
#include "mvnav/texture_centroid.hpp"
#include "mvnav/vector_refine.hpp"

#include <fmt/format.h>

#include <opencv2/core.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double us_since(Clock::time_point t0) { return std::chrono::duration<double, std::micro>(Clock::now() - t0).count(); }

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep))
    if (!item.empty()) out.push_back(item);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Truth

enum class Kind { kTranslation, kRotation, kArc };

const char* to_string(Kind k) {
  switch (k) {
    case Kind::kTranslation: return "translation";
    case Kind::kRotation: return "rotation";
    case Kind::kArc: return "arc";
  }
  return "?";
}

struct Truth {
  double path_cm = 0.0;       ///< length of the rotation centre's path
  double signed_path_cm = 0.0;  ///< the same, steps against the heading counted negative
  double yaw_deg = 0.0;       ///< end yaw relative to the start, unwrapped
  double end_x_cm = 0.0;      ///< end point in the start frame
  double end_y_cm = 0.0;
  Kind kind = Kind::kTranslation;
};

double wrap_deg(double a) {
  a = std::fmod(a + 180.0, 360.0);
  if (a < 0) a += 360.0;
  return a - 180.0;
}

Truth read_truth(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("cannot open the truth file '{}'", path));
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(fmt::format("'{}' is empty", path));
  const std::vector<std::string> header = split(line, ',');
  auto column = [&](const char* name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw std::runtime_error(fmt::format("'{}': no column '{}'", path, name));
    return static_cast<std::size_t>(it - header.begin());
  };
  const std::size_t cx = column("x_cm"), cy = column("y_cm"), cyaw = column("yaw_deg");
  struct Row {
    double x, y, yaw;
  };
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> f = split(line, ',');
    if (f.size() < header.size()) throw std::runtime_error(fmt::format("'{}': short row '{}'", path, line));
    rows.push_back({std::stod(f[cx]), std::stod(f[cy]), std::stod(f[cyaw])});
  }
  if (rows.empty()) throw std::runtime_error(fmt::format("'{}' has no rows", path));
  Truth t;
  const double to_rad = std::numbers::pi / 180.0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const double dx = rows[i].x - rows[i - 1].x, dy = rows[i].y - rows[i - 1].y;
    const double d = std::hypot(dx, dy);
    const double h = rows[i - 1].yaw * to_rad;
    t.path_cm += d;
    t.signed_path_cm += dx * std::cos(h) + dy * std::sin(h) < 0 ? -d : d;
    t.yaw_deg += wrap_deg(rows[i].yaw - rows[i - 1].yaw);
  }
  const double c = std::cos(rows[0].yaw * to_rad), s = std::sin(rows[0].yaw * to_rad);
  const double ex = rows.back().x - rows[0].x, ey = rows.back().y - rows[0].y;
  t.end_x_cm = c * ex + s * ey;
  t.end_y_cm = -s * ex + c * ey;
  t.kind = t.path_cm < 2.0 ? Kind::kRotation : std::abs(t.yaw_deg) < 1.0 ? Kind::kTranslation : Kind::kArc;
  return t;
}

// ---------------------------------------------------------------------------------------------
// Methods

enum class MethodId { kOursPipeline, kOurs, kOursIter0, kFarneback, kLk, kDisFast, kDisMedium };

struct MethodInfo {
  MethodId id;
  const char* name;
};

constexpr MethodInfo kMethods[] = {{MethodId::kOursPipeline, "ours_pipeline"},
                                   {MethodId::kOurs, "ours"},
                                   {MethodId::kOursIter0, "ours_iter0"},
                                   {MethodId::kFarneback, "farneback"},
                                   {MethodId::kLk, "lk"},
                                   {MethodId::kDisFast, "dis_fast"},
                                   {MethodId::kDisMedium, "dis_medium"}};

constexpr int kBlock = 16;
constexpr int kScale = 4096;

/// One block vector from a motion (centre -> previous frame), px.
mvnav::BlockVector block_vector(int cx, int cy, double mx_px, double my_px) {
  mvnav::BlockVector v;
  v.source = -1;
  v.w = v.h = kBlock;
  v.dst_x = static_cast<std::int16_t>(cx);
  v.dst_y = static_cast<std::int16_t>(cy);
  v.motion_x = static_cast<std::int32_t>(std::lround(mx_px * kScale));
  v.motion_y = static_cast<std::int32_t>(std::lround(my_px * kScale));
  v.motion_scale = kScale;
  v.src_x = static_cast<std::int16_t>(cx + v.motion_x / kScale);  // truncated, as FFmpeg's
  v.src_y = static_cast<std::int16_t>(cy + v.motion_y / kScale);
  return v;
}

/// Flow at libmvnav's block centre (cx, cy) = OpenCV's (cx - 0.5, cy - 0.5): the mean of the
/// four pixels around it.
cv::Point2f sample_centre(const cv::Mat& flow, int cx, int cy) {
  const cv::Point2f a = flow.at<cv::Point2f>(cy - 1, cx - 1), b = flow.at<cv::Point2f>(cy - 1, cx);
  const cv::Point2f c = flow.at<cv::Point2f>(cy, cx - 1), d = flow.at<cv::Point2f>(cy, cx);
  return (a + b + c + d) * 0.25f;
}

struct Options {
  std::vector<std::string> videos;
  std::string truth;
  std::string runs_dir;
  std::vector<std::string> encoders;  // --runs-dir: file stems to take (empty: all)
  std::vector<MethodId> methods;
  std::string csv;
  bool backward = true;
  int farneback_levels = 3;
  std::string trace;  // --trace FILE: every step of every method
};

/// One method's state over an input.
class Runner {
 public:
  Runner(MethodInfo info, const Options& opt)
      : info_(info), backward_(opt.backward), farneback_levels_(opt.farneback_levels),
        normaliser_(info.id == MethodId::kOursIter0 ? mvnav::RefineParams{.iterations = 0} : mvnav::RefineParams{}) {
    if (info.id == MethodId::kDisFast) dis_ = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_FAST);
    if (info.id == MethodId::kDisMedium) dis_ = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_MEDIUM);
  }
  [[nodiscard]] const MethodInfo& info() const { return info_; }

  /// Measures one decoded frame. `prev`: the previous frame's luma (nullptr for the first).
  void process(const mvnav::MotionField& raw, const mvnav::GrayImage& luma, const mvnav::GrayImage* prev) {
    if (!po_) {
      mvnav::CameraSetup setup;
      setup.width_px = raw.width_px();
      setup.height_px = raw.height_px();
      po_.emplace(setup, params_);
    }
    if (info_.id == MethodId::kOursPipeline) {
      process_pipeline(raw, luma, prev != nullptr);
      return;
    }
    const int top_px = static_cast<int>(params_.eval_top_fraction * raw.height_px());
    const auto t0 = Clock::now();
    if (info_.id == MethodId::kOurs || info_.id == MethodId::kOursIter0) {
      (void)normaliser_.process(raw, &luma, field_, top_px);
      mvnav::compute_texture_centroids(luma.view(), field_, top_px);
    } else {
      peer_field(raw, luma, prev, top_px);
    }
    const double flow_us = us_since(t0);
    const auto t1 = Clock::now();
    const mvnav::PlanarStep& st = po_->update(field_);
    const double planar_us = us_since(t1);
    if (prev != nullptr) {
      flow_us_.push_back(flow_us);
      planar_us_.push_back(planar_us);
      used_.push_back(st.used);
    }
    if (st.status == mvnav::PlanarStatus::kOk) ++ok_;
    if (trace_ != nullptr)
      *trace_ += fmt::format("{},{},{},{},{},{},{},{:.3f},{:.3f},{:.4f},{:.3f}\n", trace_input_, info_.name,
                             raw.frame_index(), mvnav::to_char(field_.type()), mvnav::to_string(st.status), st.used,
                             st.inliers, 1000.0 * st.forward_m, 1000.0 * st.lateral_m,
                             st.yaw_rad * 180.0 / std::numbers::pi, st.median_motion_px);
  }
  /// Appends one CSV row per step to `out` (nullptr: none).
  void set_trace(std::string* out, std::string input) {
    trace_ = out;
    trace_input_ = std::move(input);
  }

  /// Distance (m), turn (rad) and pose at the end.
  [[nodiscard]] std::tuple<double, double, mvnav::Pose2> end() const {
    if (pipeline_) return {pipeline_->last().distance_m, pipeline_->last().turn_rad, pipeline_->last().pose};
    return {po_->distance_m(), po_->turn_rad(), po_->pose()};
  }
  [[nodiscard]] const std::vector<double>& flow_us() const { return flow_us_; }
  [[nodiscard]] const std::vector<double>& planar_us() const { return planar_us_; }
  [[nodiscard]] double median_used() const {
    std::vector<double> u(used_.begin(), used_.end());
    return median(u);
  }
  [[nodiscard]] int ok_steps() const { return ok_; }

 private:
  /// mvnav-odom's whole default path (OdometryPipeline: the measurement above plus long
  /// baselines, anchors and key frames); its time is counted as flow, the fit included.
  void process_pipeline(const mvnav::MotionField& raw, const mvnav::GrayImage& luma, bool counted) {
    if (!pipeline_) {
      mvnav::CameraSetup setup;
      setup.width_px = raw.width_px();
      setup.height_px = raw.height_px();
      pipeline_.emplace(setup);
    }
    const auto t0 = Clock::now();
    const mvnav::PipelineFrame& f = pipeline_->push(raw, &luma);
    if (counted) {
      flow_us_.push_back(us_since(t0));
      planar_us_.push_back(0.0);
      used_.push_back(f.planar.used);
    }
    if (f.planar.status == mvnav::PlanarStatus::kOk) ++ok_;
  }

  void peer_field(const mvnav::MotionField& raw, const mvnav::GrayImage& luma, const mvnav::GrayImage* prev,
                  int top_px) {
    const int w = raw.width_px(), h = raw.height_px();
    field_.reset(raw.frame_index(), raw.time_s(), prev == nullptr ? mvnav::PictureType::kI : mvnav::PictureType::kP,
                 w, h);
    if (prev == nullptr) return;
    // OpenCV does not write its inputs; the casts only satisfy cv::Mat's constructor.
    const cv::Mat cur(luma.height_px, luma.width_px, CV_8UC1, const_cast<std::uint8_t*>(luma.pixels.data()));
    const cv::Mat old(prev->height_px, prev->width_px, CV_8UC1, const_cast<std::uint8_t*>(prev->pixels.data()));
    const cv::Mat& from = backward_ ? cur : old;
    const cv::Mat& to = backward_ ? old : cur;
    const float sign = backward_ ? 1.0f : -1.0f;
    const int cols = w / kBlock, rows = h / kBlock;
    if (info_.id == MethodId::kLk) {
      pts_.clear();
      for (int by = 0; by < rows; ++by)
        for (int bx = 0; bx < cols; ++bx) {
          const int cx = bx * kBlock + kBlock / 2, cy = by * kBlock + kBlock / 2;
          if (cy < top_px) continue;
          pts_.emplace_back(static_cast<float>(cx) - 0.5f, static_cast<float>(cy) - 0.5f);
        }
      cv::calcOpticalFlowPyrLK(from, to, pts_, next_, status_, err_, cv::Size(21, 21), 3);
      for (std::size_t i = 0; i < pts_.size(); ++i) {
        if (status_[i] == 0) continue;
        const cv::Point2f f = (next_[i] - pts_[i]) * sign;
        field_.add(block_vector(static_cast<int>(pts_[i].x + 0.5f), static_cast<int>(pts_[i].y + 0.5f), f.x, f.y));
      }
      return;
    }
    if (info_.id == MethodId::kFarneback)
      cv::calcOpticalFlowFarneback(from, to, flow_, 0.5, farneback_levels_, 15, 3, 5, 1.2, 0);
    else
      dis_->calc(from, to, flow_);
    for (int by = 0; by < rows; ++by)
      for (int bx = 0; bx < cols; ++bx) {
        const int cx = bx * kBlock + kBlock / 2, cy = by * kBlock + kBlock / 2;
        if (cy < top_px) continue;
        const cv::Point2f f = sample_centre(flow_, cx, cy) * sign;
        field_.add(block_vector(cx, cy, f.x, f.y));
      }
  }

  MethodInfo info_;
  bool backward_ = true;
  int farneback_levels_ = 3;
  mvnav::PlanarParams params_{};  // the defaults, for every method
  std::optional<mvnav::PlanarOdometry> po_;
  std::optional<mvnav::OdometryPipeline> pipeline_;
  mvnav::MotionNormaliser normaliser_;
  mvnav::MotionField field_;
  cv::Ptr<cv::DISOpticalFlow> dis_;
  cv::Mat flow_;
  std::vector<cv::Point2f> pts_, next_;
  std::vector<unsigned char> status_;
  std::vector<float> err_;
  std::vector<double> flow_us_, planar_us_;
  std::vector<int> used_;
  int ok_ = 0;
  std::string* trace_ = nullptr;
  std::string trace_input_;
};

// ---------------------------------------------------------------------------------------------
// Inputs and results

struct Input {
  std::string video;
  std::string truth;
  std::string run;      ///< the case (runs-dir: the directory's name; else the video's stem)
  std::string encoder;  ///< runs-dir: the video's stem; else ""
};

struct Result {
  std::string method;
  std::int64_t frames = 0;
  double distance_cm = 0, angle_deg = 0, x_cm = 0, y_cm = 0, yaw_deg = 0;
  double error_pct = 0;
  double flow_us = 0, planar_us = 0, used = 0;
  int ok_steps = 0;
};

struct InputResult {
  Input input;
  Truth truth;
  std::vector<Result> results;
  std::vector<std::vector<double>> flow_us;  // per method, every frame (for the pooled median)
  std::vector<std::vector<double>> planar_us;
};

double error_pct(const Truth& t, const Result& r) {
  switch (t.kind) {
    case Kind::kTranslation: return 100.0 * (r.distance_cm - t.signed_path_cm) / t.path_cm;
    case Kind::kRotation: return 100.0 * (r.angle_deg - t.yaw_deg) / std::abs(t.yaw_deg);
    case Kind::kArc: return 100.0 * std::hypot(r.x_cm - t.end_x_cm, r.y_cm - t.end_y_cm) / t.path_cm;
  }
  return 0.0;
}

InputResult run_input(const Input& in, const Options& opt, std::string* trace) {
  InputResult ir;
  ir.input = in;
  ir.truth = read_truth(in.truth);
  std::vector<Runner> runners;
  for (MethodId id : opt.methods)
    for (const MethodInfo& m : kMethods)
      if (m.id == id) runners.emplace_back(m, opt);
  for (Runner& r : runners) r.set_trace(trace, in.video);
  auto src = mvnav::av::MvSource::open(in.video);
  mvnav::MotionField raw;
  mvnav::GrayImage luma, prev;
  bool have_prev = false;
  std::int64_t frames = 0;
  while (src.next(raw, &luma)) {
    if (luma.width_px != raw.width_px() || luma.height_px != raw.height_px())
      throw std::runtime_error(fmt::format("'{}': frame {}: luma {}x{} for a {}x{} field", in.video, frames,
                                           luma.width_px, luma.height_px, raw.width_px(), raw.height_px()));
    // Each method in turn on the same frame, so all see the same machine load.
    for (Runner& r : runners) r.process(raw, luma, have_prev ? &prev : nullptr);
    prev = luma;
    have_prev = true;
    ++frames;
  }
  for (const Runner& r : runners) {
    Result res;
    res.method = r.info().name;
    res.frames = frames;
    const auto [distance_m, turn_rad, pose] = r.end();
    res.distance_cm = 100.0 * distance_m;
    res.angle_deg = turn_rad * 180.0 / std::numbers::pi;
    res.x_cm = 100.0 * pose.x_m;
    res.y_cm = 100.0 * pose.y_m;
    res.yaw_deg = pose.yaw_rad * 180.0 / std::numbers::pi;
    res.error_pct = error_pct(ir.truth, res);
    res.flow_us = median(r.flow_us());
    res.planar_us = median(r.planar_us());
    res.used = r.median_used();
    res.ok_steps = r.ok_steps();
    ir.results.push_back(res);
    ir.flow_us.push_back(r.flow_us());
    ir.planar_us.push_back(r.planar_us());
  }
  return ir;
}

std::vector<Input> collect_inputs(const Options& opt) {
  std::vector<Input> inputs;
  for (const std::string& v : opt.videos) {
    const fs::path p(v);
    Input in;
    in.video = v;
    in.run = p.stem().string();
    in.truth = !opt.truth.empty() ? opt.truth : (p.parent_path() / (p.stem().string() + "_truth.csv")).string();
    inputs.push_back(in);
  }
  if (!opt.runs_dir.empty()) {
    std::vector<fs::path> dirs;
    for (const auto& e : fs::directory_iterator(opt.runs_dir))
      if (e.is_directory() && fs::exists(e.path() / "truth.csv")) dirs.push_back(e.path());
    std::sort(dirs.begin(), dirs.end());
    for (const fs::path& d : dirs) {
      std::vector<fs::path> videos;
      for (const auto& e : fs::directory_iterator(d))
        if (e.is_regular_file() && e.path().extension() == ".mp4") videos.push_back(e.path());
      std::sort(videos.begin(), videos.end());
      for (const fs::path& v : videos) {
        const std::string stem = v.stem().string();
        if (!opt.encoders.empty() && std::find(opt.encoders.begin(), opt.encoders.end(), stem) == opt.encoders.end())
          continue;
        inputs.push_back({v.string(), (d / "truth.csv").string(), d.filename().string(), stem});
      }
    }
  }
  return inputs;
}

int usage(const char* argv0, int code) {
  fmt::print(code == 0 ? stdout : stderr,
             "usage: {} VIDEO... [--truth FILE] | --runs-dir DIR [--encoders a,b,...]\n"
             "       [--methods ours_pipeline,ours,farneback,lk,...] [--direction backward|forward] [--csv FILE]\n"
             "  VIDEO          a video with its truth NAME_truth.csv beside it (mvnav-sim --truth)\n"
             "  --truth FILE   the truth of every VIDEO given\n"
             "  --runs-dir DIR every DIR/*/ENCODER.mp4 with DIR/*/truth.csv (tests/bench/foreign_encoders.sh)\n"
             "  --encoders     with --runs-dir: only these file stems\n"
             "  --direction    backward (default): flow current -> previous at the block centre;\n"
             "                 forward: minus the flow previous -> current (first-order, biased)\n"
             "  --methods      ours_pipeline: mvnav-odom's whole default path (OdometryPipeline)\n"
             "                 ours_iter0 also: ours with RefineParams::iterations = 0 (mvnav-odom\n"
             "                 --refine-iterations 0: decoded vectors, reference identified, no Lucas-Kanade)\n"
             "  --farneback-levels N  pyramid levels above the base (default 3, OpenCV's sample)\n"
             "  --csv FILE     one row per input and method\n"
             "  --trace FILE   one row per frame and method: the planar step\n",
             argv0);
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  std::string methods = "ours_pipeline,ours,farneback,lk,dis_fast,dis_medium";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        fmt::print(stderr, "{} needs a value\n", a);
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "-h" || a == "--help") return usage(argv[0], 0);
    if (a == "--truth") opt.truth = value();
    else if (a == "--runs-dir") opt.runs_dir = value();
    else if (a == "--encoders") opt.encoders = split(value(), ',');
    else if (a == "--methods") methods = value();
    else if (a == "--csv") opt.csv = value();
    else if (a == "--trace") opt.trace = value();
    else if (a == "--farneback-levels") opt.farneback_levels = std::max(0, std::atoi(value().c_str()));
    else if (a == "--direction") {
      const std::string d = value();
      if (d != "backward" && d != "forward") return usage(argv[0], 2);
      opt.backward = d == "backward";
    } else if (!a.empty() && a[0] == '-') {
      fmt::print(stderr, "unknown option {}\n", a);
      return usage(argv[0], 2);
    } else {
      opt.videos.push_back(a);
    }
  }
  for (const std::string& m : split(methods, ',')) {
    bool found = false;
    for (const MethodInfo& info : kMethods)
      if (m == info.name) {
        opt.methods.push_back(info.id);
        found = true;
      }
    if (!found) {
      fmt::print(stderr, "unknown method '{}'\n", m);
      return 2;
    }
  }
  if (opt.methods.empty() || (opt.videos.empty() && opt.runs_dir.empty())) return usage(argv[0], 2);

  mvnav::av::set_ffmpeg_log_quiet(true);
  cv::setNumThreads(1);
  std::vector<InputResult> all;
  std::string trace = "video,method,frame,type,status,used,inliers,forward_mm,lateral_mm,yaw_deg,median_motion_px\n";
  try {
    const std::vector<Input> inputs = collect_inputs(opt);
    if (inputs.empty()) {
      fmt::print(stderr, "no inputs found\n");
      return 3;
    }
    for (const Input& in : inputs) {
      fmt::print(stderr, "{} ...\n", in.video);
      all.push_back(run_input(in, opt, opt.trace.empty() ? nullptr : &trace));
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 3;
  }

  const std::size_t nm = opt.methods.size();
  fmt::print("OpenCV {}, cv::setNumThreads(1) (OpenCV reports {} thread(s)); flow direction {}; "
             "PlanarOdometry with default PlanarParams for every method.\n\n",
             CV_VERSION, cv::getNumThreads(), opt.backward ? "backward (current -> previous)" : "forward (-flow)");
  // Per input: signed error % per method, and its flow µs/frame.
  std::string head = "| run | encoder | kind | truth |";
  std::string rule = "|---|---|---|---:|";
  for (const Result& r : all.front().results) {
    head += fmt::format(" {} err % | {} µs |", r.method, r.method);
    rule += "---:|---:|";
  }
  fmt::print("{}\n{}\n", head, rule);
  for (const InputResult& ir : all) {
    const Truth& t = ir.truth;
    const std::string truth = t.kind == Kind::kRotation      ? fmt::format("{:.1f}°", t.yaw_deg)
                              : t.kind == Kind::kTranslation ? fmt::format("{:.1f} cm", t.signed_path_cm)
                                                             : fmt::format("{:.1f} cm, {:.1f}°", t.path_cm, t.yaw_deg);
    std::string line = fmt::format("| {} | {} | {} | {} |", ir.input.run, ir.input.encoder, to_string(t.kind), truth);
    for (const Result& r : ir.results) line += fmt::format(" {:+.2f} | {:.0f} |", r.error_pct, r.flow_us);
    fmt::print("{}\n", line);
  }
  // Summary per method.
  fmt::print("\n| method | mean \\|err\\| % (transl.+rot.) | max \\|err\\| % | arc mean % | arc max % | "
             "flow µs/frame | × ours | planar µs/frame | vectors used |\n"
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  struct Summary {
    double mean_tr = 0, max_tr = 0, mean_arc = 0, max_arc = 0, flow_us = 0, planar_us = 0, used = 0;
  };
  std::vector<Summary> sums(nm);
  for (std::size_t m = 0; m < nm; ++m) {
    Summary& s = sums[m];
    int ntr = 0, narc = 0;
    std::vector<double> flow, planar, used;
    for (const InputResult& ir : all) {
      const double e = std::abs(ir.results[m].error_pct);
      if (ir.truth.kind == Kind::kArc) {
        s.mean_arc += e;
        s.max_arc = std::max(s.max_arc, e);
        ++narc;
      } else {
        s.mean_tr += e;
        s.max_tr = std::max(s.max_tr, e);
        ++ntr;
      }
      flow.insert(flow.end(), ir.flow_us[m].begin(), ir.flow_us[m].end());
      planar.insert(planar.end(), ir.planar_us[m].begin(), ir.planar_us[m].end());
      used.push_back(ir.results[m].used);
    }
    s.mean_tr = ntr > 0 ? s.mean_tr / ntr : std::nan("");
    s.mean_arc = narc > 0 ? s.mean_arc / narc : std::nan("");
    s.flow_us = median(flow);
    s.planar_us = median(planar);
    s.used = median(used);
  }
  for (std::size_t m = 0; m < nm; ++m) {
    const Summary& s = sums[m];
    fmt::print("| {} | {:.2f} | {:.2f} | {:.2f} | {:.2f} | {:.0f} | {:.1f} | {:.0f} | {:.0f} |\n",
               all.front().results[m].method, s.mean_tr, s.max_tr, s.mean_arc, s.max_arc, s.flow_us,
               s.flow_us / sums[0].flow_us, s.planar_us, s.used);
  }
  fmt::print("\nµs/frame: medians over every frame of every input (the first frame of each excluded); "
             "× ours relative to the first method listed.\n");
  // Per encoder (--runs-dir): mean |error| of the translation and rotation runs, and of the arcs.
  std::vector<std::string> encoders;
  for (const InputResult& ir : all)
    if (!ir.input.encoder.empty() &&
        std::find(encoders.begin(), encoders.end(), ir.input.encoder) == encoders.end())
      encoders.push_back(ir.input.encoder);
  if (!encoders.empty()) {
    std::string h = "\n| encoder |", r = "|---|";
    for (const Result& res : all.front().results) {
      h += fmt::format(" {} |", res.method);
      r += "---:|";
    }
    fmt::print("{}\n{}\n", h, r);
    for (const std::string& enc : encoders) {
      std::string line = fmt::format("| {} |", enc);
      for (std::size_t m = 0; m < nm; ++m) {
        double tr = 0, arc = 0;
        int ntr = 0, narc = 0;
        for (const InputResult& ir : all) {
          if (ir.input.encoder != enc) continue;
          const double e = std::abs(ir.results[m].error_pct);
          if (ir.truth.kind == Kind::kArc) {
            arc += e;
            ++narc;
          } else {
            tr += e;
            ++ntr;
          }
        }
        line += fmt::format(" {:.2f} / {:.2f} |", ntr > 0 ? tr / ntr : std::nan(""), narc > 0 ? arc / narc : std::nan(""));
      }
      fmt::print("{}\n", line);
    }
    fmt::print("\nPer encoder: mean |err| % of the translation and rotation runs / of the arcs.\n");
  }

  if (!opt.trace.empty()) {
    try {
      mvnav::io::write_whole_file(opt.trace, trace.data(), trace.size());
    } catch (const std::exception& e) {
      fmt::print(stderr, "error: {}\n", e.what());
      return 4;
    }
  }
  if (!opt.csv.empty()) {
    std::string out =
        "run,encoder,video,kind,truth_path_cm,truth_signed_path_cm,truth_yaw_deg,truth_x_cm,truth_y_cm,method,frames,"
        "distance_cm,angle_deg,x_cm,y_cm,yaw_deg,error_pct,flow_us_median,planar_us_median,vectors_used_median,"
        "ok_steps\n";
    for (const InputResult& ir : all) {
      const Truth& t = ir.truth;
      for (const Result& r : ir.results)
        out += fmt::format("{},{},{},{},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{},{},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},"
                           "{:.4f},{:.1f},{:.1f},{:.0f},{}\n",
                           ir.input.run, ir.input.encoder, ir.input.video, to_string(t.kind), t.path_cm,
                           t.signed_path_cm, t.yaw_deg, t.end_x_cm, t.end_y_cm, r.method, r.frames, r.distance_cm,
                           r.angle_deg, r.x_cm, r.y_cm, r.yaw_deg, r.error_pct, r.flow_us, r.planar_us, r.used,
                           r.ok_steps);
    }
    try {
      mvnav::io::write_whole_file(opt.csv, out.data(), out.size());
    } catch (const std::exception& e) {
      fmt::print(stderr, "error: {}\n", e.what());
      return 4;
    }
  }
  return 0;
}
