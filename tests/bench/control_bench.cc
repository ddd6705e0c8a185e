// Benchmarks of the control stage: the twist-to-joints mapping and one 0.04 s dynamic period.
#include <benchmark/benchmark.h>

#include <string>

#include "control/control_law.h"
#include "control/dynamic_motion.h"
#include "control/twist_to_joints.h"
#include "world/camera_poses.h"
#include "world/inverse_kinematics.h"
#include "world/world.h"

namespace pvsim::control {
namespace {

world::WorldOptions BenchWorldOptions() {
  world::WorldOptions options;
  options.scene_path = std::string(PVSIM_SOURCE_DIR) + "/scenes/ur10e_target.xml";
  return options;
}

// The arm at the desired camera pose, 0.8 m above the target.
void PlaceAtDesiredPose(const world::World& world, world::WorldState& state) {
  const Eigen::Isometry3d desired = world::DesiredCameraPose(state.TargetPose(world), 0.8);
  world::SolveCameraPose(world, state, desired, world.home());
}

void BM_TwistToJointsMap(benchmark::State& bench) {
  const world::World world(BenchWorldOptions());
  world::WorldState state(world);
  PlaceAtDesiredPose(world, state);
  TwistToJoints mapper(world);
  Vector6d v_c;
  v_c << 0.01, -0.02, 0.03, 0.05, -0.04, 0.1;
  JointVector qdot;
  for (auto _ : bench) {
    const MappingReport report = mapper.Map(world.model(), state.data(), v_c, qdot);
    benchmark::DoNotOptimize(report);
    benchmark::DoNotOptimize(qdot);
  }
}
BENCHMARK(BM_TwistToJointsMap);

void BM_LevenbergMarquardtTwist(benchmark::State& bench) {
  const auto law = MakeControlLaw(ControlSpec{});
  Matrix6d H = Matrix6d::Identity() * 1e6;
  H(0, 4) = H(4, 0) = 2e5;
  const Vector6d g = Vector6d::Constant(1e3);
  int iteration = 0;
  for (auto _ : bench) {
    const Vector6d v_c = law->ComputeTwist(H, g, 1e4, iteration++);
    benchmark::DoNotOptimize(v_c);
  }
}
BENCHMARK(BM_LevenbergMarquardtTwist);

// One control period of the dynamic mode: 20 physics steps at 2 ms, with (arg 1) or without (arg 0)
// re-mapping the twist at every step.
void BM_DynamicMotionAdvance(benchmark::State& bench) {
  const world::World world(BenchWorldOptions());
  world::WorldState state(world);
  PlaceAtDesiredPose(world, state);
  ServoOptions servo;
  servo.remap_every_step = bench.range(0) != 0;
  DynamicMotion motion(world, TwistToJointsOptions{}, servo);
  motion.Reset(world.model(), state.data());
  Vector6d v_c;
  v_c << 0.002, -0.001, 0.002, 0.01, -0.01,
      0.02;  // slow, so that the arm stays in place for long runs
  for (auto _ : bench) {
    const MotionReport report = motion.Advance(world.model(), state.data(), v_c, 0.04);
    benchmark::DoNotOptimize(report);
    v_c = -v_c;  // back and forth
  }
}
BENCHMARK(BM_DynamicMotionAdvance)->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace pvsim::control
