#include "mvnav/av/cliff_session.hpp"

#include <utility>

namespace mvnav::av {

CliffSession::CliffSession(std::unique_ptr<LiveSource> source, const CameraSetup& setup,
                           const CliffWatchParams& params)
    : source_(std::move(source)), watch_(setup, params) {}

CliffSession::~CliffSession() = default;

CliffRunOutcome CliffSession::run(const CliffRunOptions& options) {
  loop_ = std::make_unique<LiveCliffWatch>(*source_, watch_, options.robot, options.commanded_forward,
                                           options.interrupt);
  if (options.csv) *options.csv << cliff_csv_header() << '\n';
  using Kind = LiveCliffEvent::Kind;
  for (LiveCliffEvent e = loop_->next(); e.kind != Kind::kEnd; e = loop_->next()) {
    if (e.kind == Kind::kLost) {
      if (options.csv) *options.csv << lost_row() << '\n';
      return {CliffRunOutcome::End::kLost, {}, e.error};
    }
    const PrecipiceReport& r = *e.report;
    const bool stall = e.kind == Kind::kStall;
    LiveFrame& frame = loop_->frame();
    const CliffDecision d{e, stall, stall ? r.frame_index : frame.field.frame_index(),
                          stall ? r.time_s : frame.field.time_s(),
                          stall ? std::string_view("STALL") : to_string(e.step->motion)};
    write_rows(options, d);
    if (options.on_decision) options.on_decision(d);
    if (options.pictures && !stall) options.pictures->offer(frame.field, frame.luma, *e.step, watch_, r);
    if (options.stop_on_panic && (stall || r.panic)) {
      source_->stop();
      return {CliffRunOutcome::End::kPanic, r, {}};
    }
  }
  if (options.interrupt == nullptr || !options.interrupt->load()) return {};
  if (options.robot) options.robot->stop();  // first, before anything else is finished
  source_->stop();
  return {CliffRunOutcome::End::kInterrupted, {}, {}};
}

void CliffSession::write_rows(const CliffRunOptions& options, const CliffDecision& d) {
  if (options.robot_log && options.robot && !d.stall)
    *options.robot_log << options.robot->log_row(d.frame, d.time_s, watch_.odometry()) << '\n';
  if (options.csv)
    *options.csv << format_cliff_row(d.frame, d.time_s, d.motion, *d.event.report, d.event.latency_ms) << '\n';
}

std::string CliffSession::lost_row() {
  const bool any = watch_.counts().frames > 0;
  const LiveFrame& f = frame();
  return format_cliff_lost_row(any ? f.field.frame_index() + 1 : 0, any ? f.field.time_s() : 0.0,
                               watch_.last_report(), any ? f.latency_ms() : 0.0);
}

LiveFrame& CliffSession::frame() noexcept { return loop_ ? loop_->frame() : idle_frame_; }

LiveCliffStats CliffSession::stats() const { return loop_ ? loop_->stats() : LiveCliffStats{}; }

}  // namespace mvnav::av
