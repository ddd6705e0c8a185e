// AVX2 + FMA versions of the vision kernels (4 doubles per register), compiled for that target
// only; vision/kernels.cc calls them when the CPU has both. The kernels that also run at AVX-512
// are vector_kernels.h's, instantiated here for four lanes; the others are AVX2's alone.
#include "vision/kernels.h"

#if defined(__x86_64__) || defined(__i386__)

#include <immintrin.h>

// Everything defined below is compiled for AVX2 + FMA; nothing from a header is instantiated after
// this point (vector_kernels.h includes none and keeps its instances in this file), so no inline
// function of the baseline build gets an AVX2 body by accident.
#pragma GCC push_options
#pragma GCC target("avx2,fma")

#include "vision/vector_kernels.h"

namespace pvsim::vision::kernels::avx2 {

namespace {

// The operations vector_kernels.h is written over, four doubles a register.
struct Avx2Ops {
  using Vector = __m256d;
  static constexpr int kLanes = 4;
  static constexpr bool kMaskedTail = false;
  static Vector Load(const double* p) { return _mm256_loadu_pd(p); }
  static void Store(double* p, Vector v) { _mm256_storeu_pd(p, v); }
  static Vector Splat(double x) { return _mm256_set1_pd(x); }
  static Vector Zero() { return _mm256_setzero_pd(); }
  static Vector Add(Vector a, Vector b) { return _mm256_add_pd(a, b); }
  static Vector Mul(Vector a, Vector b) { return _mm256_mul_pd(a, b); }
  static Vector MulAdd(Vector a, Vector b, Vector c) { return _mm256_fmadd_pd(a, b, c); }
  static Vector NegMulAdd(Vector a, Vector b, Vector c) { return _mm256_fnmadd_pd(a, b, c); }
  static Vector MulSub(Vector a, Vector b, Vector c) { return _mm256_fmsub_pd(a, b, c); }
  // (v0 + v2) + (v1 + v3), a fixed order so that sums are reproducible.
  static double Sum(Vector v) {
    const __m128d half = _mm_add_pd(_mm256_castpd256_pd128(v), _mm256_extractf128_pd(v, 1));
    return _mm_cvtsd_f64(_mm_add_sd(half, _mm_unpackhi_pd(half, half)));
  }
  static Vector ShiftIn(Vector previous, Vector current) {
    return _mm256_shuffle_pd(_mm256_permute2f128_pd(previous, current, 0x21), current, 0x5);
  }
};

inline __m256d Load(const double* p) { return Avx2Ops::Load(p); }
inline double Sum(__m256d v) { return Avx2Ops::Sum(v); }

// Stores four 6-vectors, given column-wise, as 24 consecutive doubles (four rows of 6).
inline void StoreRowMajor(const wide::Rows<Avx2Ops>& r, double* out) {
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
    StoreRowMajor(wide::BuildRows<Avx2Ops>(Load(ix + i), Load(iy + i), Load(x + i), ci, yv, neg_Y),
                  out + 6 * i);
  }
  for (int i = n4; i < n; ++i) {
    wide::BuildRow1(ix[i], iy[i], x[i], inverse_depth != nullptr ? inverse_depth[i] : c, y,
                    -(1.0 + y * y), out + 6 * i);
  }
}

void LuminanceRowsPlanar(const double* ix, const double* iy, const double* x,
                         const double* inverse_depth, double c, double y, int n, double* out,
                         Eigen::Index plane) {
  wide::LuminanceRowsPlanar<Avx2Ops>(ix, iy, x, inverse_depth, c, y, n, out, plane);
}

void AccumulatePlanes(const double* column0, Eigen::Index plane, const double* e, int n, double* H,
                      double* g) {
  // Three passes keep each under the 16 registers of AVX2.
  wide::AccumulatePlanes<Avx2Ops, 0, 1, 3, 6>(column0, plane, e, n, H, g);
}

void GatherPlanes(const double* column0, Eigen::Index plane, int n, double weight, double* out) {
  const int n4 = n & ~3;
  const __m256d w = _mm256_set1_pd(weight);
  for (int i = 0; i < n4; i += 4) {
    wide::Rows<Avx2Ops> r;
    for (int k = 0; k < 6; ++k) r.l[k] = _mm256_mul_pd(w, Load(column0 + k * plane + i));
    StoreRowMajor(r, out + 6 * i);
  }
  for (int i = n4; i < n; ++i) {
    for (int k = 0; k < 6; ++k) out[6 * i + k] = weight * column0[k * plane + i];
  }
}

void LiftRowSymmetricOddFirst(double a0, double a1, double* e, int ne, double* o, int no) {
  wide::LiftRowSymmetricOddFirst<Avx2Ops>(a0, a1, e, ne, o, no);
}

void LiftColumnsSymmetricTwice(double* t0, const double* s0, const double* s1, double a0,
                               double* t1, const double* u0, const double* u1, double a1,
                               int width) {
  wide::LiftColumnsSymmetricTwice<Avx2Ops>(t0, s0, s1, a0, t1, u0, u1, a1, width);
}

}  // namespace pvsim::vision::kernels::avx2

#pragma GCC pop_options

#endif  // x86
