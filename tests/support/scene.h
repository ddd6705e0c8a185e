// Test helpers: the repository's scene with the thesis camera, and the three start cases of
// docs/cases.md.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "world/camera_poses.h"
#include "world/world.h"

namespace pvsim::testing {

inline std::string SourcePath(const std::string& relative) {
  return std::string(PVSIM_SOURCE_DIR) + "/" + relative;
}

/// The thesis camera (320×240, fy = 870 px) on the repository's scene, with the procedural texture.
inline world::WorldOptions ThesisWorldOptions() {
  world::WorldOptions options;
  options.scene_path = SourcePath("scenes/ur10e_target.xml");
  options.camera.width = 320;
  options.camera.height = 240;
  options.camera.fovy_deg = 2.0 * std::atan(120.0 / 870.0) * 180.0 / M_PI;
  options.target.texture = SourcePath("textures/procedural.png");
  return options;
}

inline constexpr double kThesisDepth = 0.8;  // Z*, m

struct NamedCase {
  std::string name;
  world::StartOffset offset;
};

/// The small, thesis-1 and thesis-2 cases of docs/cases.md (frame: object, rotation: rxyz).
inline std::vector<NamedCase> ThesisCases() {
  auto make = [](const std::string& name, Eigen::Vector3d t, Eigen::Vector3d r_deg) {
    NamedCase named;
    named.name = name;
    named.offset.translation = t;
    named.offset.rotation_deg = r_deg;
    return named;
  };
  return {make("small", {0.01, 0.01, 0.02}, {5, 5, 5}),
          make("thesis-1", {0.03, 0.03, 0.10}, {-30, -25, 20}),
          make("thesis-2", {0.05, -0.05, 0.30}, {-40, 35, 30})};
}

}  // namespace pvsim::testing
