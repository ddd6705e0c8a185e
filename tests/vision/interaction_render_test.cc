// The interaction matrices against the renderer: small camera motions from the desired pose,
// rendered through the arm and OSMesa with the pipeline's default camera, compared with L·v for PVS
// and LWT features, plain and normalised (docs/rendering.md explains the camera model).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "render/renderer.h"
#include "support/scene.h"
#include "vision/feature_factory.h"
#include "world/camera_poses.h"
#include "world/inverse_kinematics.h"

namespace pvsim::vision {
namespace {

// One camera motion v (for unit time) and the images rendered after ±v and ±2v. Each motion is
// scaled so that the mean image displacement over the region is 1 px (0.92 mm for vx, 8.0 mm for
// vz, 0.066° for wx, 0.57° for wz). Scaling by the mean, not the largest, displacement gives every
// DoF the same signal: the flow of vz and wz vanishes at the centre. The measured change is the
// Richardson extrapolation (4·D(v) − D(2v))/3 of the central differences D(h) = (s(+h) − s(−h))/2h,
// which cancels their O(h²) bias: a central difference over a 1-px shift reads a sinusoid of ω
// rad/px short by sin ω/ω (−7 % at 0.65 rad/px, where the detail subbands hold most energy), enough
// to hide a derivative filter that is itself short. Smaller steps do not help: below 0.5 px the
// rounding left in llvmpipe's 8-bit texture filtering dominates (PVS relative error 0.20 at 0.25
// px, 0.12 at 0.5 px, 0.08 at 1 px, measured with the plain difference).
constexpr double kMeanDisplacementPx = 1.0;

struct RenderedMotion {
  std::string name;
  Vector6d v;
  std::array<GrayImage, 4> gray;  // after +v, −v, +2v, −2v, with the pipeline's default camera
};

constexpr std::array<double, 4> kSteps = {1.0, -1.0, 2.0, -2.0};

// Renders the desired view and the views after each motion once for the whole suite.
class InteractionRenderTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    world::WorldOptions options = pvsim::testing::ThesisWorldOptions();
    world_ = std::make_unique<world::World>(options);
    state_ = std::make_unique<world::WorldState>(*world_);
    renderer_ = std::make_unique<render::Renderer>(world_->model());
    images_ = std::make_unique<render::RenderedImages>(world_->intrinsics().width,
                                                       world_->intrinsics().height);
    const Eigen::Isometry3d w_T_desired =
        world::DesiredCameraPose(state_->TargetPose(*world_), pvsim::testing::kThesisDepth);
    RenderAt(w_T_desired, true, render::kDefaultCameraPsfSigmaPx);
    desired_gray_ = images_->gray;
    desired_depth_ = images_->depth;
    const char* names[] = {"vx", "vy", "vz", "wx", "wy", "wz"};
    std::mt19937 generator(2024);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    for (int trial = 0; trial < 9; ++trial) {
      RenderedMotion motion;
      motion.v.setZero();
      if (trial < 6) {
        motion.v(trial) = 1.0;
        motion.name = names[trial];
      } else {
        for (int i = 0; i < 6; ++i) motion.v(i) = unit(generator);
        motion.name = "random" + std::to_string(trial - 6);
      }
      motion.v *= kMeanDisplacementPx / MeanDisplacementPx(motion.v);
      for (std::size_t i = 0; i < kSteps.size(); ++i) {
        const Eigen::Isometry3d w_T_moved = w_T_desired * ExpMap(motion.v, kSteps[i]);
        RenderAt(w_T_moved, false, render::kDefaultCameraPsfSigmaPx);
        motion.gray[i] = images_->gray;
      }
      motions_.push_back(motion);
    }
  }

