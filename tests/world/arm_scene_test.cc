// Swapping a scene's arm in its text: the one include replaced, comments skipped, the keyframe
// section removed with its home key kept apart, and scenes that cannot take another arm refused.
#include "world/arm_scene.h"

#include <gtest/gtest.h>

#include "core/errors.h"

namespace pvsim::world {
namespace {

std::string ComposeError(const std::string& scene) {
  try {
    ComposeArmScene(scene, "arm.xml", "scene.xml", "run.yaml");
  } catch (const InputError& error) {
    return error.what();
  }
  return "no error";
}

TEST(ArmSceneTest, ReplacesTheIncludeAndTakesOutTheKeyframe) {
  const std::string scene =
      "<mujoco>\n"
      "  <!-- <include file=\"commented.xml\"/> and <keyframe> in a comment -->\n"
      "  <include file=\"../models/ur10e/ur10e.xml\"/>\n"
      "  <worldbody><geom type=\"plane\" size=\"1 1 1\"/></worldbody>\n"
      "  <keyframe>\n"
      "    <key name=\"other\" qpos=\"9 9\"/>\n"
      "    <key name=\"home\" qpos=\"0.5 -1 2e-1\"/>\n"
      "  </keyframe>\n"
      "</mujoco>\n";
  const ArmScene composed = ComposeArmScene(scene, "panda.xml", "scene.xml", "run.yaml");
  EXPECT_EQ(composed.text,
            "<mujoco>\n"
            "  <!-- <include file=\"commented.xml\"/> and <keyframe> in a comment -->\n"
            "  <include file=\"panda.xml\"/>\n"
            "  <worldbody><geom type=\"plane\" size=\"1 1 1\"/></worldbody>\n"
            "  \n"
            "</mujoco>\n");
  EXPECT_EQ(composed.home_qpos, (std::vector<double>{0.5, -1.0, 0.2}));
}

TEST(ArmSceneTest, SceneWithoutKeyframeHasNoHome) {
  const ArmScene composed = ComposeArmScene("<mujoco><include file='a.xml' /></mujoco>", "b.xml",
                                            "scene.xml", "run.yaml");
  EXPECT_EQ(composed.text, "<mujoco><include file=\"b.xml\"/></mujoco>");
  EXPECT_TRUE(composed.home_qpos.empty());
}

TEST(ArmSceneTest, SceneMustIncludeExactlyOneArm) {
  EXPECT_EQ(ComposeError("<mujoco><worldbody/></mujoco>"),
            "run.yaml: arm: the scene scene.xml must include its arm with exactly one <include "
            "file=\"...\"/>, which `arm` replaces; it has 0");
  EXPECT_EQ(ComposeError("<mujoco><include file=\"a.xml\"/><include file=\"b.xml\"/></mujoco>"),
            "run.yaml: arm: the scene scene.xml must include its arm with exactly one <include "
            "file=\"...\"/>, which `arm` replaces; it has 2");
  // <includes> is another element.
  EXPECT_EQ(ComposeError("<mujoco><includes/></mujoco>").find("it has 0") != std::string::npos,
            true);
}

}  // namespace
}  // namespace pvsim::world
