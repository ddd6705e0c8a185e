// An analytic planar scene for vision tests: a smooth texture on the plane Z = Z* of the desired
// camera.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>

#include "core/types.h"
#include "vision/feature.h"

namespace pvsim::vision::testing {

/// Gray level of the texture at point (X, Y) of the plane (m), smooth at the scale of a few pixels.
inline double PlanarTextureGray(double X, double Y) {
  return 128.0 + 45.0 * std::sin(95.0 * X + 40.0 * Y) +
         30.0 * std::cos(-50.0 * X + 120.0 * Y + 0.3) +
         20.0 * std::sin(160.0 * X) * std::cos(70.0 * Y - 0.5);
}

/// Renders the texture plane (normal along the desired optical axis, at depth Z*) seen by a camera
/// at pose c*Tc relative to the desired camera: gray and metric depth per pixel, pinhole model of
/// docs/conventions.md.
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

/// The worst agreement of L·v with central differences of s over nine motions: the six axes, then
/// three random twists, each of 0.5 mm and 0.05° per unit, L taken at the desired view.
struct FiniteDifferenceAgreement {
  double cosine = 1.0;    // least cosine between measured and predicted
  double relative = 0.0;  // largest ‖measured − predicted‖ / ‖predicted‖
};

inline FiniteDifferenceAgreement CompareWithFiniteDifferences(Feature& feature,
                                                              const Intrinsics& k) {
  GrayImage gray, gray_plus, gray_minus;
  DepthImage depth, depth_plus, depth_minus;
  RenderPlanarTexture(k, 0.8, Eigen::Isometry3d::Identity(), &gray, &depth);
  const int n = feature.dimension();
  InteractionMatrix L(n, 6);
  feature.ComputeInteraction(Frame{&gray, &depth, k}, L);
  Eigen::VectorXd s_plus(n), s_minus(n);
  std::mt19937 generator(17);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  FiniteDifferenceAgreement worst;
  for (int trial = 0; trial < 9; ++trial) {
    Vector6d v = Vector6d::Zero();
    if (trial < 6) {
      v(trial) = 1.0;
    } else {
      for (int i = 0; i < 6; ++i) v(i) = unit(generator);
    }
    v.head<3>() *= 0.5e-3;               // 0.5 mm
    v.tail<3>() *= 0.05 * M_PI / 180.0;  // 0.05°
    RenderPlanarTexture(k, 0.8, ExpMap(v, 1.0), &gray_plus, &depth_plus);
    RenderPlanarTexture(k, 0.8, ExpMap(v, -1.0), &gray_minus, &depth_minus);
    feature.ComputeFeatures(gray_plus, s_plus);
    feature.ComputeFeatures(gray_minus, s_minus);
    const Eigen::VectorXd measured = 0.5 * (s_plus - s_minus);
    const Eigen::VectorXd predicted = L * v;
    worst.cosine =
        std::min(worst.cosine, measured.dot(predicted) / (measured.norm() * predicted.norm()));
    worst.relative = std::max(worst.relative, (measured - predicted).norm() / predicted.norm());
  }
  return worst;
}

}  // namespace pvsim::vision::testing
