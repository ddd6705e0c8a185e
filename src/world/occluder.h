// A moving occluder: a flat box that slides between the camera and the target during an episode,
// covering a chosen share of the desired view.
#pragma once

#include <string>

#include "core/types.h"

namespace pvsim::world {

/// The moving occluder (the spec's `occluder` block). A thin plate parallel to the target, at
/// `height_m` above it (towards the camera), slides in along the target's −x side (the image's left
/// at the desired pose) until its straight edge leaves the desired view's left `share` covered,
/// and optionally slides out again. Visual only: it does not collide and casts no shadow.
struct OccluderOptions {
  double share = 0.0;     // fraction of the desired view it covers once in; 0: no occluder
  double height_m = 0.3;  // m, of its face above the target plane, towards the camera
  double enter_s = 1.0;   // s of episode time when its slide into the view starts
  double slide_s = 1.0;   // s that a slide in (or out) takes
  double leave_s = 0.0;   // s when its slide out starts; 0: it stays
  double gray = 0.3;      // its colour (r = g = b, 0–1), lit as the scene is

  bool active() const { return share > 0.0; }
};

/// Where the occluder is: a box of half sizes `half_size` along its own axes at `w_T_box`.
struct OccluderBox {
  Eigen::Isometry3d w_T_box = Eigen::Isometry3d::Identity();
  Eigen::Vector3d half_size = Eigen::Vector3d::Zero();  // m
};

/// The occluder's path for one target and camera, fixed at construction.
class MovingOccluder {
 public:
  /// Its half thickness (m): the face towards the camera lies at height_m.
  static constexpr double kHalfThickness = 0.001;

  /// For a target at `w_T_o` seen from depth `desired_depth` (Z*) by a camera of `intrinsics`.
  /// @throws InputError(`spec_file`, "occluder.<field>", problem) for a height not below Z* by at
  /// least 5 cm, or a leave_s before the slide in has ended.
  MovingOccluder(const OccluderOptions& options, const Intrinsics& intrinsics,
                 double desired_depth, const Eigen::Isometry3d& w_T_o,
                 const std::string& spec_file);

  const OccluderOptions& options() const { return options_; }

  /// The x (m, target frame) of its leading edge at `time` s; edge_out() while it is away.
  double EdgeX(double time) const;
  /// The leading edge's x once it is in (covering `share` of the desired view) and while away.
  double edge_in() const { return edge_in_; }
  double edge_out() const { return edge_out_; }

  /// Whether it is in the scene at `time` (from enter_s until it is out again), and if so where.
  bool At(double time, OccluderBox* box) const;

 private:
  OccluderOptions options_;
  Eigen::Isometry3d w_T_o_;
  Eigen::Vector3d half_size_;  // m, along the target's x, y, z
  double edge_in_ = 0.0;       // m, target frame
  double edge_out_ = 0.0;      // m, target frame
};

}  // namespace pvsim::world
