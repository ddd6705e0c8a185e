// Kinematic motion: the arm's joints follow the mapped joint velocities exactly (q += q̇·Δt).
#pragma once

#include "control/motion.h"

namespace pvsim::control {

/// q ← clamp(q + q̇·Δt) with q̇ mapped once per period at the period's start
/// (docs/method.md#motion-modes, `kinematic`); qvel is set to the realised (q_new − q)/Δt.
class KinematicMotion : public Motion {
 public:
  KinematicMotion(const world::World& world, const TwistToJointsOptions& mapping);

  /// Takes the arm's posture in `data` as the rest posture of a redundant arm's null-space term.
  void Reset(const mjModel* model, mjData* data) override;
  MotionReport Advance(const mjModel* model, mjData* data, const Vector6d& v_c,
                       double period) override;
  Eigen::Isometry3d CameraPose(const mjData* data) const override;
  void SetErrorGradient(const Vector6d& gradient) override {
    mapping_.SetErrorGradient(gradient);
  }
  const char* name() const override { return "kinematic"; }

 private:
  const world::World& world_;
  TwistToJoints mapping_;
};

}  // namespace pvsim::control
