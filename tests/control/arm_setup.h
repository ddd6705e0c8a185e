// Test helpers of the control stage: the repository's UR10e scene and configurations to test it at.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <sstream>
#include <string>

#include "world/camera_poses.h"
#include "world/inverse_kinematics.h"
#include "world/world.h"

namespace pvsim::control::testing {

/// A number with six significant digits, for RecordProperty.
inline std::string Format(double value) {
  std::ostringstream text;
  text.precision(6);
  text << value;
  return text.str();
}

/// The repository's scene with the thesis camera and the scene's own (flat) target texture.
inline world::WorldOptions ArmWorldOptions() {
  world::WorldOptions options;
  options.scene_path = std::string(PVSIM_SOURCE_DIR) + "/scenes/ur10e_target.xml";
  options.camera.fovy_deg = 15.71;
  return options;
}

/// The joint angles that put the camera at the desired pose, 0.8 m above the target centre.
inline world::JointVector WorkingConfiguration(const world::World& world,
                                               world::WorldState& state) {
  const Eigen::Isometry3d desired = world::DesiredCameraPose(state.TargetPose(world), 0.8);
  const world::IkResult ik = world::SolveCameraPose(world, state, desired, world.home());
  EXPECT_TRUE(ik.converged) << ik.problem;
  return ik.q;
}

/// Uniform joint angles in [−π, π] within the joint limits (the UR10e's are all wider).
inline world::JointVector RandomConfiguration(const world::World& world, std::mt19937& rng) {
  world::JointVector q(world.arm_dof());
  for (int i = 0; i < world.arm_dof(); ++i) {
    std::uniform_real_distribution<double> angle(std::max(-M_PI, world.lower_limits()[i]),
                                                 std::min(M_PI, world.upper_limits()[i]));
    q[i] = angle(rng);
  }
  return q;
}

/// `center` perturbed by up to ±`spread` rad per joint.
inline world::JointVector NearbyConfiguration(const world::JointVector& center, double spread,
                                              std::mt19937& rng) {
  std::uniform_real_distribution<double> offset(-spread, spread);
  world::JointVector q = center;
  for (int i = 0; i < q.size(); ++i) q[i] += offset(rng);
  return q;
}

}  // namespace pvsim::control::testing
