#include "world/occluder.h"

#include <algorithm>

#include "core/errors.h"

namespace pvsim::world {

MovingOccluder::MovingOccluder(const OccluderOptions& options, const Intrinsics& intrinsics,
                               double desired_depth, const Eigen::Isometry3d& w_T_o,
                               const std::string& spec_file)
    : options_(options), w_T_o_(w_T_o) {
  if (!options.active()) return;
  if (options.height_m > desired_depth - 0.05) {
    throw InputError(spec_file, "occluder.height_m",
                     "must lie at least 5 cm below target.depth (" +
                         std::to_string(desired_depth) + " m), got " +
                         std::to_string(options.height_m));
  }
  if (options.leave_s > 0.0 && options.leave_s < options.enter_s + options.slide_s) {
    throw InputError(spec_file, "occluder.leave_s",
                     "must be 0 (it stays) or at least occluder.enter_s + occluder.slide_s, got " +
                         std::to_string(options.leave_s));
  }
  // Its face is at depth Z_o in the desired camera, whose axes are the target's
  // (docs/conventions.md#frames): image column u there is x = (u − cx) / fx · Z_o. Pixel centres
  // sit at integer u, so an edge at u = share·W − 0.5 covers share·W columns.
  const double face_depth = desired_depth - options.height_m;
  const double width = intrinsics.width;
  edge_in_ = (options.share * width - 0.5 - intrinsics.cx) / intrinsics.fx * face_depth;
  // Away, its edge is one desired view's width beyond the view's left border.
  edge_out_ = (-0.5 - intrinsics.cx - width) / intrinsics.fx * face_depth;
  // Large enough to reach across any view of the target from near the desired pose: twice the
  // view's width behind its edge, the view's height on either side, at the target's depth.
  half_size_ = Eigen::Vector3d(width / intrinsics.fx * desired_depth,
                               intrinsics.height / intrinsics.fy * desired_depth, kHalfThickness);
}

double MovingOccluder::EdgeX(double time) const {
  const OccluderOptions& o = options_;
  const double in = std::clamp((time - o.enter_s) / o.slide_s, 0.0, 1.0);
  const double out =
      o.leave_s > 0.0 ? std::clamp((time - o.leave_s) / o.slide_s, 0.0, 1.0) : 0.0;
  const double fraction = in - out;  // 0 away, 1 in
  return edge_out_ + fraction * (edge_in_ - edge_out_);
}

bool MovingOccluder::At(double time, OccluderBox* box) const {
  const OccluderOptions& o = options_;
  if (!o.active() || time < o.enter_s) return false;
  if (o.leave_s > 0.0 && time >= o.leave_s + o.slide_s) return false;
  // The box's centre, target frame: half its x size behind the edge; z is into the table, so the
  // face towards the camera at height h is at z = −h and the centre half a thickness behind it.
  const Eigen::Vector3d centre(EdgeX(time) - half_size_.x(), 0.0,
                               -o.height_m + kHalfThickness);
  box->w_T_box = w_T_o_ * Eigen::Translation3d(centre);
  box->half_size = half_size_;
  return true;
}

}  // namespace pvsim::world
