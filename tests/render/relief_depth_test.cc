// The relief scene's rendered depth against its geometry: at the desired and two start poses,
// every pixel's depth against the distance at which MuJoCo's ray caster (mj_ray, an analytic
// intersection with each geom) meets the scene along that pixel's ray.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "render/renderer.h"
#include "support/scene.h"
#include "world/camera_poses.h"
#include "world/inverse_kinematics.h"

namespace pvsim::render {
namespace {

class ReliefDepthTest : public ::testing::Test {
 protected:
  static world::WorldOptions ReliefOptions() {
    world::WorldOptions options = testing::ThesisWorldOptions();
    options.scene_path = testing::SourcePath("scenes/ur10e_relief.xml");
    return options;
  }

  ReliefDepthTest()
      : world_(ReliefOptions()),
        state_(world_),
        renderer_(world_.model()),
        images_(world_.intrinsics().width, world_.intrinsics().height) {
    request_.gray = false;
    request_.depth = true;
    request_.hidden_geoms = world_.arm_geom_ids();  // a free-flying camera's view
  }

  // The depth along the optical axis at which the ray through pixel (u, v) meets the scene: with
  // the ray's direction R·(x, y, 1), mj_ray's distance is that depth itself.
  double RayDepth(const Eigen::Isometry3d& w_T_cam, int u, int v) const {
    const Intrinsics& k = world_.intrinsics();
    const Eigen::Vector3d direction =
        w_T_cam.rotation() * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
    const mjtNum start[3] = {w_T_cam.translation().x(), w_T_cam.translation().y(),
                             w_T_cam.translation().z()};
    const mjtNum along[3] = {direction.x(), direction.y(), direction.z()};
    int geom = -1;
    return mj_ray(world_.model(), state_.data(), start, along, nullptr, 1,
                  world_.camera_body_id(), &geom);
  }

  world::World world_;
  world::WorldState state_;
  Renderer renderer_;
  RenderRequest request_;
  RenderedImages images_;
};

TEST_F(ReliefDepthTest, RenderedDepthIsWhereRaysMeetTheRelief) {
  const Eigen::Isometry3d w_T_o = state_.TargetPose(world_);
  std::vector<Eigen::Isometry3d> poses = {world::DesiredCameraPose(w_T_o, testing::kThesisDepth)};
  for (const testing::NamedCase& named : testing::ThesisCases()) {
    if (named.name != "thesis-2") {
      poses.push_back(world::StartCameraPose(w_T_o, testing::kThesisDepth, named.offset));
    }
  }
  for (std::size_t p = 0; p < poses.size(); ++p) {
    const world::IkResult ik = world::SolveCameraPose(world_, state_, poses[p], world_.home());
    ASSERT_TRUE(ik.converged) << ik.problem;
    renderer_.Render(world_.model(), state_.data(), world_.camera_id(), request_, images_);
    const Eigen::Isometry3d w_T_cam = state_.CameraPose(world_);
    std::vector<double> differences;
    int off = 0;
    for (int v = 0; v < images_.height; ++v) {
      for (int u = 0; u < images_.width; ++u) {
        const double ray = RayDepth(w_T_cam, u, v);
        ASSERT_GT(ray, 0.0) << u << ", " << v;
        const double difference = std::abs(images_.depth(v, u) - ray);
        differences.push_back(difference);
        off += difference > 0.002;  // 2 mm: a pixel whose centre lies across an edge
      }
    }
    std::nth_element(differences.begin(), differences.begin() + differences.size() / 2,
                     differences.end());
    EXPECT_LT(differences[differences.size() / 2], 1e-4) << "pose " << p;
    // Only along the relief's silhouettes, where rasterisation and the ray may take either side.
    EXPECT_LT(off, 0.01 * images_.width * images_.height) << "pose " << p;
  }
}

// At the desired pose, the centre of each object's top lies at Z* less its height, in the render
// and for the ray caster alike: the relief spans 1.5–9 cm of depth.
TEST_F(ReliefDepthTest, TopsLieAtTheirHeightsAboveTheTarget) {
  const Eigen::Isometry3d w_T_o = state_.TargetPose(world_);
  const world::IkResult ik = world::SolveCameraPose(
      world_, state_, world::DesiredCameraPose(w_T_o, testing::kThesisDepth), world_.home());
  ASSERT_TRUE(ik.converged) << ik.problem;
  renderer_.Render(world_.model(), state_.data(), world_.camera_id(), request_, images_);
  const Intrinsics& k = world_.intrinsics();
  struct Top {
    double x, y, height;  // target frame, m
  };
  // As scenes/ur10e_relief.xml places them; the desired camera's axes are the target's.
  for (const Top& top : {Top{-0.07, -0.05, 0.06}, Top{0.06, 0.045, 0.03}, Top{0.07, -0.055, 0.09},
                         Top{-0.05, 0.06, 0.015}}) {
    const double depth = testing::kThesisDepth - top.height;
    const int u = static_cast<int>(std::lround(k.fx * top.x / depth + k.cx));
    const int v = static_cast<int>(std::lround(k.fy * top.y / depth + k.cy));
    EXPECT_NEAR(images_.depth(v, u), depth, 1e-4) << top.height;
    EXPECT_NEAR(RayDepth(state_.CameraPose(world_), u, v), depth, 1e-9) << top.height;
  }
}

}  // namespace
}  // namespace pvsim::render
