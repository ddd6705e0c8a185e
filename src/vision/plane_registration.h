// PlaneRegistration: where the desired camera is, seen from the current one, from I and I* alone.
// A global search over the homographies a planar target induces, for a servo that starts beyond
// the basin of any descent on the image (a texture with no coarse structure: bricks, gravel, text).
#pragma once

#include <algorithm>
#include <memory>

#include <Eigen/Geometry>

#include "core/types.h"

namespace pvsim::vision {

/// The registration of one image I with I*.
struct PlaneRegistrationResult {
  /// c T c*: the desired camera's pose in the current camera's frame, so that a point X* of the
  /// desired frame is X = R X* + t here (t in m).
  Eigen::Isometry3d current_T_desired = Eigen::Isometry3d::Identity();
  /// Zero-mean normalised cross-correlation of I, warped onto I*'s pixels by the registered
  /// homography, with I* over the pixels both see (−1: no hypothesis overlapped enough).
  double correlation = -1.0;
  /// The share of I*'s pixels that the registered homography puts inside I.
  double overlap = 0.0;
  /// Register ran the tilt search (false: the refined start was confident, or Refine alone).
  bool searched = false;
};

/// I* is taken at the desired pose, where the target is the plane Z = Z* (the thesis's set-up, and
/// the constant depth of its interaction matrix), so a point of I* at normalised coordinates x̄*
/// is seen in I at x̄ ~ (R + t e₃ᵀ/Z*) x̄*: a homography with the pose's six parameters.
///
/// The search, on both images area-downsampled by DownsampleFactor, begins with the start itself:
/// the identity pose refined as in step 3. If that correlates confidently (kConfidentCorrelation
/// over kConfidentOverlap), the camera is already near its goal and the search ends there; else the
/// refined start stays a candidate beside the search's:
///   1. For every tilt of the optical axis on a grid (kTiltStepDeg apart, up to kMaxTiltDeg), I is
///      rotated back by that tilt (a pure rotation's homography K R K⁻¹ needs no depth). If the
///      tilt is right, what is left between I and I* is a rotation about the optical axis, a scale
///      and a shift: a similarity.
///   2. The similarity by Fourier–Mellin: the rotation and the scale from the phase correlation of
///      the log-polar magnitude spectra (which a shift does not change), then the shift from the
///      phase correlation of the images (both angles θ and θ + 180°, which the spectra cannot tell
///      apart). Each hypothesis is scored by the ZNCC of I warped onto I*.
///   3. The best kRefinedCandidates hypotheses are refined by Levenberg–Marquardt on the pose's six
///      parameters (the photometric error of I warped onto I*, with a gain and an offset of the
///      light fitted each iteration, on blurred images, coarse to fine), each from the hypothesis
///      and from its mirror (the plane tilted the other way about the line of sight, which a
///      narrow field of view hardly tells apart). The best ZNCC among those that see at least
///      kConfidentOverlap of I* wins (any that sees less only when none does).
///   4. When no refinement is confident, steps 1–3 once more on the finer pass: the tilts halfway
///      between the grid's (and the grid's own), each with the kFineShiftPeaks highest peaks of the
///      images' phase correlation, less the hypotheses step 1 had. A start tilted 35–46° that sees
///      little more than half of I* is missed by the grid (a tilt 3.5° off leaves a similarity that
///      phase correlation no longer finds), and on a repeated pattern the true shift can be a lower
///      peak. A search that the grid ends is the same as without this pass.
///   5. When none of those is confident either, steps 1–3 on the rotations pass: the grid's tilts,
///      each with the next kRotationPeaks − 1 peaks of the spectra's phase correlation (the
///      rotation and scale), each with the kFineShiftPeaks highest shift peaks. A target of a few
///      round details on a uniform field (sparse discs) has nearly round spectra whose highest
///      peak can be the wrong rotation. A search that the earlier passes end is the same as
///      without this pass.
/// On an I* of sparse detail (kSparseDetailShare) every pass runs, each refines its
/// kSparseRefinedCandidates best hypotheses, and the best of them all wins.
/// Phase correlation whitens the spectra and ZNCC ignores a gain and an offset, so the light's
/// level matters little; a light that changes the image locally lowers the correlation.
///
/// Register allocates (OpenCV's transforms): it is meant for a few calls an episode, not every
/// iteration.
class PlaneRegistration {
 public:
  /// The tilt grid: 177 tilts, each with two hypotheses (θ and θ + 180°). A tilt 3.5° off leaves a
  /// perspective distortion of about 1 px at the image's edge, which phase correlation tolerates
  /// when most of I* is in view; the finer pass halves the step.
  static constexpr double kTiltStepDeg = 7.0;
  static constexpr double kMaxTiltDeg = 52.0;
  static constexpr int kRefinedCandidates = 6;
  /// The finer pass's shifts a similarity: the phase correlation's highest peaks.
  static constexpr int kFineShiftPeaks = 3;
  /// The rotations pass's rotations and scales of a tilt: the spectra's phase correlation's highest
  /// peaks.
  static constexpr int kRotationPeaks = 4;
  /// A refined hypothesis (or the refined start) that correlates this well over this much of I*
  /// ends the search; one that sees less of I* ranks below every one that sees this much.
  static constexpr double kConfidentCorrelation = 0.95;
  static constexpr double kConfidentOverlap = 0.5;
  /// A hypothesis whose homography puts fewer of I*'s pixels inside I is not scored.
  static constexpr double kMinOverlap = 0.25;
  /// A target of sparse detail: the fewest of I*'s pixels that hold kDetailEnergy of its squared
  /// deviations from its mean are fewer than kSparseDetailShare of them (a few marks on a plain
  /// field; on the texture benchmark's images 1.2 % for sparse's discs, 19–57 % for the others,
  /// 9–41 % once the light is normalised). Over half of such an I*, a wrong pose that lays one of
  /// its few details on another correlates above kConfidentCorrelation as the true pose does, and
  /// the hypotheses' own ZNCC does not rank the true one among the first: its search refines the
  /// kSparseRefinedCandidates best of every pass and keeps the best, instead of ending at the first
  /// confident refinement; the overlap, weighted by kSparseOverlapWeight, counts in the ranking
  /// beside the ZNCC.
  static constexpr double kDetailEnergy = 0.8;
  static constexpr double kSparseDetailShare = 0.05;
  static constexpr int kSparseRefinedCandidates = 120;
  static constexpr double kSparseOverlapWeight = 0.01;

