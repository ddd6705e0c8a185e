// The features of a Gaussian-blurred image, with the interaction matrix that is exact for them:
// the scale space of the wide-basin schedule.
#pragma once

#include <memory>

#include "core/types.h"
#include "vision/feature.h"
#include "vision/luminance_feature.h"
#include "vision/scale_space.h"

namespace pvsim::vision {

/// s = f(G_σ ∗ I) for a feature f that is linear in the image (PVS, or LWT without
/// normalisation), and L = f(G_σ ∗ L_I) column by column: under brightness constancy
/// d(G∗I)/dt = G∗(L_I·v), so blurring the six full-resolution L_I columns gives the exact Jacobian
/// of the blurred features. The gradient of the blurred image would not: near the image edge the
/// blur sees replicated pixels that do not move with the scene, and the error grows with σ. Both
/// blurs act on the region where L_I exists (the image minus the gradient filter's radius), with
/// replicated borders, and f then crops its own border from the result. σ = 0 is f itself.
/// Sized at construction; nothing allocates per frame.
class BlurredFeature : public Feature {
 public:
  /// @param inner the linear feature f; @param luminance its border, gradient filter, depth mode,
  /// Z* and interaction mode (the border must be at least the gradient filter's radius).
  /// @throws InternalError for a border smaller than the gradient filter's radius.
  BlurredFeature(std::unique_ptr<Feature> inner, const Intrinsics& intrinsics,
                 const LuminanceOptions& luminance);

  /// The blur of the next frames and desired frames, px.
  void set_sigma_px(double sigma_px) { sigma_px_ = sigma_px; }
  double sigma_px() const { return sigma_px_; }

  void ComputeFeatures(const GrayImage& image, Eigen::Ref<Eigen::VectorXd> s) override;
  void ComputeInteraction(const Frame& frame, Eigen::Ref<InteractionMatrix> L) override;

 private:
  // The L_I region of blurred_ = that region of the image, blurred by σ.
  void BlurImage(const GrayImage& image);

  std::unique_ptr<Feature> inner_;
  LuminanceInteraction interaction_rows_;
  ScaleSpaceBlur blur_;
  double sigma_px_ = 0.0;
  Image columns_;           // 6·region rows × region cols: the six L_I columns as planes
  GrayImage blurred_;       // H×W: what f sees
  Eigen::VectorXd column_;  // N: f of one blurred L_I column
};

}  // namespace pvsim::vision