  // Mean image displacement (px) over a 4-px grid of the region (the image minus a 10-px border)
  // for the twist v over unit time, from the point interaction matrix at depth Z* (thesis
  // eq. 3.37).
  static double MeanDisplacementPx(const Vector6d& v) {
    const Intrinsics& k = world_->intrinsics();
    const double Z = pvsim::testing::kThesisDepth;
    double sum = 0.0;
    int count = 0;
    for (int u = 10; u < k.width - 10; u += 4) {
      for (int r = 10; r < k.height - 10; r += 4) {
        const double x = (u - k.cx) / k.fx, y = (r - k.cy) / k.fy;
        Eigen::Matrix<double, 2, 6> L_x;
        L_x << -1.0 / Z, 0.0, x / Z, x * y, -(1.0 + x * x), y, 0.0, -1.0 / Z, y / Z, 1.0 + y * y,
            -x * y, -x;
        const Eigen::Vector2d flow = L_x * v;
        sum += std::hypot(k.fx * flow.x(), k.fy * flow.y());
        ++count;
      }
    }
    return sum / count;
  }

  static void TearDownTestSuite() {
    motions_.clear();
    images_.reset();
    renderer_.reset();
    state_.reset();
    world_.reset();
  }

  static void RenderAt(const Eigen::Isometry3d& w_T_cam, bool depth, double psf_sigma_px) {
    const world::IkResult result =
        world::SolveCameraPose(*world_, *state_, w_T_cam, world_->home());
    ASSERT_TRUE(result.converged) << result.problem;
    render::RenderRequest request;
    request.depth = depth;
    request.psf_sigma_px = psf_sigma_px;
    renderer_->Render(world_->model(), state_->data(), world_->camera_id(), request, *images_);
  }

  // Checks every motion: cosine(measured, L·v) ≥ 0.95 and relative error ≤ 15 %; prints each
  // motion's cosine / relative error / gain g = mᵀp/pᵀp (g > 1: L underestimates the change).
  void ExpectInteractionMatchesRendering(const FeatureSpec& spec) {
    const std::vector<Change> changes = MeasuredAndPredicted(spec);
    std::string summary;
    for (std::size_t i = 0; i < motions_.size(); ++i) {
      const RenderedMotion& motion = motions_[i];
      const Eigen::VectorXd& measured = changes[i].measured;
      const Eigen::VectorXd& predicted = changes[i].predicted;
      const double cosine = measured.dot(predicted) / (measured.norm() * predicted.norm());
      const double relative = (measured - predicted).norm() / predicted.norm();
      const double gain = measured.dot(predicted) / predicted.squaredNorm();
      EXPECT_GE(cosine, 0.95) << motion.name;
      EXPECT_LE(relative, 0.15) << motion.name;
      RecordProperty(motion.name + "_cosine", std::to_string(cosine));
      RecordProperty(motion.name + "_relative", std::to_string(relative));
      char line[80];
      std::snprintf(line, sizeof line, " %s %.3f/%.3f/%.2f", motion.name.c_str(), cosine, relative,
                    gain);
      summary += line;
    }
    std::printf("cosine/relative/gain:%s\n", summary.c_str());
  }

  // LWT on `subbands` (weight 1; empty: all of J = 2).
  static FeatureSpec Lwt(std::vector<Subband> subbands, bool normalise, DepthMode depth,
                         GradientFilter gradient = GradientFilter::kVisp7) {
    FeatureSpec spec;
    spec.type = FeatureType::kLwt;
    spec.interaction = InteractionMode::kCurrent;
    spec.gradient = gradient;
    spec.levels = 2;
    spec.weights.assign(subbands.size(), 1.0);
    spec.subbands = std::move(subbands);
    spec.normalize = normalise;
    spec.depth = depth;
    return spec;
  }

  struct Change {
    Eigen::VectorXd measured, predicted;
  };

  // Per motion: the rendered feature change (MeasuredChange) and L·v, with L at the desired view.
  std::vector<Change> MeasuredAndPredicted(const FeatureSpec& spec) const {
    const Intrinsics& k = world_->intrinsics();
    const std::unique_ptr<Feature> feature = MakeFeature(spec, k, 0.8);
    InteractionMatrix L(feature->dimension(), 6);
    feature->ComputeInteraction(Frame{&desired_gray_, &desired_depth_, k}, L);
    std::vector<Change> changes;
    for (const RenderedMotion& motion : motions_) {
      changes.push_back({MeasuredChange(*feature, motion.gray), L * motion.v});
    }
    return changes;
  }

