// Image gradient filters of the luminance feature: ViSP's 7-tap derivative, central difference,
// Sobel.
#pragma once

#include "core/enum_names.h"
#include "core/types.h"

namespace pvsim::vision {

/// The derivative filters of docs/method.md#features.
enum class GradientFilter {
  kVisp7,  ///< (2047·(I₊₁−I₋₁) + 913·(I₊₂−I₋₂) + 112·(I₊₃−I₋₃))/8418, radius 3
  kCentral,  ///< (I₊₁ − I₋₁)/2, radius 1
  kSobel,    ///< 3×3 Sobel divided by 8 (unit gain on a ramp), radius 1
  /// Eighth-order central difference (4/5, −1/5, 4/105, −1/280 on I₊ₖ − I₋ₖ), radius 4: within
  /// 1 % of the true derivative up to 1.3 rad/px where ViSP's filter reads 40 % short, so the
  /// interaction matrix of the detail subbands is not underestimated.
  kCentral8,
};

}  // namespace pvsim::vision

/// The filters as specs name them (features.gradient).
template <>
struct pvsim::EnumNames<pvsim::vision::GradientFilter> {
  static constexpr std::array<const char*, 4> kNames = {"visp7", "central", "sobel", "central8"};
};

namespace pvsim::vision {

/// How many pixels each side of the centre the filter reads.
int GradientRadius(GradientFilter filter);

/// Writes ∂I/∂u and ∂I/∂v (gray levels per px) of `count` pixels of row v starting at column u0
/// into du[0..count) and dv[0..count); every pixel must be at least GradientRadius(filter) from the
/// border.
void ComputeGradientRow(const GrayImage& image, GradientFilter filter, int v, int u0, int count,
                        double* du, double* dv);

}  // namespace pvsim::vision