  /// The search's images are the camera's area-downsampled by this (2, or more for a camera wider
  /// than 512 px: the downsampled images' spectra are 256²), with their sides rounded down to even
  /// numbers (phase correlation's).
  static int DownsampleFactor(const Intrinsics& intrinsics) {
    const int side = std::max(intrinsics.width, intrinsics.height);
    return std::max(2, (side + 255) / 256);
  }
  /// The camera sizes the search works at: downsampled, each side at least 16 px (every camera of
  /// at least 32 px a side up to 512 px).
  static bool SupportedCamera(const Intrinsics& intrinsics) {
    return std::min(intrinsics.width, intrinsics.height) >= 16 * DownsampleFactor(intrinsics);
  }

  /// `intrinsics` of both images (SupportedCamera); `desired_depth` Z* (m). With `normalize_light` both images are
  /// divided by their local mean (a Gaussian of 8 px of the downsampled images: 16 px of a camera up
  /// to 512 px) first, so that a gain
  /// field of the light smooth at that scale, such as a spot's, cancels.
  PlaneRegistration(const Intrinsics& intrinsics, double desired_depth,
                    bool normalize_light = false);
  ~PlaneRegistration();
  PlaneRegistration(const PlaneRegistration&) = delete;
  PlaneRegistration& operator=(const PlaneRegistration&) = delete;

  /// I* (H×W gray levels): its spectra and blurs, kept for every later Register.
  void SetDesired(const GrayImage& desired);
  /// Whether the I* of SetDesired is of sparse detail (kSparseDetailShare).
  bool SparseDetail() const;
  /// The pose of I* seen from `current` (H×W gray levels).
  PlaneRegistrationResult Register(const GrayImage& current);
  /// Step 3 alone, from `guess` (c T c*): for a camera that moved to a registered pose, where what
  /// is left is small. About as costly as one hypothesis of the search.
  PlaneRegistrationResult Refine(const GrayImage& current, const Eigen::Isometry3d& guess);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pvsim::vision