  // The feature change per unit time along a motion: Richardson's (4·D(v) − D(2v))/3 from the
  // images after +v, −v, +2v, −2v.
  static Eigen::VectorXd MeasuredChange(Feature& feature, const std::array<GrayImage, 4>& gray) {
    std::array<Eigen::VectorXd, 4> s;
    for (std::size_t i = 0; i < s.size(); ++i) {
      s[i].resize(feature.dimension());
      feature.ComputeFeatures(gray[i], s[i]);
    }
    return (4.0 * 0.5 * (s[0] - s[1]) - 0.25 * (s[2] - s[3])) / 3.0;
  }

  // The median over the motions of g = mᵀp/pᵀp (g > 1: L underestimates the change).
  double MedianGain(const FeatureSpec& spec) {
    std::vector<double> gains;
    for (const Change& change : MeasuredAndPredicted(spec)) {
      gains.push_back(change.measured.dot(change.predicted) / change.predicted.squaredNorm());
    }
    std::nth_element(gains.begin(), gains.begin() + gains.size() / 2, gains.end());
    return gains[gains.size() / 2];
  }

  static FeatureSpec Pvs(DepthMode depth) {
    FeatureSpec spec;
    spec.type = FeatureType::kPvs;
    spec.interaction = InteractionMode::kCurrent;
    spec.depth = depth;
    return spec;
  }

  static std::vector<Subband> Details() {
    return {{SubbandKind::kH, 1}, {SubbandKind::kV, 1}, {SubbandKind::kD, 1},
            {SubbandKind::kH, 2}, {SubbandKind::kV, 2}, {SubbandKind::kD, 2}};
  }

  static std::unique_ptr<world::World> world_;
  static std::unique_ptr<world::WorldState> state_;
  static std::unique_ptr<render::Renderer> renderer_;
  static std::unique_ptr<render::RenderedImages> images_;
  static GrayImage desired_gray_;
  static DepthImage desired_depth_;
  static std::vector<RenderedMotion> motions_;
};

std::unique_ptr<world::World> InteractionRenderTest::world_;
std::unique_ptr<world::WorldState> InteractionRenderTest::state_;
std::unique_ptr<render::Renderer> InteractionRenderTest::renderer_;
std::unique_ptr<render::RenderedImages> InteractionRenderTest::images_;
GrayImage InteractionRenderTest::desired_gray_;
DepthImage InteractionRenderTest::desired_depth_;
std::vector<RenderedMotion> InteractionRenderTest::motions_;

// At the default camera (PSF σ = 2 px, 8-bit), worst over the nine motions, cosine / relative
// error / median gain with ViSP's filter: PVS 0.996/0.110/1.05, A2 0.995/0.116/1.06, all subbands
// 0.993/0.143/1.07, normalised A2 0.995/0.116/1.06; constant and rendered depth agree (the target
// is fronto-parallel at Z*). Without the PSF the same cases fail by far (docs/rendering.md).
TEST_F(InteractionRenderTest, PvsConstantDepth) {
  ExpectInteractionMatchesRendering(Pvs(DepthMode::kConstant));
}
TEST_F(InteractionRenderTest, PvsRenderedDepth) {
  ExpectInteractionMatchesRendering(Pvs(DepthMode::kRendered));
}
TEST_F(InteractionRenderTest, LwtA2ConstantDepth) {
  ExpectInteractionMatchesRendering(Lwt({{SubbandKind::kA, 2}}, false, DepthMode::kConstant));
}
TEST_F(InteractionRenderTest, LwtA2RenderedDepth) {
  ExpectInteractionMatchesRendering(Lwt({{SubbandKind::kA, 2}}, false, DepthMode::kRendered));
}
TEST_F(InteractionRenderTest, LwtAllSubbandsConstantDepth) {
  ExpectInteractionMatchesRendering(Lwt({}, false, DepthMode::kConstant));
}
TEST_F(InteractionRenderTest, LwtAllSubbandsRenderedDepth) {
  ExpectInteractionMatchesRendering(Lwt({}, false, DepthMode::kRendered));
}
TEST_F(InteractionRenderTest, NormalisedLwtA2) {
  ExpectInteractionMatchesRendering(Lwt({{SubbandKind::kA, 2}}, true, DepthMode::kConstant));
}
TEST_F(InteractionRenderTest, NormalisedLwtA2RenderedDepth) {
  ExpectInteractionMatchesRendering(Lwt({{SubbandKind::kA, 2}}, true, DepthMode::kRendered));
}

