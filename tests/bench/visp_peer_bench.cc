// ViSP 3.5's photometric visual servoing loop on pvsim's default camera and target, the peer of
// BM_ClosedLoopIteration (docs/performance.md); built only where ViSP is installed
// (tests/CMakeLists.txt).
#include <benchmark/benchmark.h>

#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpColVector.h>
#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/core/vpImage.h>
#include <visp3/core/vpMath.h>
#include <visp3/core/vpMatrix.h>
#include <visp3/core/vpRotationMatrix.h>
#include <visp3/core/vpRxyzVector.h>
#include <visp3/core/vpTranslationVector.h>
#include <visp3/io/vpImageIo.h>
#include <visp3/robot/vpImageSimulator.h>
#include <visp3/robot/vpRobot.h>
#include <visp3/robot/vpSimulatorCamera.h>
#include <visp3/visual_features/vpFeatureLuminance.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include "core/types.h"
#include "spec/spec_loader.h"

namespace pvsim::episode {
namespace {

using Clock = std::chrono::steady_clock;

// As BM_ClosedLoopIteration: each benchmark iteration is one episode of this many control
// iterations from the start pose, and the counters are the episode's per-iteration medians.
constexpr int kControlIterations = 40;

// The constants of ViSP's example photometricVisualServoing.cpp: gain (1/s), LM damping, and the
// simulated camera's sampling time (s). Its switch to μ = 1e-4 at iteration 90 comes after the 40
// iterations timed here.
constexpr double kLambda = 30.0;
constexpr double kMu = 0.01;
constexpr double kSamplingTimeS = 0.04;

double Milliseconds(Clock::time_point from, Clock::time_point to) {
  return std::chrono::duration<double, std::milli>(to - from).count();
}

double Median(std::array<double, kControlIterations> values) {
  auto middle = values.begin() + kControlIterations / 2;
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

// The target's pose in a camera with the default spec's start offset, in ViSP's convention
// (docs/conventions.md#start-offsets, `frame: object`, `rotation: rxyz`):
// c0To = [Rx·Ry·Rz | (tx, ty, Z* + tz)].
vpHomogeneousMatrix StartTargetPose(const spec::EpisodeSpec& spec) {
  const Eigen::Vector3d& t = spec.start.translation;
  const Eigen::Vector3d& r = spec.start.rotation_deg;
  const vpTranslationVector translation(t.x(), t.y(), spec.target.depth + t.z());
  const vpRotationMatrix rotation(
      vpRxyzVector(vpMath::rad(r.x()), vpMath::rad(r.y()), vpMath::rad(r.z())));
  return vpHomogeneousMatrix(translation, rotation);
}

// The example's loop on the default spec's camera and target. One control iteration: the simulated
// image at the current pose; the luminance feature, its error and, as the issue asks, L at the
// current image (the example keeps L at I*); the LM step v = −λ (H + μ diag H)⁻¹ Lᵀ e with H = LᵀL;
// the free-flying camera's pose update. `in_place` selects how the step is evaluated: false as the
// example writes it, `((μ diag H + H).inverseByLU() * L.t()) * e`, with a new 6 × N Lᵀ and a new
// 6 × N product every iteration; true with ViSP's in-place calls, `L.AtA(H)` and `L.transpose(Lt)`
// into kept storage and the product as (H + μ diag H)⁻¹ (Lᵀ e), the cheapest form ViSP's API
// offers.
class VispPeer {
 public:
  /// Per-iteration times of one episode (ms): image, features, control and their sum.
  struct EpisodeTimes {
    std::array<double, kControlIterations> image{}, features{}, control{}, total{};
  };

  VispPeer(const spec::EpisodeSpec& spec, bool in_place);

  /// Runs kControlIterations iterations from the start pose, timing each part into `times`.
  void RunEpisode(EpisodeTimes& times);

  /// ‖e‖² at the episode's last iteration over its first: below 1 when the loop servos.
  double cost_ratio() const { return last_cost_ / first_cost_; }

 private:
  void Control();

  bool in_place_;
  vpCameraParameters camera_;
  vpImageSimulator simulator_;
  vpFeatureLuminance s_star_, s_;
  vpHomogeneousMatrix c0_M_o_;  // the target in the start camera
  vpHomogeneousMatrix w_M_o_;   // identity: the world frame is the target's
  vpHomogeneousMatrix c_M_o_;   // the target in the current camera
  vpSimulatorCamera robot_;
  vpImage<unsigned char> image_;  // H × W gray levels
  vpColVector e_;                 // N, s − s* (gray levels)
  vpMatrix L_;                    // N × 6, L at the current image
  vpMatrix L_t_;                  // 6 × N, Lᵀ (in-place form)
  vpMatrix H_;                    // 6 × 6, LᵀL
  vpMatrix diag_H_;               // 6 × 6
  vpColVector v_;                 // 6, the camera twist (m/s, rad/s)
  double first_cost_ = 0, last_cost_ = 0;
};

VispPeer::VispPeer(const spec::EpisodeSpec& spec, bool in_place)
    : in_place_(in_place), c0_M_o_(StartTargetPose(spec)) {
  const Intrinsics k = Intrinsics::FromFovy(spec.camera.width, spec.camera.height,
                                            vpMath::rad(spec.camera.fovy_deg));
  camera_.initPersProjWithoutDistortion(k.fx, k.fy, k.cx, k.cy);
  const auto rows = static_cast<unsigned int>(k.height);
  const auto cols = static_cast<unsigned int>(k.width);
  const double depth = spec.target.depth;

  // The target: the spec's texture on pvsim's 0.6 m × 0.43 m plane (scenes/ur10e_target.xml), x
  // along the texture's width and y down; corners top left, top right, bottom right, bottom left.
  vpImage<unsigned char> texture;
  vpImageIo::read(texture, spec.target.texture);
  std::array<vpColVector, 4> corners;
  const std::array<double, 4> corner_x = {-0.3, 0.3, 0.3, -0.3};
  const std::array<double, 4> corner_y = {-0.215, -0.215, 0.215, 0.215};
  for (int i = 0; i < 4; ++i) {
    corners[i].resize(3);
    corners[i][0] = corner_x[i];
    corners[i][1] = corner_y[i];
    corners[i][2] = 0.0;
  }
  simulator_.setInterpolationType(vpImageSimulator::BILINEAR_INTERPOLATION);
  simulator_.init(texture, corners.data());

  vpHomogeneousMatrix cd_M_o;
  cd_M_o[2][3] = depth;
  image_.resize(rows, cols, 0);
  simulator_.setCameraPosition(cd_M_o);
  simulator_.getImage(image_, camera_);
  for (vpFeatureLuminance* feature : {&s_star_, &s_}) {
    feature->init(rows, cols, depth);
    feature->setCameraParameters(camera_);
  }
  s_star_.buildFrom(image_);
  robot_.setSamplingTime(kSamplingTimeS);
}

void VispPeer::RunEpisode(EpisodeTimes& times) {
  c_M_o_ = c0_M_o_;
  robot_.setPosition(w_M_o_ * c_M_o_.inverse());  // which switches it to position control
  robot_.setRobotState(vpRobot::STATE_VELOCITY_CONTROL);
  for (int k = 0; k < kControlIterations; ++k) {
    const Clock::time_point t0 = Clock::now();
    simulator_.setCameraPosition(c_M_o_);
    simulator_.getImage(image_, camera_);
    const Clock::time_point t1 = Clock::now();
    s_.buildFrom(image_);
    s_.error(s_star_, e_);
    s_.interaction(L_);
    const Clock::time_point t2 = Clock::now();
    Control();
    const Clock::time_point t3 = Clock::now();
    times.image[k] = Milliseconds(t0, t1);
    times.features[k] = Milliseconds(t1, t2);
    times.control[k] = Milliseconds(t2, t3);
    times.total[k] = Milliseconds(t0, t3);
    if (k == 0) first_cost_ = e_.sumSquare();
  }
  last_cost_ = e_.sumSquare();
}

void VispPeer::Control() {
  if (in_place_) {
    L_.AtA(H_);
  } else {
    H_ = L_.AtA();
  }
  diag_H_.eye(6);
  for (unsigned int i = 0; i < 6; ++i) diag_H_[i][i] = H_[i][i];
  if (in_place_) {
    L_.transpose(L_t_);
    v_ = -kLambda * (((kMu * diag_H_) + H_).inverseByLU() * (L_t_ * e_));
  } else {
    v_ = -kLambda * (((kMu * diag_H_) + H_).inverseByLU() * L_.t() * e_);
  }
  robot_.setVelocity(vpRobot::CAMERA_FRAME, v_);
  c_M_o_ = robot_.getPosition().inverse() * w_M_o_;
}

// The argument selects the step's form: 0 the example's, 1 in place (VispPeer).
void BM_VispPeerIteration(benchmark::State& state) {
  VispPeer peer(spec::LoadSpec("", {}, PVSIM_SOURCE_DIR), state.range(0) != 0);
  VispPeer::EpisodeTimes times;
  double image_ms = 0, features_ms = 0, control_ms = 0, total_ms = 0;
  for ([[maybe_unused]] auto _ : state) {
    peer.RunEpisode(times);
    image_ms += Median(times.image);
    features_ms += Median(times.features);
    control_ms += Median(times.control);
    total_ms += Median(times.total);
  }
  const double runs = static_cast<double>(state.iterations());
  state.counters["ms_per_iteration"] = total_ms / runs;
  state.counters["image_ms"] = image_ms / runs;
  state.counters["features_ms"] = features_ms / runs;
  state.counters["control_ms"] = control_ms / runs;
  state.counters["cost_ratio"] = peer.cost_ratio();
}
BENCHMARK(BM_VispPeerIteration)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace pvsim::episode
