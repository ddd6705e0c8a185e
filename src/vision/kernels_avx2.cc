// AVX2 + FMA versions of the vision kernels (4 doubles per register), compiled for that target
// only; vision/kernels.cc calls them when the CPU has both.
#include "vision/kernels.h"

#if defined(__x86_64__) || defined(__i386__)

#include <immintrin.h>

// Everything defined below is compiled for AVX2 + FMA; nothing from a header is instantiated after
// this point, so no inline function of the baseline build gets an AVX2 body by accident.
#pragma GCC push_options
#pragma GCC target("avx2,fma")

namespace pvsim::vision::kernels::avx2 {

namespace {

constexpr int Upper(int j, int k) { return j * 6 - j * (j - 1) / 2 + (k - j); }

inline __m256d Load(const double* p) { return _mm256_loadu_pd(p); }

// (v0 + v2) + (v1 + v3), a fixed order so that sums are reproducible.
inline double Sum(__m256d v) {
  const __m128d half = _mm_add_pd(_mm256_castpd256_pd128(v), _mm256_extractf128_pd(v, 1));
  return _mm_cvtsd_f64(_mm_add_sd(half, _mm_unpackhi_pd(half, half)));
}

// The six L_I columns of four pixels (docs/method.md#features), shared by the row-major and planar
// writers so that both give the same bits.
struct Rows4 {
  __m256d l[6];
};

inline Rows4 BuildRows4(__m256d Ix, __m256d Iy, __m256d x, __m256d c, __m256d y, __m256d neg_Y) {
  const __m256d one = _mm256_set1_pd(1.0);
  const __m256d xy = _mm256_mul_pd(x, y);
  Rows4 r;
  r.l[0] = _mm256_mul_pd(Ix, c);
  r.l[1] = _mm256_mul_pd(Iy, c);
  r.l[2] = _mm256_fnmadd_pd(_mm256_fmadd_pd(x, Ix, _mm256_mul_pd(y, Iy)), c, _mm256_setzero_pd());
  r.l[3] = _mm256_fnmadd_pd(xy, Ix, _mm256_mul_pd(neg_Y, Iy));
  r.l[4] = _mm256_fmadd_pd(_mm256_fmadd_pd(x, x, one), Ix, _mm256_mul_pd(xy, Iy));
  r.l[5] = _mm256_fmsub_pd(x, Iy, _mm256_mul_pd(y, Ix));
  return r;
}

// Stores four 6-vectors, given column-wise, as 24 consecutive doubles (four rows of 6).
inline void StoreRowMajor(const Rows4& r, double* out) {
  const __m256d a_lo = _mm256_unpacklo_pd(r.l[0], r.l[1]);  // p0l0 p0l1 p2l0 p2l1
  const __m256d a_hi = _mm256_unpackhi_pd(r.l[0], r.l[1]);  // p1l0 p1l1 p3l0 p3l1
  const __m256d b_lo = _mm256_unpacklo_pd(r.l[2], r.l[3]);
  const __m256d b_hi = _mm256_unpackhi_pd(r.l[2], r.l[3]);
  const __m256d c_lo = _mm256_unpacklo_pd(r.l[4], r.l[5]);
  const __m256d c_hi = _mm256_unpackhi_pd(r.l[4], r.l[5]);
  _mm256_storeu_pd(out + 0, _mm256_permute2f128_pd(a_lo, b_lo, 0x20));
  _mm256_storeu_pd(out + 4, _mm256_permute2f128_pd(c_lo, a_hi, 0x20));
  _mm256_storeu_pd(out + 8, _mm256_permute2f128_pd(b_hi, c_hi, 0x20));
  _mm256_storeu_pd(out + 12, _mm256_permute2f128_pd(a_lo, b_lo, 0x31));
  _mm256_storeu_pd(out + 16, _mm256_permute2f128_pd(c_lo, a_hi, 0x31));
  _mm256_storeu_pd(out + 20, _mm256_permute2f128_pd(b_hi, c_hi, 0x31));
}

// The scalar form of BuildRows4 for the last n mod 4 pixels, with the same roundings.
inline void BuildRow1(double Ix, double Iy, double x, double c, double y, double neg_Y, double* l) {
  const double xy = x * y;
  l[0] = Ix * c;
  l[1] = Iy * c;
  l[2] = -(__builtin_fma(x, Ix, y * Iy) * c);
  l[3] = __builtin_fma(-xy, Ix, neg_Y * Iy);
  l[4] = __builtin_fma(__builtin_fma(x, x, 1.0), Ix, xy * Iy);
  l[5] = __builtin_fma(x, Iy, -(y * Ix));
}

// Sums of rows j ∈ [J0, J1) of H and g over n/4·4 plane rows; three passes keep each under the 16
// registers of AVX2.
template <int J0, int J1>
void AccumulatePass(const double* column0, Eigen::Index plane, const double* e, int n4, double* H,
                    double* g) {
  __m256d acc[21];
  __m256d acc_g[6];
#pragma GCC unroll 21
  for (int k = 0; k < 21; ++k) acc[k] = _mm256_setzero_pd();
#pragma GCC unroll 6
  for (int k = 0; k < 6; ++k) acc_g[k] = _mm256_setzero_pd();
  for (int i = 0; i < n4; i += 4) {
    __m256d col[6];
#pragma GCC unroll 6
    for (int k = J0; k < 6; ++k) col[k] = Load(column0 + k * plane + i);
    const __m256d ev = Load(e + i);
#pragma GCC unroll 6
    for (int j = J0; j < J1; ++j) {
#pragma GCC unroll 6
      for (int k = j; k < 6; ++k)
        acc[Upper(j, k)] = _mm256_fmadd_pd(col[j], col[k], acc[Upper(j, k)]);
      acc_g[j] = _mm256_fmadd_pd(col[j], ev, acc_g[j]);
    }
  }
#pragma GCC unroll 6
  for (int j = J0; j < J1; ++j) {
#pragma GCC unroll 6
    for (int k = j; k < 6; ++k) H[Upper(j, k)] += Sum(acc[Upper(j, k)]);
    g[j] += Sum(acc_g[j]);
  }
}

}  // namespace

void Visp7GradientRow(const double* c, Eigen::Index stride, int n, double fx, double fy, double* ix,
                      double* iy) {
  constexpr double k1 = 2047.0 / 8418.0, k2 = 913.0 / 8418.0, k3 = 112.0 / 8418.0;
  const __m256d K1 = _mm256_set1_pd(k1), K2 = _mm256_set1_pd(k2), K3 = _mm256_set1_pd(k3);
  const __m256d FX = _mm256_set1_pd(fx), FY = _mm256_set1_pd(fy);
  const int n4 = n & ~3;
  for (int i = 0; i < n4; i += 4) {
    const double* p = c + i;
    __m256d du = _mm256_mul_pd(K1, _mm256_sub_pd(Load(p + 1), Load(p - 1)));
    du = _mm256_fmadd_pd(K2, _mm256_sub_pd(Load(p + 2), Load(p - 2)), du);
    du = _mm256_fmadd_pd(K3, _mm256_sub_pd(Load(p + 3), Load(p - 3)), du);
    __m256d dv = _mm256_mul_pd(K1, _mm256_sub_pd(Load(p + stride), Load(p - stride)));
    dv = _mm256_fmadd_pd(K2, _mm256_sub_pd(Load(p + 2 * stride), Load(p - 2 * stride)), dv);
    dv = _mm256_fmadd_pd(K3, _mm256_sub_pd(Load(p + 3 * stride), Load(p - 3 * stride)), dv);
    _mm256_storeu_pd(ix + i, _mm256_mul_pd(FX, du));
    _mm256_storeu_pd(iy + i, _mm256_mul_pd(FY, dv));
  }
  for (int i = n4; i < n; ++i) {
    const double* p = c + i;
    double du = k1 * (p[1] - p[-1]);
    du = __builtin_fma(k2, p[2] - p[-2], du);
    du = __builtin_fma(k3, p[3] - p[-3], du);
    double dv = k1 * (p[stride] - p[-stride]);
    dv = __builtin_fma(k2, p[2 * stride] - p[-2 * stride], dv);
    dv = __builtin_fma(k3, p[3 * stride] - p[-3 * stride], dv);
    ix[i] = fx * du;
    iy[i] = fy * dv;
  }
}

void LuminanceRowMoments(const double* ix, const double* iy, const double* e,
                         const ColumnPowers& powers, int n, RowMoments* moments) {
  const int n4 = n & ~3;
  RowMoments m{};
  {
    __m256d P0 = _mm256_setzero_pd(), P1 = P0, P2 = P0, P3 = P0, P4 = P0;
    __m256d Q0 = P0, Q1 = P0, Q2 = P0, Q3 = P0;
    for (int i = 0; i < n4; i += 4) {
      const __m256d a = Load(ix + i), b = Load(iy + i);
      const __m256d x = Load(powers.x + i), x2 = Load(powers.x2 + i);
      const __m256d x3 = Load(powers.x3 + i), x4 = Load(powers.x4 + i);
      const __m256d p = _mm256_mul_pd(a, a), q = _mm256_mul_pd(a, b);
      P0 = _mm256_add_pd(P0, p);
      P1 = _mm256_fmadd_pd(p, x, P1);
      P2 = _mm256_fmadd_pd(p, x2, P2);
      P3 = _mm256_fmadd_pd(p, x3, P3);
      P4 = _mm256_fmadd_pd(p, x4, P4);
      Q0 = _mm256_add_pd(Q0, q);
      Q1 = _mm256_fmadd_pd(q, x, Q1);
      Q2 = _mm256_fmadd_pd(q, x2, Q2);
      Q3 = _mm256_fmadd_pd(q, x3, Q3);
    }
    m.p[0] = Sum(P0), m.p[1] = Sum(P1), m.p[2] = Sum(P2), m.p[3] = Sum(P3), m.p[4] = Sum(P4);
    m.q[0] = Sum(Q0), m.q[1] = Sum(Q1), m.q[2] = Sum(Q2), m.q[3] = Sum(Q3);
  }
  {
    __m256d R0 = _mm256_setzero_pd(), R1 = R0, R2 = R0, E0 = R0, E1 = R0, E2 = R0, F0 = R0, F1 = R0;
    for (int i = 0; i < n4; i += 4) {
      const __m256d a = Load(ix + i), b = Load(iy + i), ev = Load(e + i);
      const __m256d x = Load(powers.x + i), x2 = Load(powers.x2 + i);
      const __m256d r = _mm256_mul_pd(b, b), ea = _mm256_mul_pd(ev, a), eb = _mm256_mul_pd(ev, b);
      R0 = _mm256_add_pd(R0, r);
      R1 = _mm256_fmadd_pd(r, x, R1);
      R2 = _mm256_fmadd_pd(r, x2, R2);
      E0 = _mm256_add_pd(E0, ea);
      E1 = _mm256_fmadd_pd(ea, x, E1);
      E2 = _mm256_fmadd_pd(ea, x2, E2);
      F0 = _mm256_add_pd(F0, eb);
      F1 = _mm256_fmadd_pd(eb, x, F1);
    }
    m.r[0] = Sum(R0), m.r[1] = Sum(R1), m.r[2] = Sum(R2);
    m.ex[0] = Sum(E0), m.ex[1] = Sum(E1), m.ex[2] = Sum(E2);
    m.ey[0] = Sum(F0), m.ey[1] = Sum(F1);
  }
  for (int i = n4; i < n; ++i) {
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

void LuminanceRowsRowMajor(const double* ix, const double* iy, const double* x,
                           const double* inverse_depth, double c, double y, int n, double* out) {
  const int n4 = n & ~3;
  const __m256d yv = _mm256_set1_pd(y), neg_Y = _mm256_set1_pd(-(1.0 + y * y));
  const __m256d cv = _mm256_set1_pd(c);
  for (int i = 0; i < n4; i += 4) {
    const __m256d ci = inverse_depth != nullptr ? Load(inverse_depth + i) : cv;
    StoreRowMajor(BuildRows4(Load(ix + i), Load(iy + i), Load(x + i), ci, yv, neg_Y), out + 6 * i);
  }
  for (int i = n4; i < n; ++i) {
    BuildRow1(ix[i], iy[i], x[i], inverse_depth != nullptr ? inverse_depth[i] : c, y,
              -(1.0 + y * y), out + 6 * i);
  }
}

void LuminanceRowsPlanar(const double* ix, const double* iy, const double* x,
                         const double* inverse_depth, double c, double y, int n, double* out,
                         Eigen::Index plane) {
  const int n4 = n & ~3;
  const __m256d yv = _mm256_set1_pd(y), neg_Y = _mm256_set1_pd(-(1.0 + y * y));
  const __m256d cv = _mm256_set1_pd(c);
  for (int i = 0; i < n4; i += 4) {
    const __m256d ci = inverse_depth != nullptr ? Load(inverse_depth + i) : cv;
    const Rows4 r = BuildRows4(Load(ix + i), Load(iy + i), Load(x + i), ci, yv, neg_Y);
    for (int k = 0; k < 6; ++k) _mm256_storeu_pd(out + k * plane + i, r.l[k]);
  }
  for (int i = n4; i < n; ++i) {
    double l[6];
    BuildRow1(ix[i], iy[i], x[i], inverse_depth != nullptr ? inverse_depth[i] : c, y,
              -(1.0 + y * y), l);
    for (int k = 0; k < 6; ++k) out[k * plane + i] = l[k];
  }
}

void AccumulatePlanes(const double* column0, Eigen::Index plane, const double* e, int n, double* H,
                      double* g) {
  const int n4 = n & ~3;
  AccumulatePass<0, 1>(column0, plane, e, n4, H, g);
  AccumulatePass<1, 3>(column0, plane, e, n4, H, g);
  AccumulatePass<3, 6>(column0, plane, e, n4, H, g);
  for (int i = n4; i < n; ++i) {
    double l[6];
    for (int k = 0; k < 6; ++k) l[k] = column0[k * plane + i];
    for (int j = 0; j < 6; ++j) {
      for (int k = j; k < 6; ++k) H[Upper(j, k)] += l[j] * l[k];
      g[j] += l[j] * e[i];
    }
  }
}

void GatherPlanes(const double* column0, Eigen::Index plane, int n, double weight, double* out) {
  const int n4 = n & ~3;
  const __m256d w = _mm256_set1_pd(weight);
  for (int i = 0; i < n4; i += 4) {
    Rows4 r;
    for (int k = 0; k < 6; ++k) r.l[k] = _mm256_mul_pd(w, Load(column0 + k * plane + i));
    StoreRowMajor(r, out + 6 * i);
  }
  for (int i = n4; i < n; ++i) {
    for (int k = 0; k < 6; ++k) out[6 * i + k] = weight * column0[k * plane + i];
  }
}

void LiftRowSymmetricOddFirst(double a0, double a1, double* e, int ne, double* o, int no) {
  const int k_max = no < ne - 1 ? no : ne - 1;  // o[k] with both even neighbours inside
  const double a1_twice = a1 + a1;
  int k = 0;
  if (k_max > 0) {
    o[0] = __builtin_fma(a0, e[0] + e[1], o[0]);
    e[0] = __builtin_fma(a1_twice, o[0], e[0]);
    k = 1;
    const __m256d A0 = _mm256_set1_pd(a0), A1 = _mm256_set1_pd(a1);
    __m256d previous = _mm256_set1_pd(o[0]);  // lane 3: o[k − 1]
    for (; k + 4 <= k_max; k += 4) {
      const __m256d ev = Load(e + k);
      const __m256d ov = _mm256_fmadd_pd(A0, _mm256_add_pd(ev, Load(e + k + 1)), Load(o + k));
      _mm256_storeu_pd(o + k, ov);
      // (o[k−1], o[k], o[k+1], o[k+2]) from the previous vector's last lane and this one.
      const __m256d shifted =
          _mm256_shuffle_pd(_mm256_permute2f128_pd(previous, ov, 0x21), ov, 0x5);
      _mm256_storeu_pd(e + k, _mm256_fmadd_pd(A1, _mm256_add_pd(shifted, ov), ev));
      previous = ov;
    }
  }
  for (; k < ne; ++k) {
    if (k < no) {
      o[k] = k < k_max ? __builtin_fma(a0, e[k] + e[k + 1], o[k])
                       : __builtin_fma(a0 + a0, e[ne - 1], o[k]);
    }
    if (k == 0) {
      e[0] = __builtin_fma(a1_twice, o[0], e[0]);
    } else if (k < ne && k < no) {
      e[k] = __builtin_fma(a1, o[k - 1] + o[k], e[k]);
    } else {
      e[k] = __builtin_fma(a1_twice, o[no - 1], e[k]);
    }
  }
}

void LiftColumnsSymmetricTwice(double* t0, const double* s0, const double* s1, double a0,
                               double* t1, const double* u0, const double* u1, double a1,
                               int width) {
  const __m256d A0 = _mm256_set1_pd(a0), A1 = _mm256_set1_pd(a1);
  int c = 0;
  for (; c + 4 <= width; c += 4) {
    _mm256_storeu_pd(t0 + c,
                     _mm256_fmadd_pd(A0, _mm256_add_pd(Load(s0 + c), Load(s1 + c)), Load(t0 + c)));
    _mm256_storeu_pd(t1 + c,
                     _mm256_fmadd_pd(A1, _mm256_add_pd(Load(u0 + c), Load(u1 + c)), Load(t1 + c)));
  }
  for (; c < width; ++c) {
    t0[c] = __builtin_fma(a0, s0[c] + s1[c], t0[c]);
    t1[c] = __builtin_fma(a1, u0[c] + u1[c], t1[c]);
  }
}

}  // namespace pvsim::vision::kernels::avx2

#pragma GCC pop_options

#endif  // x86
