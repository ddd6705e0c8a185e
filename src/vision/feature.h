// Feature: the one interface of every visual-feature kind (s, s*, e = s − s*, L, H = LᵀL, g = Lᵀe).
#pragma once

#include <Eigen/Core>

#include "core/enum_names.h"
#include "core/types.h"
#include "vision/frame.h"

namespace pvsim::vision {

/// Which image the interaction matrix is computed at (docs/method.md#features, ViSP's
/// vpServo::vpServoIteractionMatrixType).
enum class InteractionMode {
  kDesired,  ///< at I* (and its depth), once in SetDesired
  kCurrent,  ///< at the current image (and its depth), every iteration
  kMean,     ///< ½(L(I) + L(I*)); with constant depth this is L of the mean gradient
};

}  // namespace pvsim::vision

/// The modes as specs name them (features.interaction).
template <>
struct pvsim::EnumNames<pvsim::vision::InteractionMode> {
  static constexpr std::array<const char*, 3> kNames = {"desired", "current", "mean"};
};

namespace pvsim::vision {

/// A visual feature s ∈ R^N of a camera image and its interaction matrix L (N×6) with ṡ = L·v_c,
/// where v_c = (v, ω) is the camera twist in the camera frame. The constructor of each kind sizes
/// everything; SetDesired and Update then never allocate. Typical loop:
///
///     feature.SetDesired(desired_frame);          // s*, and L*, H* when the mode needs them
///     for (...) { feature.Update(frame);          // s, e = s − s*, L, H = LᵀL, g = Lᵀe
///                 v_c = law(feature.hessian(), feature.gradient(), feature.error().norm()); }
///
/// The control law only sees e, L, H and g, never the kind.
class Feature {
 public:
  virtual ~Feature() = default;
  Feature(const Feature&) = delete;
  Feature& operator=(const Feature&) = delete;

  /// Number of rows N of s and L.
  int dimension() const { return dimension_; }

  /// Where L is computed.
  InteractionMode interaction_mode() const { return mode_; }

  /// Computes s of a gray image (H×W of the intrinsics given at construction) into s (N).
  virtual void ComputeFeatures(const GrayImage& image, Eigen::Ref<Eigen::VectorXd> s) = 0;

  /// Computes the interaction matrix of the frame's own image and depth into L (N×6), whatever the
  /// mode.
  virtual void ComputeInteraction(const Frame& frame, Eigen::Ref<InteractionMatrix> L) = 0;

  /// Caches s* of the desired frame, and L* (and H* = L*ᵀL*) of it for the desired and mean modes.
  void SetDesired(const Frame& desired);

  /// Computes, for the current frame, s, e = s − s*, L per the mode, H = LᵀL and g = Lᵀe.
  /// @throws InternalError if SetDesired was not called.
  void Update(const Frame& current);

  /// s* (N), valid after SetDesired.
  const Eigen::VectorXd& desired_features() const { return s_star_; }
  /// s (N) of the last Update.
  const Eigen::VectorXd& features() const { return s_; }
  /// e = s − s* (N) of the last Update.
  const Eigen::VectorXd& error() const { return e_; }
  /// L (N×6) used by the last Update: L* in the desired mode. After a fused update that deferred
  /// L (DeferInteraction), the first call computes it from that update's frame.
  const InteractionMatrix& interaction() const;

  /// With `defer`, the fused updates (current and mean modes) leave L unwritten, a 3.2 MB store an
  /// iteration at 320×240 that a caller reading only e, H and g (the episode's loop) does not need;
  /// interaction() then computes L when asked, from the last Update's frame, whose images must
  /// still be the ones that Update saw. The general paths need L for H and g and write it anyway.
  void DeferInteraction(bool defer) { defer_interaction_ = defer; }
  /// H = LᵀL (6×6) of the last Update.
  const Matrix6d& hessian() const { return H_; }
  /// g = Lᵀe (6) of the last Update.
  const Vector6d& gradient() const { return g_; }

 protected:
  /// Sizes s, s*, e (N) and L, L* (N×6).
  Feature(int dimension, InteractionMode mode);

  /// Fills s (N) and L (N×6) of one frame; kinds override it when computing both together is
  /// cheaper.
  virtual void ComputeFeaturesAndInteraction(const Frame& frame, Eigen::Ref<Eigen::VectorXd> s,
                                             Eigen::Ref<InteractionMatrix> L);

  /// Fills s_, e_, L_, H_ and g_ for the current mode; the default computes s and L, then e, H, g.
  /// Kinds override it to fuse the passes.
  virtual void UpdateCurrentMode(const Frame& current);

  /// Fills s_, e_, L_ = ½(L(I) + L*), H_ and g_ for the mean mode; the default computes s and L,
  /// averages L with L*, then e, H, g. Kinds override it to fuse the passes.
  virtual void UpdateMeanMode(const Frame& current);

  /// True when a fused update should skip writing L_; it must then call DeferredInteraction(frame).
  bool defers_interaction() const { return defer_interaction_; }

  /// Notes that L_ was left unwritten for `current`, for interaction() to compute.
  void DeferredInteraction(const Frame& current) {
    deferred_frame_ = current;
    interaction_deferred_ = true;
  }

  /// Called by SetDesired after s*, L* and H* are cached: kinds keep what else of the desired
  /// frame their fused updates need. The default keeps nothing.
  virtual void KeepDesired(const Frame& /*desired*/) {}

  int dimension_;
  InteractionMode mode_;
  bool has_desired_ = false;
  Eigen::VectorXd s_star_;    // N: s of the desired frame
  InteractionMatrix L_star_;  // N×6: L of the desired frame (desired and mean modes)
  Matrix6d H_star_;           // L*ᵀL* (desired mode)
  Eigen::VectorXd s_;         // N: s of the last Update
  Eigen::VectorXd e_;         // N: s − s*
  InteractionMatrix L_;       // N×6: L of the last Update (current and mean modes)
  Matrix6d H_;                // 6×6: LᵀL
  Vector6d g_;                // 6: Lᵀe

 private:
  // Computes the L_ that the last update deferred.
  void ComputeDeferredInteraction();

  bool defer_interaction_ = false;
  bool interaction_deferred_ = false;  // L_ is not the last update's yet
  Frame deferred_frame_;               // the frame of that update
};

}  // namespace pvsim::vision
