// Tests of scene loading: names resolved, the thesis intrinsics, and input errors that name the
// field.
#include "world/world.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/errors.h"
#include "support/scene.h"

namespace pvsim::world {
namespace {

using ::testing::HasSubstr;

std::string LoadError(const WorldOptions& options) {
  try {
    World world(options);
  } catch (const InputError& error) {
    return error.what();
  }
  return "no error";
}

TEST(WorldTest, LoadsSceneWithSixJointArmAndThesisCamera) {
  const World world(testing::ThesisWorldOptions());
  EXPECT_NEAR(world.intrinsics().fy, 870.0, 1e-9);
  EXPECT_DOUBLE_EQ(world.intrinsics().cx, 159.5);
  EXPECT_EQ(world.model()->nu, kArmDof);
  for (int i = 0; i < kArmDof; ++i) {
    EXPECT_GE(world.actuator_ids()[i], 0);
    EXPECT_LT(world.lower_limits()[i], world.upper_limits()[i]);
    EXPECT_GT(world.velocity_limits()[i], 0.5);
  }
  EXPECT_DOUBLE_EQ(world.target_half_size().x(), 0.3);
  EXPECT_DOUBLE_EQ(world.target_half_size().y(), 0.215);
  EXPECT_EQ(world.model()->vis.headlight.active, 0);
  EXPECT_EQ(world.model()->vis.quality.offsamples, 0);
  for (const std::string light : {"key", "fill", "spot"})
    EXPECT_GE(world.FindLight(light, "light"), 0);
}

TEST(WorldTest, UnknownCameraNamesFieldAndChoices) {
  WorldOptions options = testing::ThesisWorldOptions();
  options.camera_name = "nope";
  options.spec_file = "run.yaml";
  EXPECT_THAT(LoadError(options), HasSubstr("run.yaml: camera.name: no camera 'nope'"));
  EXPECT_THAT(LoadError(options), HasSubstr("wrist_camera"));
}

TEST(WorldTest, ImageLargerThanOffscreenBufferIsAnError) {
  WorldOptions options = testing::ThesisWorldOptions();
  options.width = 640;
  options.spec_file = "run.yaml";
  EXPECT_THAT(LoadError(options),
              HasSubstr("run.yaml: camera.width: 640×240 exceeds the off-screen buffer 320×240"));
  options.min_offscreen_width = 640;
  options.min_offscreen_height = 480;
  EXPECT_EQ(LoadError(options), "no error");
}

TEST(WorldTest, MissingTextureAndSceneAreNamed) {
  WorldOptions options = testing::ThesisWorldOptions();
  options.texture_path = "/nonexistent/texture.png";
  options.spec_file = "run.yaml";
  EXPECT_THAT(LoadError(options),
              HasSubstr("run.yaml: target.texture: file not found: /nonexistent/texture.png"));
  options = testing::ThesisWorldOptions();
  options.scene_path = "/nonexistent/scene.xml";
  EXPECT_THAT(LoadError(options), HasSubstr("/nonexistent/scene.xml: scene file not found"));
}

TEST(WorldTest, UnknownLightListsTheLights) {
  const World world(testing::ThesisWorldOptions());
  try {
    world.FindLight("sun", "lighting.changes[0].light");
    FAIL();
  } catch (const InputError& error) {
    EXPECT_THAT(error.what(),
                HasSubstr("lighting.changes[0].light: no light 'sun' (lights: key, fill, spot"));
  }
}

TEST(WorldTest, CameraPoseFollowsComputerVisionConvention) {
  const World world(testing::ThesisWorldOptions());
  WorldState state(world);
  const Eigen::Isometry3d pose = state.CameraPose(world);
  const mjData* d = state.data();
  const int cam = world.camera_id();
  // MuJoCo's camera looks along its −z with y up: CV z = −mj z, CV y = −mj y, CV x = mj x.
  const Eigen::Vector3d mj_x(d->cam_xmat[9 * cam + 0], d->cam_xmat[9 * cam + 3],
                             d->cam_xmat[9 * cam + 6]);
  const Eigen::Vector3d mj_y(d->cam_xmat[9 * cam + 1], d->cam_xmat[9 * cam + 4],
                             d->cam_xmat[9 * cam + 7]);
  const Eigen::Vector3d mj_z(d->cam_xmat[9 * cam + 2], d->cam_xmat[9 * cam + 5],
                             d->cam_xmat[9 * cam + 8]);
  EXPECT_LT((pose.linear().col(0) - mj_x).norm(), 1e-15);
  EXPECT_LT((pose.linear().col(1) + mj_y).norm(), 1e-15);
  EXPECT_LT((pose.linear().col(2) + mj_z).norm(), 1e-15);
  EXPECT_NEAR(pose.linear().determinant(), 1.0, 1e-12);
}

}  // namespace
}  // namespace pvsim::world