// The detail subbands with ViSP's 7-tap filter fall short (cosine / relative error / gain g =
// mᵀp/pᵀp, same for both depths): details vx..wy 0.996/0.15/1.12, vz wz 0.990/0.165/1.06, random
// 0.989/0.19/1.10; normalised details and normalised all (whose six detail subbands outweigh A2
// after z-scoring) 0.985–0.995/0.18–0.21/1.05–1.14. The direction is right but L is 10–14 % short:
// ViSP's filter is a smoothing derivative (response −12 % at 0.5 rad/px, −39 % at 1 rad/px) and the
// detail subbands weight exactly the frequencies it underestimates. The eighth-order central
// difference (features.gradient: central8) reads them within 1 %, and these features pass with it:
// details 0.994/0.109/0.99, normalised details and normalised all 0.991/0.134/0.99, all subbands
// 0.997/0.078/1.00, A2 0.997/0.071/1.00 (the worst cases are always vz and wz, whose flow is twice
// the mean at the image edges, so the O(h⁴) remainder of the extrapolation is largest there).
TEST_F(InteractionRenderTest, LwtDetailsConstantDepth) {
  ExpectInteractionMatchesRendering(
      Lwt(Details(), false, DepthMode::kConstant, GradientFilter::kCentral8));
}
TEST_F(InteractionRenderTest, LwtDetailsRenderedDepth) {
  ExpectInteractionMatchesRendering(
      Lwt(Details(), false, DepthMode::kRendered, GradientFilter::kCentral8));
}
TEST_F(InteractionRenderTest, NormalisedLwtDetails) {
  ExpectInteractionMatchesRendering(
      Lwt(Details(), true, DepthMode::kConstant, GradientFilter::kCentral8));
}
TEST_F(InteractionRenderTest, NormalisedLwtDetailsRenderedDepth) {
  ExpectInteractionMatchesRendering(
      Lwt(Details(), true, DepthMode::kRendered, GradientFilter::kCentral8));
}
TEST_F(InteractionRenderTest, NormalisedLwtAllSubbands) {
  ExpectInteractionMatchesRendering(Lwt({}, true, DepthMode::kConstant, GradientFilter::kCentral8));
}
TEST_F(InteractionRenderTest, NormalisedLwtAllSubbandsRenderedDepth) {
  ExpectInteractionMatchesRendering(Lwt({}, true, DepthMode::kRendered, GradientFilter::kCentral8));
}
TEST_F(InteractionRenderTest, LwtAllSubbandsEighthOrderDifference) {
  ExpectInteractionMatchesRendering(
      Lwt({}, false, DepthMode::kConstant, GradientFilter::kCentral8));
}
TEST_F(InteractionRenderTest, PvsEighthOrderDifference) {
  FeatureSpec spec = Pvs(DepthMode::kConstant);
  spec.gradient = GradientFilter::kCentral8;
  ExpectInteractionMatchesRendering(spec);
}
TEST_F(InteractionRenderTest, LwtA2EighthOrderDifference) {
  ExpectInteractionMatchesRendering(
      Lwt({{SubbandKind::kA, 2}}, false, DepthMode::kRendered, GradientFilter::kCentral8));
}

// The guard on the diagnosis: ViSP's filter on the details is short by more than the error bound
// allows, so the cases above would fail with it (a change that made it pass would need a look).
TEST_F(InteractionRenderTest, VispFilterUnderestimatesTheDetailSubbands) {
  const double gain = MedianGain(Lwt(Details(), false, DepthMode::kConstant));
  EXPECT_GE(gain, 1.05);
  const double central8_gain =
      MedianGain(Lwt(Details(), false, DepthMode::kConstant, GradientFilter::kCentral8));
  EXPECT_LT(std::abs(central8_gain - 1.0), std::abs(gain - 1.0));
}

}  // namespace
}  // namespace pvsim::vision
