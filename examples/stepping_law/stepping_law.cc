// Steps a pvsim episode with a control law of this program's own: Levenberg–Marquardt on pvsim's
// features, v = −λ (H + μ·diag(H))⁻¹ Lᵀe with H = LᵀL, the spec's λ, μ = 0.01 for the first 90
// updates and 1e-4 after (ViSP's photometric servoing example), the twist scaled down to the spec's
// speed limits. pvsim renders the
// camera, computes s, e and L, and moves the camera (or the arm) by the twist; the pass verdict is
// pvsim's, on the final pose error.
//   stepping_law [SPEC.yaml]   (default: pvsim's small case, classical PVS, camera mode)
// Exits 0 when the episode passed its criteria, 1 when not, 2 on a bad spec.
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>

#include "core/errors.h"
#include "episode/episode_runner.h"
#include "render/renderer.h"
#include "spec/spec_loader.h"
#include "spec/stage_options.h"
#include "world/world.h"

namespace {

// The damping keeps the first steps off the valley of the image error along which a sideways
// translation and a rotation about the other axis nearly cancel: Gauss–Newton (μ = 0) at the speed
// limit runs along it from the small case's start and loses the target; kept at 0.01, it leaves the
// camera 19 mm from the goal after 1000 updates.
constexpr int kSwitchUpdate = 90;
constexpr double kEarlyMu = 0.01;
constexpr double kLateMu = 1e-4;

// The camera twist of update `update`, scaled as a whole to the spec's speed limits.
pvsim::Vector6d LevenbergMarquardtTwist(const pvsim::vision::Feature& feature,
                                        const pvsim::control::ControlSpec& control, int update) {
  pvsim::Matrix6d damped = feature.hessian();
  damped.diagonal() *= 1.0 + (update < kSwitchUpdate ? kEarlyMu : kLateMu);
  pvsim::Vector6d twist = -control.lambda * damped.ldlt().solve(feature.gradient());
  double scale = 1.0;
  const double linear = twist.head<3>().norm();
  const double angular = twist.tail<3>().norm();
  if (linear > control.max_linear_speed) scale = control.max_linear_speed / linear;
  const double max_angular = control.max_angular_speed_deg * M_PI / 180.0;
  if (angular * scale > max_angular) scale = max_angular / angular;
  return scale * twist;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string data_dir = PVSIM_DATA_DIR;
  const std::string path = argc > 1 ? argv[1] : data_dir + "/scenes/cases/small-pvs-camera.yaml";
  try {
    const pvsim::spec::EpisodeSpec spec = pvsim::spec::LoadSpec(path, {}, data_dir);
    const pvsim::world::World world(pvsim::spec::MakeWorldOptions(spec));
    pvsim::render::Renderer renderer(world.model());
    pvsim::episode::Episode episode(spec, world, renderer);
    episode.Reset();
    while (!episode.done()) {
      const pvsim::Vector6d twist = LevenbergMarquardtTwist(episode.servo().feature(), spec.control,
                                                            episode.servo().law_iteration());
      episode.Step(&twist);
    }
    const pvsim::episode::EpisodeResult& result = episode.result();
    std::printf("%s after %d iterations: |t| = %.4f mm, |theta-u| = %.5f deg, passed %s\n",
                pvsim::ToString(result.outcome), result.iterations,
                result.final_error.translation_norm_mm, result.final_error.rotation_norm_deg,
                result.passed ? "yes" : "no");
    return result.passed ? 0 : 1;
  } catch (const pvsim::InputError& error) {
    std::fprintf(stderr, "%s\n", error.what());
    return 2;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "stepping_law: %s\n", error.what());
    return 1;
  }
}
