// The mode logic shared by every feature kind: which L is used, and the normal equations of each
// update.
#include "vision/feature.h"

#include "core/errors.h"
#include "vision/normal_equations.h"

namespace pvsim::vision {

Feature::Feature(int dimension, InteractionMode mode)
    : dimension_(dimension),
      mode_(mode),
      s_star_(Eigen::VectorXd::Zero(dimension)),
      L_star_(InteractionMatrix::Zero(mode == InteractionMode::kCurrent ? 0 : dimension, 6)),
      H_star_(Matrix6d::Zero()),
      s_(Eigen::VectorXd::Zero(dimension)),
      e_(Eigen::VectorXd::Zero(dimension)),
      L_(InteractionMatrix::Zero(mode == InteractionMode::kDesired ? 0 : dimension, 6)),
      H_(Matrix6d::Zero()),
      g_(Vector6d::Zero()) {
  PVSIM_THROW_UNLESS(dimension > 0, dimension);
}

void Feature::ComputeFeaturesAndInteraction(const Frame& frame, Eigen::Ref<Eigen::VectorXd> s,
                                            Eigen::Ref<InteractionMatrix> L) {
  ComputeFeatures(*frame.gray, s);
  ComputeInteraction(frame, L);
}

void Feature::SetDesired(const Frame& desired) {
  PVSIM_THROW_UNLESS(desired.gray != nullptr, "frame without a gray image");
  if (mode_ == InteractionMode::kCurrent) {
    ComputeFeatures(*desired.gray, s_star_);
  } else {
    ComputeFeaturesAndInteraction(desired, s_star_, L_star_);
    ComputeNormalEquations(L_star_, s_star_, &H_star_, nullptr);
  }
  KeepDesired(desired);
  has_desired_ = true;
}

void Feature::UpdateCurrentMode(const Frame& current) {
  ComputeFeaturesAndInteraction(current, s_, L_);
  e_.noalias() = s_ - s_star_;
  ComputeNormalEquations(L_, e_, &H_, &g_);
}

void Feature::UpdateMeanMode(const Frame& current) {
  ComputeFeaturesAndInteraction(current, s_, L_);
  e_.noalias() = s_ - s_star_;
  L_ = 0.5 * (L_ + L_star_);
  ComputeNormalEquations(L_, e_, &H_, &g_);
}

const InteractionMatrix& Feature::interaction() const {
  if (mode_ == InteractionMode::kDesired) return L_star_;
  // The feature itself is never const where it was made (MakeFeature returns it mutable); only
  // this view of it is.
  if (interaction_deferred_) const_cast<Feature*>(this)->ComputeDeferredInteraction();
  return L_;
}

void Feature::ComputeDeferredInteraction() {
  ComputeInteraction(deferred_frame_, L_);
  if (mode_ == InteractionMode::kMean) L_ = 0.5 * (L_ + L_star_);
  interaction_deferred_ = false;
}

void Feature::Update(const Frame& current) {
  PVSIM_THROW_UNLESS(has_desired_, "SetDesired must come before Update");
  PVSIM_THROW_UNLESS(current.gray != nullptr, "frame without a gray image");
  interaction_deferred_ = false;
  switch (mode_) {
    case InteractionMode::kDesired:
      ComputeFeatures(*current.gray, s_);
      e_.noalias() = s_ - s_star_;
      H_ = H_star_;
      ComputeGradient(L_star_, e_, &g_);
      break;
    case InteractionMode::kCurrent:
      UpdateCurrentMode(current);
      break;
    case InteractionMode::kMean:
      UpdateMeanMode(current);
      break;
  }
}

}  // namespace pvsim::vision
