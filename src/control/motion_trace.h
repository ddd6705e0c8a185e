// The recent path of the camera as the simulation made it, for rendering it at past instants (a
// frame exposed over time: motion blur, a rolling shutter).
#pragma once

#include <mujoco/mujoco.h>

#include <vector>

#include "core/types.h"
#include "world/world.h"

namespace pvsim::control {

using world::JointVector;

/// The states a motion passed through over its last few periods: the arm's joints and the free
/// camera's pose at each instant the simulation computed one (every physics step in dynamic mode,
/// every period in the others), newest last, in a ring of fixed capacity. Between two samples the
/// state is what the motion did in between: the joints linear in time (the position update of
/// MuJoCo's integrators, and of the kinematic mode over its period) and the free camera along the
/// twist it was given, w_T(t) = w_T_a · exp((t − t_a) v). Before the first sample the state is the
/// first one (the arm rests before the episode starts). Sized at construction; no allocation after.
class MotionTrace {
 public:
  /// One state: the time (data->time), the arm's joints, the free camera's pose and the twist it
  /// followed since the sample before (both identity and zero for the arm modes).
  struct Sample {
    double time = 0.0;
    JointVector q;
    Eigen::Isometry3d w_T_cam = Eigen::Isometry3d::Identity();
    Vector6d twist = Vector6d::Zero();
  };

  /// Keeps up to `capacity` samples (≥ 2): a look back over span s needs span / interval + 2.
  MotionTrace(const world::World& world, int capacity);

  /// Forgets every sample.
  void Clear() { count_ = 0; }
  /// Appends the state of `data` (its joints and time) with the free camera's `w_T_cam` and the
  /// twist that led there.
  void Record(const mjData* data, const Eigen::Isometry3d& w_T_cam, const Vector6d& twist);
  /// The state at time `time` into `out`: interpolated between the two samples around it, the
  /// first before them, the newest after them.
  /// @throws InternalError when empty, or when `time` is older than the samples kept after the
  /// ring dropped some (a capacity too small for the look back).
  void StateAt(double time, Sample& out) const;

  int size() const { return count_; }
  /// Sample i, 0 the oldest kept.
  const Sample& sample(int i) const;
  /// The newest sample's time.
  double newest_time() const { return sample(count_ - 1).time; }

 private:
  const world::World& world_;
  std::vector<Sample> ring_;
  int next_ = 0;   // where the next Record writes
  int count_ = 0;  // samples kept
  bool dropped_ = false;  // the ring has overwritten samples since Clear
};

}  // namespace pvsim::control
