#include "mvnav/calibration_drive.hpp"

#include "mvnav/error.hpp"
#include "mvnav/mount_calibration.hpp"
#include "mvnav/pose2.hpp"
#include "mvnav/texture_centroid.hpp"

#include <fmt/format.h>

#include <utility>

namespace mvnav {

CalibrationDrive::CalibrationDrive(std::function<CameraSetup(int, int)> camera, const RefineParams& refine,
                                   std::string source, std::optional<CameraSetup> seed)
    : camera_(std::move(camera)), refine_(refine), source_(std::move(source)), seed_(std::move(seed)),
      normaliser_(refine) {}

void CalibrationDrive::push(const MotionField& raw, const GrayImage* picture) {
  if (!setup_) {
    setup_ = camera_(raw.width_px(), raw.height_px());
    if (seed_ && seed_->width_px == setup_->width_px && seed_->height_px == setup_->height_px) setup_ = *seed_;
    normaliser_.set_camera(*setup_);
    PlanarParams pp;
    pp.exact_positions = !setup_->is_ideal();
    odometry_.emplace(*setup_, pp);
  } else if (raw.width_px() != setup_->width_px || raw.height_px() != setup_->height_px) {
    throw FormatError(fmt::format("'{}': frame {} is {}x{}, earlier frames were {}x{}", source_, raw.frame_index(),
                                  raw.width_px(), raw.height_px(), setup_->width_px, setup_->height_px));
  }
  const bool pic = picture != nullptr && refine_.iterations > 0 && picture->width_px == raw.width_px() &&
                   picture->height_px == raw.height_px();
  const int top_px = static_cast<int>(MountCalibrationParams{}.eval_top_fraction * raw.height_px());
  std::optional<Pose2> last;
  if (const auto& ls = odometry_->last_step(); ls.status == PlanarStatus::kOk)
    last = Pose2{ls.forward_m, ls.lateral_m, ls.yaw_rad};
  (void)normaliser_.process(raw, pic ? picture : nullptr, field_, top_px, last ? &*last : nullptr);
  if (pic) compute_texture_centroids(picture->view(), field_, top_px);
  (void)odometry_->update(field_);
  fields_.push_back(field_);
}

const std::vector<MotionField>& CalibrationDrive::fields() const {
  if (fields_.empty()) throw FormatError(fmt::format("'{}' holds no frames", source_));
  return fields_;
}

}  // namespace mvnav
