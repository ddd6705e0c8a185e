// LWT feature (LWT-PVS): weighted lifting-wavelet subbands of the image and their interaction
// matrix.
#pragma once

#include <vector>

#include "core/types.h"
#include "vision/feature.h"
#include "vision/lifting_transform.h"
#include "vision/luminance_feature.h"

namespace pvsim::vision {

/// One subband of the feature vector and its weight.
struct SubbandSelection {
  Subband subband;
  double weight = 1.0;
};

/// Options of the LWT feature.
struct LwtOptions {
  LuminanceOptions luminance;  // border, gradient filter, depth mode, Z*, interaction mode
  int levels = 2;              // J, 1–5
  LiftingFilter filter = LiftingFilter::kCdf53;
  std::vector<SubbandSelection>
      subbands;            // in feature order; empty: A_J, then H_j, V_j, D_j for j = J..1
  bool normalise = false;  // per subband z = (w − mean w)/std w
};

/// s = the chosen subbands of T(I) concatenated (each row-major, times its weight), where T is the
/// J-level lifting transform of the region of interest: the image minus the border, cropped to a
/// multiple of 2^J by dropping its last columns (right side) and last rows (bottom side). T is
/// linear, so L = T applied to each of the six columns of L_I (viewed as images of the region),
/// subband by subband: seven transforms per frame. With `normalise`, each subband is z = (w − μ)/σ
/// (population σ, floored at 1e-12) and L_z = (L_w − 1·mean_rows(L_w) − z·(zᵀL_w)/n)/σ
/// (docs/method.md#features), which cancels I → a·I + b, a > 0.
class LwtFeature : public Feature, private LiftingRowSink {
 public:
  /// Sizes the transform, the seven transform images and s, L.
  /// @throws InternalError for a subband outside the transform or a region too small for J levels.
  LwtFeature(const Intrinsics& intrinsics, const LwtOptions& options);

  const LwtOptions& options() const { return options_; }
  /// The region of interest that is transformed (after cropping to a multiple of 2^J).
  const PixelRegion& region() const { return rows_.region(); }
  /// The subbands in feature order, as used (AllSubbands when none were given).
  const std::vector<SubbandSelection>& subbands() const { return subbands_; }
  /// First row of subband i in s and L.
  Eigen::Index subband_offset(int i) const { return offsets_[i]; }

  void ComputeFeatures(const GrayImage& image, Eigen::Ref<Eigen::VectorXd> s) override;
  void ComputeInteraction(const Frame& frame, Eigen::Ref<InteractionMatrix> L) override;

 protected:
  void ComputeFeaturesAndInteraction(const Frame& frame, Eigen::Ref<Eigen::VectorXd> s,
                                     Eigen::Ref<InteractionMatrix> L) override;

  /// Without normalisation, one pass over the image rows: the image row and the six L_I rows of
  /// each image row go into a seven-plane LiftingStream, and every finished subband row gives its
  /// part of s, e and L and its H and g terms while it is in cache (no transformed image is
  /// stored). The same bits as ComputeFeaturesAndInteraction and ComputeNormalEquations up to the
  /// order of the sums in H and g. With normalisation, the general path of Feature.
  void UpdateCurrentMode(const Frame& current) override;

  /// Without normalisation and with constant depth, the same pass on the mean of the current and
  /// the desired gradient: T is linear and L_I linear in the gradient, so its L is ½(L + L*)
  /// (docs/method.md#features). Otherwise the general path of Feature.
  void UpdateMeanMode(const Frame& current) override;

  /// Keeps I*'s gradient for the fused mean mode.
  void KeepDesired(const Frame& desired) override;

 private:
  // True when the mean mode takes the fused pass.
  bool FusesMean() const;
  // The pass of UpdateCurrentMode, on the mean gradient when `mean`.
  void UpdateStreaming(const Frame& current, bool mean);
  // Transforms the region of `image` into image_coefficients_.
  void TransformImage(const GrayImage& image);
  // Transforms the six column images of L_I of `frame` into column_coefficients_.
  void TransformInteraction(const Frame& frame);
  // Writes the six L_I values of region row r of `frame` (of the mean gradient when `mean`), each
  // row in ForwardSplit's column order, to out[k·column_stride + i] for column k and sample i.
  void WriteSplitInteractionRow(const Frame& frame, int r, bool mean, double* out,
                                Eigen::Index column_stride);
  // Gathers the (unweighted, unnormalised) coefficients of image_coefficients_ into s.
  void GatherFeatures(Eigen::Ref<Eigen::VectorXd> s) const;
  // Gathers column_coefficients_ into L, times each subband's weight when `weighted`.
  void GatherInteraction(Eigen::Ref<InteractionMatrix> L, bool weighted) const;
  // Normalises (if asked) and weighs s, and L when `with_L`, in place, subband by subband.
  void NormaliseAndWeigh(Eigen::Ref<Eigen::VectorXd> s, Eigen::Ref<InteractionMatrix> L,
                         bool with_L) const;

  // LiftingRowSink: the subband rows of a finished row of the stream into s_, e_, L_ and the sums.
  void OnRow(int level, bool detail, int index, const double* row, int width,
             double scale) override;

  LwtOptions options_;
  Intrinsics intrinsics_;
  LuminanceInteraction rows_;
  LiftingTransform transform_;
  std::vector<SubbandSelection> subbands_;
  std::vector<SubbandBlock> blocks_;   // per subband: where it lies in the transformed region
  std::vector<Eigen::Index> offsets_;  // per subband + 1: first row in s and L
  Image image_coefficients_;           // region rows × cols: T(I)
  Image column_coefficients_;     // 6·rows × cols: T of column k of L_I in rows [k·rows, …)
  Eigen::VectorXd raw_features_;  // N: s of the frame in ComputeInteraction (normalised case)
  std::vector<int> split_row_;    // region rows: where each region row is stored for ForwardSplit
  std::vector<double> split_x_;   // region cols: normalised x in ForwardSplit's column order
  std::vector<double> split_ix_;  // region cols: Ix of the loaded row in that order
  std::vector<double> split_iy_;  // region cols: Iy of the loaded row in that order
  std::vector<double> split_inverse_depth_;  // region cols: 1/Z in that order (rendered depth)
  LiftingStream stream_;                     // seven planes: the image, then the six columns of L_I
  std::vector<std::vector<int>> row_subbands_;  // per level j and channel, 2(j−1) + detail: the
                                                // chosen subbands whose rows that channel gives
  std::vector<double> sums_;        // 27 per subband: Σcᵀc (upper, 21), Σcᵀe (6), unweighted
  std::vector<double> scaled_row_;  // 7·region cols: a stream row times its scale (cdf97)
};

}  // namespace pvsim::vision
