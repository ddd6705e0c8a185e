// Test helper: I* and a start image of the repository's scene, rendered through the arm and OSMesa
// with the default camera as camera mode renders them (the arm left out of the view), and the true
// pose between them.
#pragma once

#include <stdexcept>
#include <string>

#include "core/types.h"
#include "render/renderer.h"
#include "support/scene.h"
#include "world/camera_poses.h"
#include "world/inverse_kinematics.h"
#include "world/world.h"

namespace pvsim::testing {

struct RenderedPair {
  GrayImage desired;
  GrayImage current;
  Eigen::Isometry3d current_T_desired;  // the truth, c T c*
};

/// A start offset in the sweeps' convention (frame: object, θu): t in mm, θu in degrees.
inline world::StartOffset ThetaUOffset(const Eigen::Vector3d& t_mm, const Eigen::Vector3d& theta_u_deg) {
  world::StartOffset offset;
  offset.translation = t_mm / 1000.0;
  offset.rotation_deg = theta_u_deg;
  offset.frame = world::OffsetFrame::kObject;
  offset.rotation = world::RotationConvention::kThetaU;
  return offset;
}

/// I* and the start image of `offset` on textures/<texture>.png, through the camera of `options`.
inline RenderedPair RenderPair(const std::string& texture, const world::StartOffset& offset,
                               world::WorldOptions options = ThesisWorldOptions()) {
  options.target.texture = SourcePath("textures/" + texture + ".png");
  const world::World world(options);
  world::WorldState state(world);
  render::Renderer renderer(world.model());
  render::RenderedImages images(world.intrinsics().width, world.intrinsics().height);
  const Eigen::Isometry3d w_T_o = state.TargetPose(world);
  const Eigen::Isometry3d w_T_desired = world::DesiredCameraPose(w_T_o, kThesisDepth);
  const Eigen::Isometry3d w_T_start = world::StartCameraPose(w_T_o, kThesisDepth, offset);
  RenderedPair pair;
  auto render_at = [&](const Eigen::Isometry3d& w_T_c, GrayImage& gray) {
    const world::IkResult ik = world::SolveCameraPose(world, state, w_T_c, world.home());
    if (!ik.converged) throw std::runtime_error("RenderPair: " + ik.problem);
    render::RenderRequest request;
    request.psf_sigma_px = render::kDefaultCameraPsfSigmaPx;
    request.hidden_geoms = world.arm_geom_ids();
    renderer.Render(world.model(), state.data(), world.camera_id(), request, images);
    gray = images.gray;
  };
  render_at(w_T_desired, pair.desired);
  render_at(w_T_start, pair.current);
  pair.current_T_desired = w_T_start.inverse() * w_T_desired;
  return pair;
}

}  // namespace pvsim::testing
