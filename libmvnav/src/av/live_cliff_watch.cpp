#include "mvnav/av/live_cliff_watch.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mvnav::av {
namespace {

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

LiveCliffWatch::LiveCliffWatch(LiveSource& source, CliffWatch& watch, WatchedRobot* robot, bool commanded_forward,
                               const std::atomic<bool>* interrupt)
    : source_(source),
      watch_(watch),
      robot_(robot),
      commanded_forward_(commanded_forward),
      interrupt_(interrupt),
      lossless_(source.lossless()),
      frame_period_s_(1.0 / source.frame_rate_hz()),
      period_(std::chrono::duration_cast<LiveClock::duration>(std::chrono::duration<double>(frame_period_s_))) {}

PrecipiceContext LiveCliffWatch::context() const {
  PrecipiceContext ctx;
  ctx.commanded_forward = commanded_forward_ || (robot_ && robot_->commanded_forward());
  ctx.frame_period_s = frame_period_s_;
  return ctx;
}

bool LiveCliffWatch::stop_for(const PrecipiceReport& r) {
  return robot_ && r.panic && robot_->panic_stop(watch_.near_view_m());  // within the frame that raised PANIC
}

LiveCliffEvent LiveCliffWatch::next() {
  while (interrupt_ == nullptr || !interrupt_->load()) {
    LiveSource::Next got{};
    try {
      // Wake up when the next frame's absence becomes danger.
      got = source_.next_until(frame_, wake_);
    } catch (const mvnav::Error&) {
      // Lost mid-run: the robot stops before anything else happens.
      if (robot_) robot_->panic_stop(watch_.near_view_m());
      LiveCliffEvent lost;
      lost.kind = LiveCliffEvent::Kind::kLost;
      lost.error = std::current_exception();
      return lost;
    }
    if (got == LiveSource::Next::kEnd) break;
    if (got == LiveSource::Next::kFrame) return on_frame();
    LiveCliffEvent stall;
    if (on_timeout(stall)) return stall;
  }
  return {};
}

bool LiveCliffWatch::on_timeout(LiveCliffEvent& event) {
  // No frame for too long: judged now, on the frames' clock, not when the next one comes.
  const auto now = LiveClock::now();
  wake_ = now + period_;
  if (robot_) robot_->service();
  const double now_s = frame_.field.time_s() + std::chrono::duration<double>(now - frame_.captured).count();
  const auto r = watch_.overdue(now_s, context());
  if (!r) return false;
  stall_ = *r;
  event.kind = LiveCliffEvent::Kind::kStall;
  event.emergency_stop = stop_for(stall_);
  event.report = &stall_;
  event.latency_ms = frame_.latency_ms(now);
  return true;
}

LiveCliffEvent LiveCliffWatch::on_frame() {
  LiveCliffEvent event;
  event.kind = LiveCliffEvent::Kind::kFrame;
  event.step = &watch_.estimate(frame_.field);
  if (robot_) robot_->service();  // keep-alive, wheel odometry; throws if the link is lost
  PrecipiceContext ctx = context();
  // A file read frame by frame has no capture clock: its frames' ages say nothing.
  ctx.frame_age_s = lossless_ ? std::numeric_limits<double>::quiet_NaN() : frame_.latency_ms() / 1000.0;
  const PrecipiceReport& r = watch_.decide(ctx);
  event.report = &r;
  event.emergency_stop = stop_for(r);
  if (robot_ && watch_.counts().frames == 1 && r.state != CliffState::kPanic) robot_->start_driving();
  event.latency_ms = frame_.latency_ms();  // capture -> decision
  latencies_.push_back(event.latency_ms);
  const double due_s = watch_.overdue_at_s(context());
  wake_ = !lossless_ && std::isfinite(due_s)
              ? frame_.captured + std::chrono::duration_cast<LiveClock::duration>(
                                      std::chrono::duration<double>(due_s - frame_.field.time_s() + 1e-3))
              : LiveClock::time_point::max();
  return event;
}

LiveCliffStats LiveCliffWatch::stats() const {
  LiveCliffStats st;
  st.latency_median_ms = percentile(latencies_, 0.5);
  st.latency_p95_ms = percentile(latencies_, 0.95);
  st.latency_max_ms = percentile(latencies_, 1.0);
  st.frames_dropped = source_.stats().frames_dropped;
  return st;
}

}  // namespace mvnav::av
