// Row-at-a-time derivative filters, written as plain loops over contiguous rows so they vectorise.
#include "vision/image_gradient.h"

#include "vision/simd.h"

namespace pvsim::vision {

int GradientRadius(GradientFilter filter) {
  switch (filter) {
    case GradientFilter::kVisp7:
      return 3;
    case GradientFilter::kCentral8:
      return 4;
    case GradientFilter::kCentral:
    case GradientFilter::kSobel:
      return 1;
  }
  return 1;
}

PVSIM_CLONES_AVX2 void ComputeGradientRow(const GrayImage& image, GradientFilter filter, int v,
                                          int u0, int count, double* __restrict du,
                                          double* __restrict dv) {
  const Eigen::Index stride = image.outerStride();
  const double* c = image.data() + v * stride + u0;  // the first pixel of the run
  switch (filter) {
    case GradientFilter::kCentral8: {
      constexpr double k1 = 4.0 / 5.0, k2 = -1.0 / 5.0, k3 = 4.0 / 105.0, k4 = -1.0 / 280.0;
      const double* up[4] = {c - stride, c - 2 * stride, c - 3 * stride, c - 4 * stride};
      const double* dn[4] = {c + stride, c + 2 * stride, c + 3 * stride, c + 4 * stride};
      for (int i = 0; i < count; ++i) {
        du[i] = k1 * (c[i + 1] - c[i - 1]) + k2 * (c[i + 2] - c[i - 2]) +
                k3 * (c[i + 3] - c[i - 3]) + k4 * (c[i + 4] - c[i - 4]);
        dv[i] = k1 * (dn[0][i] - up[0][i]) + k2 * (dn[1][i] - up[1][i]) +
                k3 * (dn[2][i] - up[2][i]) + k4 * (dn[3][i] - up[3][i]);
      }
      break;
    }
    case GradientFilter::kVisp7: {
      constexpr double k1 = 2047.0 / 8418.0, k2 = 913.0 / 8418.0, k3 = 112.0 / 8418.0;
      const double* up1 = c - stride;
      const double* up2 = c - 2 * stride;
      const double* up3 = c - 3 * stride;
      const double* dn1 = c + stride;
      const double* dn2 = c + 2 * stride;
      const double* dn3 = c + 3 * stride;
      for (int i = 0; i < count; ++i) {
        du[i] =
            k1 * (c[i + 1] - c[i - 1]) + k2 * (c[i + 2] - c[i - 2]) + k3 * (c[i + 3] - c[i - 3]);
        dv[i] = k1 * (dn1[i] - up1[i]) + k2 * (dn2[i] - up2[i]) + k3 * (dn3[i] - up3[i]);
      }
      break;
    }
    case GradientFilter::kCentral: {
      const double* up = c - stride;
      const double* dn = c + stride;
      for (int i = 0; i < count; ++i) {
        du[i] = 0.5 * (c[i + 1] - c[i - 1]);
        dv[i] = 0.5 * (dn[i] - up[i]);
      }
      break;
    }
    case GradientFilter::kSobel: {
      const double* up = c - stride;
      const double* dn = c + stride;
      for (int i = 0; i < count; ++i) {
        du[i] = 0.125 *
                ((up[i + 1] - up[i - 1]) + 2.0 * (c[i + 1] - c[i - 1]) + (dn[i + 1] - dn[i - 1]));
        dv[i] = 0.125 * ((dn[i - 1] - up[i - 1]) + 2.0 * (dn[i] - up[i]) + (dn[i + 1] - up[i + 1]));
      }
      break;
    }
  }
}

}  // namespace pvsim::vision
