// The camera's recent path: a ring of the simulation's states and the interpolation between them.
#include "control/motion_trace.h"

#include "core/errors.h"

namespace pvsim::control {

MotionTrace::MotionTrace(const world::World& world, int capacity) : world_(world) {
  PVSIM_THROW_UNLESS(capacity >= 2, capacity);
  Sample empty;
  empty.q = JointVector::Zero(world.arm_dof());
  ring_.assign(static_cast<std::size_t>(capacity), empty);
}

void MotionTrace::Record(const mjData* data, const Eigen::Isometry3d& w_T_cam,
                         const Vector6d& twist) {
  Sample& sample = ring_[next_];
  sample.time = data->time;
  for (int i = 0; i < world_.arm_dof(); ++i) sample.q[i] = data->qpos[world_.qpos_addresses()[i]];
  sample.w_T_cam = w_T_cam;
  sample.twist = twist;
  const int capacity = static_cast<int>(ring_.size());
  next_ = (next_ + 1) % capacity;
  if (count_ == capacity) dropped_ = true;
  if (count_ < capacity) ++count_;
  if (count_ == 1) dropped_ = false;
}

const MotionTrace::Sample& MotionTrace::sample(int i) const {
  PVSIM_THROW_UNLESS(i >= 0 && i < count_, i, count_);
  const int capacity = static_cast<int>(ring_.size());
  return ring_[(next_ - count_ + i + capacity) % capacity];
}

void MotionTrace::StateAt(double time, Sample& out) const {
  PVSIM_THROW_UNLESS(count_ > 0, "no state recorded", count_);
  const Sample& oldest = sample(0);
  if (time <= oldest.time) {
    PVSIM_THROW_UNLESS(!dropped_ || time == oldest.time, "looks back beyond the trace", time,
                       oldest.time);
    out = oldest;
    return;
  }
  // The newest sample at or before `time` (the look back is short: a few samples).
  int after = count_ - 1;
  while (after > 0 && sample(after - 1).time >= time) --after;
  const Sample& b = sample(after);
  if (time >= b.time) {  // the newest, or exactly at a sample
    out = b;
    return;
  }
  const Sample& a = sample(after - 1);
  const double s = (time - a.time) / (b.time - a.time);
  out.time = time;
  out.q = a.q + s * (b.q - a.q);
  out.w_T_cam = a.w_T_cam * ExpMap(b.twist, time - a.time);
  out.twist = b.twist;
}

}  // namespace pvsim::control
