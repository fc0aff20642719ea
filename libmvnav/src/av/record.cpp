#include "mvnav/av/record.hpp"

#include <optional>

namespace mvnav::av {

RecordResult record(LiveSource& live, const RecordOptions& o, const std::function<void(const LiveFrame&)>& on_frame) {
  RecordResult result;
  std::optional<double> first_time_s;
  LiveFrame frame;
  try {
    while ((o.interrupt == nullptr || !o.interrupt->load()) && live.next(frame)) {
      if (!first_time_s) first_time_s = frame.field.time_s();
      on_frame(frame);
      if (o.seconds > 0 && frame.field.time_s() - *first_time_s >= o.seconds) break;
    }
  } catch (const StreamLost& e) {
    result.lost = e.what();  // keep what was recorded up to the loss
  }
  live.finish();
  return result;
}

}  // namespace mvnav::av
