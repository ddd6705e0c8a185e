// Intrinsics from a field of view and the rotation parameterisations used by poses and twists.
#include "core/types.h"

#include <cmath>

namespace pvsim {

Intrinsics Intrinsics::FromFovy(int width, int height, double fovy_rad) {
  Intrinsics k;
  k.width = width;
  k.height = height;
  k.fy = 0.5 * height / std::tan(0.5 * fovy_rad);
  k.fx = k.fy;
  k.cx = 0.5 * (width - 1);
  k.cy = 0.5 * (height - 1);
  return k;
}

Eigen::Matrix3d Intrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  return k;
}

Eigen::Matrix3d RotationFromThetaU(const Eigen::Vector3d& theta_u) {
  const double theta = theta_u.norm();
  if (theta < 1e-300) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(theta, theta_u / theta).toRotationMatrix();
}

Eigen::Vector3d ThetaUFromRotation(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd angle_axis(R);
  return angle_axis.angle() * angle_axis.axis();
}

Eigen::Matrix3d RotationFromRxyz(const Eigen::Vector3d& r) {
  return (Eigen::AngleAxisd(r.x(), Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(r.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(r.z(), Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

Eigen::Isometry3d ExpMap(const Vector6d& twist, double dt) {
  const Eigen::Vector3d v = twist.head<3>() * dt;
  const Eigen::Vector3d w = twist.tail<3>() * dt;
  const double theta = w.norm();
  Eigen::Matrix3d w_hat;
  w_hat << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  // Left Jacobian of SO(3): the translation of a screw motion, with series forms near θ = 0.
  double a, b;
  if (theta < 1e-6) {
    a = 0.5 - theta * theta / 24.0;
    b = 1.0 / 6.0 - theta * theta / 120.0;
  } else {
    a = (1.0 - std::cos(theta)) / (theta * theta);
    b = (theta - std::sin(theta)) / (theta * theta * theta);
  }
  const Eigen::Matrix3d V = Eigen::Matrix3d::Identity() + a * w_hat + b * w_hat * w_hat;
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.linear() = RotationFromThetaU(w);
  motion.translation() = V * v;
  return motion;
}

}  // namespace pvsim
