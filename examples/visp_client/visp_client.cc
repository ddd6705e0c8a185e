// Drives a pvsim episode with ViSP 3.5 as the control law: ViSP's vpFeatureLuminance (s of the
// image pvsim renders, s* of its desired image) in a vpServo task (eye-in-hand, L at the current
// image), and the Levenberg–Marquardt step of ViSP's photometric servoing example on the task's L
// and e. The camera twist ViSP computes goes through pvsim's arm (the spec's motion mode: a free
// camera or the UR10e's joints); the pass verdict is pvsim's, on the final pose error.
//   visp_client [SPEC.yaml [LOG.csv]]   (default: pvsim's small case, classical PVS, camera mode;
//                                        LOG.csv: pvsim's log of the episode, written when given)
// Prints the outcome, the iterations and the final error; exits 0 when the episode passed, 1 when
// not, 2 on a bad spec.
#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpImage.h>
#include <visp3/core/vpMatrix.h>
#include <visp3/visual_features/vpFeatureLuminance.h>
#include <visp3/vs/vpServo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <string>

#include "core/errors.h"
#include "episode/episode_runner.h"
#include "render/renderer.h"
#include "spec/spec_loader.h"
#include "spec/stage_options.h"
#include "world/world.h"

namespace {

// ViSP's example: μ = 0.01, then 1e-4 from the 90th update on.
constexpr int kSwitchUpdate = 90;
constexpr double kEarlyMu = 0.01;
constexpr double kLateMu = 1e-4;

// pvsim's gray image (doubles in [0, 255]) as ViSP's 8-bit image.
void ToVisp(const pvsim::GrayImage& gray, vpImage<unsigned char>& image) {
  for (unsigned int v = 0; v < image.getHeight(); ++v) {
    for (unsigned int u = 0; u < image.getWidth(); ++u) {
      image[v][u] = static_cast<unsigned char>(std::clamp(std::lround(gray(v, u)), 0L, 255L));
    }
  }
}

// ViSP's feature s of one image and the servo task that holds it and s*.
class VispLaw {
 public:
  VispLaw(const pvsim::spec::EpisodeSpec& spec, const pvsim::GrayImage& desired)
      : image_(static_cast<unsigned int>(spec.camera.height),
               static_cast<unsigned int>(spec.camera.width)) {
    const pvsim::Intrinsics k = pvsim::Intrinsics::FromFovy(spec.camera.width, spec.camera.height,
                                                            spec.camera.fovy_deg * M_PI / 180.0);
    camera_.initPersProjWithoutDistortion(k.fx, k.fy, k.cx, k.cy);
    for (vpFeatureLuminance* feature : {&s_star_, &s_}) {
      feature->init(image_.getHeight(), image_.getWidth(), spec.target.depth);
      feature->setCameraParameters(camera_);
    }
    ToVisp(desired, image_);
    s_star_.buildFrom(image_);
    servo_.setServo(vpServo::EYEINHAND_CAMERA);
    servo_.setInteractionMatrixType(vpServo::CURRENT);
    servo_.addFeature(s_, s_star_);
  }

  // The twist v = −λ (H + μ·diag(H))⁻¹ Lᵀe, H = LᵀL, of the task at `gray`, saturated as pvsim's
  // law is (one factor for the whole twist).
  pvsim::Vector6d Twist(const pvsim::GrayImage& gray, int update,
                        const pvsim::control::ControlSpec& control) {
    ToVisp(gray, image_);
    s_.buildFrom(image_);
    const vpMatrix L = servo_.computeInteractionMatrix();
    const vpColVector e = servo_.computeError();
    const vpMatrix H = L.AtA();
    vpMatrix damped = H;
    const double mu = update < kSwitchUpdate ? kEarlyMu : kLateMu;
    for (unsigned int i = 0; i < 6; ++i) damped[i][i] += mu * H[i][i];
    const vpColVector v = -control.lambda * (damped.inverseByLU() * (L.t() * e));
    pvsim::Vector6d twist;
    for (int i = 0; i < 6; ++i) twist[i] = v[static_cast<unsigned int>(i)];
    double scale = 1.0;
    const double linear = twist.head<3>().norm();
    const double angular = twist.tail<3>().norm();
    if (linear > control.max_linear_speed) scale = control.max_linear_speed / linear;
    const double max_angular = control.max_angular_speed_deg * M_PI / 180.0;
    if (angular * scale > max_angular) scale = max_angular / angular;
    return scale * twist;
  }

 private:
  vpImage<unsigned char> image_;
  vpCameraParameters camera_;
  vpFeatureLuminance s_star_, s_;
  vpServo servo_;
};

}  // namespace

int main(int argc, char** argv) {
  const std::string data_dir = PVSIM_DATA_DIR;
  const std::string path = argc > 1 ? argv[1] : data_dir + "/scenes/cases/small-pvs-camera.yaml";
  try {
    const pvsim::spec::EpisodeSpec spec = pvsim::spec::LoadSpec(path, {}, data_dir);
    const pvsim::world::World world(pvsim::spec::MakeWorldOptions(spec));
    pvsim::render::Renderer renderer(world.model());
    pvsim::episode::Episode episode(spec, world, renderer);
    VispLaw law(spec, episode.desired_image());
    episode.Reset();
    while (!episode.done()) {
      const pvsim::Vector6d twist =
          law.Twist(episode.current_images().gray, episode.servo().law_iteration(), spec.control);
      episode.Step(&twist);
    }
    if (argc > 2) std::ofstream(argv[2]) << episode.log().ToCsv();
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
    std::fprintf(stderr, "visp_client: %s\n", error.what());
    return 1;
  }
}
