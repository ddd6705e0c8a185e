// An analytic planar scene for vision tests: a smooth texture on the plane Z = Z* of the desired
// camera.
#pragma once

#include <cmath>

#include "core/types.h"

namespace pvsim::vision::testing {

/// Gray level of the texture at point (X, Y) of the plane (m), smooth at the scale of a few pixels.
inline double PlanarTextureGray(double X, double Y) {
  return 128.0 + 45.0 * std::sin(95.0 * X + 40.0 * Y) +
         30.0 * std::cos(-50.0 * X + 120.0 * Y + 0.3) +
         20.0 * std::sin(160.0 * X) * std::cos(70.0 * Y - 0.5);
}

/// Renders the texture plane (normal along the desired optical axis, at depth Z*) seen by a camera
/// at pose c*Tc relative to the desired camera: gray and metric depth per pixel, pinhole model of
/// SPEC §2.
inline void RenderPlanarTexture(const Intrinsics& k, double desired_depth,
                                const Eigen::Isometry3d& cstar_T_c, GrayImage* gray,
                                DepthImage* depth) {
  gray->resize(k.height, k.width);
  depth->resize(k.height, k.width);
  const Eigen::Matrix3d R = cstar_T_c.linear();
  const Eigen::Vector3d t = cstar_T_c.translation();
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector3d ray = R * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      const double lambda = (desired_depth - t.z()) / ray.z();  // z-depth in the current camera
      const Eigen::Vector3d point = t + lambda * ray;
      (*gray)(v, u) = PlanarTextureGray(point.x(), point.y());
      (*depth)(v, u) = lambda;
    }
  }
}

}  // namespace pvsim::vision::testing
