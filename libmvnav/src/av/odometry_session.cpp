#include "mvnav/av/odometry_session.hpp"

#include "mvnav/error.hpp"
#include "mvnav/search_limit.hpp"

#include <fmt/format.h>

#include <utility>

namespace mvnav::av {

namespace {

/// The search range of the vectors analysed: the stream's (given, else by codec) for its own
/// vectors; the re-encoder's when it is fixed; unknown (no at-limit check) when auto may raise it.
OdometryRunParams resolved(const OdometrySessionParams& params, const StreamInfo& stream) {
  OdometryRunParams p = params.run;
  if (!params.reencode)
    p.search_range_px = p.search_range_px > 0 ? p.search_range_px : known_search_range_px(stream.codec_name);
  else
    p.search_range_px = params.reencode->automatic ? 0.0 : params.reencode->me_range_px;
  p.pipeline.planar.search_range_px = p.search_range_px;
  return p;
}

IntervalEncoderOptions encoder_options(const IntervalEncoderOptions& given, const StreamInfo& stream,
                                       const OdometryRun& run) {
  IntervalEncoderOptions o = given;
  o.eval_top_fraction = run.eval_top_fraction();
  o.width_px = stream.width_px & ~1;
  o.height_px = stream.height_px & ~1;
  o.frame_rate_hz = stream.frame_rate_hz;
  return o;
}

}  // namespace

OdometrySession::OdometrySession(CameraForSize camera, const OdometrySessionParams& params, const StreamInfo& stream)
    : source_(stream.source), run_(std::move(camera), resolved(params, stream), stream.source) {
  if (params.reencode) interval_.emplace(run_, encoder_options(*params.reencode, stream, run_));
}

void OdometrySession::push(const MotionField& raw, const GrayImage* picture, const StepSink& sink) {
  if (!interval_) {
    sink(run_.push(raw, picture), picture != nullptr ? *picture : no_picture_);
    return;
  }
  if (picture == nullptr) throw ConfigError(fmt::format("'{}': re-encoding needs the stream's pictures", source_));
  interval_->push(raw.time_s(), *picture, sink);
}

void OdometrySession::finish(const StepSink& sink) {
  if (interval_) interval_->finish(sink);
  if (!run_.started()) throw FormatError(fmt::format("'{}' holds no frames", source_));
}

std::string OdometrySession::reencode_summary(std::int64_t camera_frames) const {
  return interval_ ? interval_->summary(camera_frames) : std::string();
}

}  // namespace mvnav::av
