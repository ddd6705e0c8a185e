// Baseline kernels, the closed-form row moments of H and g, and the run-time choice of AVX2.
#include "vision/kernels.h"

#include "vision/simd.h"

namespace pvsim::vision {

namespace simd {

namespace {

Level Detect() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) {
    return __builtin_cpu_supports("avx512f") ? Level::kAvx512 : Level::kAvx2;
  }
#endif
  return Level::kBaseline;
}

Level& Active() {
  static Level level = DetectedLevel();
  return level;
}

}  // namespace

Level DetectedLevel() {
  static const Level level = Detect();
  return level;
}

Level ActiveLevel() { return Active(); }

void ForceLevel(Level level) {
  Active() = static_cast<int>(level) <= static_cast<int>(DetectedLevel()) ? level : DetectedLevel();
}

void ResetLevel() { Active() = DetectedLevel(); }

const char* LevelName(Level level) {
  switch (level) {
    case Level::kAvx512:
      return "avx512";
    case Level::kAvx2:
      return "avx2";
    case Level::kBaseline:
      break;
  }
  return "baseline";
}

}  // namespace simd

namespace kernels {

namespace {

bool UseAvx2() {
#if defined(__x86_64__) || defined(__i386__)
  return simd::ActiveLevel() != simd::Level::kBaseline;
#else
  return false;
#endif
}

bool UseAvx512() {
#if defined(__x86_64__) || defined(__i386__)
  return simd::ActiveLevel() == simd::Level::kAvx512;
#else
  return false;
#endif
}

// Index of H(j, k), j ≤ k, in the row-by-row upper triangle.
constexpr int Upper(int j, int k) { return j * 6 - j * (j - 1) / 2 + (k - j); }

}  // namespace

void Visp7GradientRow(const double* c, Eigen::Index stride, int n, double fx, double fy,
                      double* __restrict ix, double* __restrict iy) {
  if (UseAvx2()) {
    avx2::Visp7GradientRow(c, stride, n, fx, fy, ix, iy);
    return;
  }
  constexpr double k1 = 2047.0 / 8418.0, k2 = 913.0 / 8418.0, k3 = 112.0 / 8418.0;
  for (int i = 0; i < n; ++i) {
    ix[i] =
        fx * (k1 * (c[i + 1] - c[i - 1]) + k2 * (c[i + 2] - c[i - 2]) + k3 * (c[i + 3] - c[i - 3]));
    iy[i] =
        fy * (k1 * (c[i + stride] - c[i - stride]) + k2 * (c[i + 2 * stride] - c[i - 2 * stride]) +
              k3 * (c[i + 3 * stride] - c[i - 3 * stride]));
  }
}

void LuminanceRowMoments(const double* ix, const double* iy, const double* e,
                         const ColumnPowers& powers, int n, RowMoments* moments) {
  if (UseAvx2()) {
    avx2::LuminanceRowMoments(ix, iy, e, powers, n, moments);
    return;
  }
  RowMoments m{};
  for (int i = 0; i < n; ++i) {
    const double x = powers.x[i], x2 = powers.x2[i], x3 = powers.x3[i], x4 = powers.x4[i];
    const double p = ix[i] * ix[i], q = ix[i] * iy[i], r = iy[i] * iy[i];
    const double a = e[i] * ix[i], b = e[i] * iy[i];
    m.p[0] += p, m.p[1] += p * x, m.p[2] += p * x2, m.p[3] += p * x3, m.p[4] += p * x4;
    m.q[0] += q, m.q[1] += q * x, m.q[2] += q * x2, m.q[3] += q * x3;
    m.r[0] += r, m.r[1] += r * x, m.r[2] += r * x2;
    m.ex[0] += a, m.ex[1] += a * x, m.ex[2] += a * x2;
    m.ey[0] += b, m.ey[1] += b * x;
  }
  *moments = m;
}

void AddRowMoments(const RowMoments& m, double y, double c, double* H, double* g) {
  const double* P = m.p;
  const double* Q = m.q;
  const double* R = m.r;
  const double* E = m.ex;
  const double* F = m.ey;
  const double Y = 1.0 + y * y, yy = y * y, cc = c * c;
  // Each entry is Σ lⱼ·lₖ over the row with l = Ix·a(x) + Iy·b(x) (the L_I of
  // docs/method.md#features at fixed y, Z).
  H[Upper(0, 0)] += cc * P[0];
  H[Upper(0, 1)] += cc * Q[0];
  H[Upper(0, 2)] -= cc * (P[1] + y * Q[0]);
  H[Upper(0, 3)] -= c * (y * P[1] + Y * Q[0]);
  H[Upper(0, 4)] += c * (P[0] + P[2] + y * Q[1]);
  H[Upper(0, 5)] += c * (Q[1] - y * P[0]);
  H[Upper(1, 1)] += cc * R[0];
  H[Upper(1, 2)] -= cc * (Q[1] + y * R[0]);
  H[Upper(1, 3)] -= c * (y * Q[1] + Y * R[0]);
  H[Upper(1, 4)] += c * (Q[0] + Q[2] + y * R[1]);
  H[Upper(1, 5)] += c * (R[1] - y * Q[0]);
  H[Upper(2, 2)] += cc * (P[2] + 2.0 * y * Q[1] + yy * R[0]);
  H[Upper(2, 3)] += c * (y * P[2] + (Y + yy) * Q[1] + y * Y * R[0]);
  H[Upper(2, 4)] -= c * (P[1] + P[3] + y * Q[0] + 2.0 * y * Q[2] + yy * R[1]);
  H[Upper(2, 5)] -= c * (Q[2] - y * P[1] + y * R[1] - yy * Q[0]);
  H[Upper(3, 3)] += yy * P[2] + 2.0 * y * Y * Q[1] + Y * Y * R[0];
  H[Upper(3, 4)] -= y * (P[1] + P[3]) + yy * Q[2] + Y * (Q[0] + Q[2]) + y * Y * R[1];
  H[Upper(3, 5)] -= y * Q[2] - yy * P[1] + Y * R[1] - y * Y * Q[0];
  H[Upper(4, 4)] += P[0] + 2.0 * P[2] + P[4] + 2.0 * y * (Q[1] + Q[3]) + yy * R[2];
  H[Upper(4, 5)] += Q[1] + Q[3] - y * (P[0] + P[2]) + y * R[2] - yy * Q[1];
  H[Upper(5, 5)] += R[2] - 2.0 * y * Q[1] + yy * P[0];
  g[0] += c * E[0];
  g[1] += c * F[0];
  g[2] -= c * (E[1] + y * F[0]);
  g[3] -= y * E[1] + Y * F[0];
  g[4] += E[0] + E[2] + y * F[1];
  g[5] += F[1] - y * E[0];
}

void LuminanceRows(const double* ix, const double* iy, const double* x, const double* inverse_depth,
                   double c, double y, int n, double* out, Eigen::Index pixel_stride,
                   Eigen::Index column_stride) {
  if (UseAvx2()) {
    if (pixel_stride == 6 && column_stride == 1) {
      avx2::LuminanceRowsRowMajor(ix, iy, x, inverse_depth, c, y, n, out);
      return;
    }
    if (pixel_stride == 1) {
      if (UseAvx512()) {
        avx512::LuminanceRowsPlanar(ix, iy, x, inverse_depth, c, y, n, out, column_stride);
        return;
      }
      avx2::LuminanceRowsPlanar(ix, iy, x, inverse_depth, c, y, n, out, column_stride);
      return;
    }
  }
  const double Y = 1.0 + y * y;
  for (int i = 0; i < n; ++i) {
    const double ci = inverse_depth != nullptr ? inverse_depth[i] : c;
    const double Ix = ix[i], Iy = iy[i], xi = x[i], xy = xi * y;
    double* o = out + i * pixel_stride;
    o[0] = Ix * ci;
    o[column_stride] = Iy * ci;
    o[2 * column_stride] = -(xi * Ix + y * Iy) * ci;
    o[3 * column_stride] = -xy * Ix - Y * Iy;
    o[4 * column_stride] = (1.0 + xi * xi) * Ix + xy * Iy;
    o[5 * column_stride] = xi * Iy - y * Ix;
  }
}

void AccumulatePlanes(const double* column0, Eigen::Index plane, const double* e, int n, double* H,
                      double* g) {
  if (UseAvx512()) {
    avx512::AccumulatePlanes(column0, plane, e, n, H, g);
    return;
  }
  if (UseAvx2()) {
    avx2::AccumulatePlanes(column0, plane, e, n, H, g);
    return;
  }
  double h[21] = {}, b[6] = {};
  for (int i = 0; i < n; ++i) {
    double l[6];
    for (int k = 0; k < 6; ++k) l[k] = column0[k * plane + i];
    for (int j = 0; j < 6; ++j) {
      for (int k = j; k < 6; ++k) h[Upper(j, k)] += l[j] * l[k];
      b[j] += l[j] * e[i];
    }
  }
  for (int k = 0; k < 21; ++k) H[k] += h[k];
  for (int k = 0; k < 6; ++k) g[k] += b[k];
}

void GatherPlanes(const double* column0, Eigen::Index plane, int n, double weight, double* out) {
  if (UseAvx2()) {
    avx2::GatherPlanes(column0, plane, n, weight, out);
    return;
  }
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 6; ++k) out[6 * i + k] = weight * column0[k * plane + i];
  }
}

void Unpack(const double* H_upper, const double* g_values, Matrix6d* H, Vector6d* g) {
  if (H != nullptr) {
    for (int j = 0; j < 6; ++j) {
      for (int k = j; k < 6; ++k) (*H)(j, k) = (*H)(k, j) = H_upper[Upper(j, k)];
    }
  }
  if (g != nullptr) {
    for (int k = 0; k < 6; ++k) (*g)(k) = g_values[k];
  }
}

}  // namespace kernels

}  // namespace pvsim::vision
