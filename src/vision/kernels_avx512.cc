// AVX-512F versions of the vision kernels that are bound by arithmetic throughput (8 doubles per
// register, masked tails), compiled for that target only; vision/kernels.cc and the lifting stream
// call them when the CPU has it.
#include "vision/kernels.h"

#if defined(__x86_64__) || defined(__i386__)

#include <immintrin.h>

// As in kernels_avx2.cc: everything below is compiled for AVX-512F (with AVX2 + FMA) and nothing
// from a header is instantiated after this point.
#pragma GCC push_options
#pragma GCC target("avx512f,avx2,fma")

namespace pvsim::vision::kernels::avx512 {

namespace {

constexpr int Upper(int j, int k) { return j * 6 - j * (j - 1) / 2 + (k - j); }

// ((v0 + v4) + (v2 + v6)) + ((v1 + v5) + (v3 + v7)), a fixed order so that sums are reproducible
// (through memory: GCC 12's 256-bit extracts trip -Wuninitialized on their undefined operand).
inline double Sum(__m512d v) {
  alignas(64) double l[8];
  _mm512_store_pd(l, v);
  return ((l[0] + l[4]) + (l[2] + l[6])) + ((l[1] + l[5]) + (l[3] + l[7]));
}

// Lanes [0, left) of eight.
inline __mmask8 TailMask(int left) {
  return left >= 8 ? static_cast<__mmask8>(0xff) : static_cast<__mmask8>((1u << left) - 1u);
}

// Loads and stores of eight lanes that are masked only in a loop's last, partial step: on AMD a
// masked store does not forward to a load that follows it, and a full one is cheaper.
inline __m512d LoadTail(__mmask8 m, const double* p) {
  return m == 0xff ? _mm512_loadu_pd(p) : _mm512_maskz_loadu_pd(m, p);
}

inline void StoreTail(double* p, __mmask8 m, __m512d v) {
  if (m == 0xff) {
    _mm512_storeu_pd(p, v);
  } else {
    _mm512_mask_storeu_pd(p, m, v);
  }
}

// Sums of rows j in [J0, J1) of H and g over n plane rows, eight at a time; the last n mod 8 are
// loaded with the other lanes zero, which add nothing. Two passes keep each within the 32
// registers.
template <int J0, int J1>
void AccumulatePass(const double* column0, Eigen::Index plane, const double* e, int n, double* H,
                    double* g) {
  __m512d acc[21];
  __m512d acc_g[6];
#pragma GCC unroll 21
  for (int k = 0; k < 21; ++k) acc[k] = _mm512_setzero_pd();
#pragma GCC unroll 6
  for (int k = 0; k < 6; ++k) acc_g[k] = _mm512_setzero_pd();
  for (int i = 0; i < n; i += 8) {
    const __mmask8 mask = TailMask(n - i);
    __m512d col[6];
#pragma GCC unroll 6
    for (int k = J0; k < 6; ++k) col[k] = LoadTail(mask, column0 + k * plane + i);
    const __m512d ev = LoadTail(mask, e + i);
#pragma GCC unroll 6
    for (int j = J0; j < J1; ++j) {
#pragma GCC unroll 6
      for (int k = j; k < 6; ++k)
        acc[Upper(j, k)] = _mm512_fmadd_pd(col[j], col[k], acc[Upper(j, k)]);
      acc_g[j] = _mm512_fmadd_pd(col[j], ev, acc_g[j]);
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

void LuminanceRowsPlanar(const double* ix, const double* iy, const double* x,
                         const double* inverse_depth, double c, double y, int n, double* out,
                         Eigen::Index plane) {
  // kernels_avx2.cc's BuildRows4, eight pixels at a time: the same bits.
  const __m512d yv = _mm512_set1_pd(y), neg_Y = _mm512_set1_pd(-(1.0 + y * y));
  const __m512d cv = _mm512_set1_pd(c), one = _mm512_set1_pd(1.0);
  for (int i = 0; i < n; i += 8) {
    const __mmask8 m = TailMask(n - i);
    const __m512d Ix = LoadTail(m, ix + i), Iy = LoadTail(m, iy + i);
    const __m512d xv = LoadTail(m, x + i);
    const __m512d ci = inverse_depth != nullptr ? LoadTail(m, inverse_depth + i) : cv;
    const __m512d xy = _mm512_mul_pd(xv, yv);
    StoreTail(out + i, m, _mm512_mul_pd(Ix, ci));
    StoreTail(out + plane + i, m, _mm512_mul_pd(Iy, ci));
    StoreTail(
        out + 2 * plane + i, m,
        _mm512_fnmadd_pd(_mm512_fmadd_pd(xv, Ix, _mm512_mul_pd(yv, Iy)), ci, _mm512_setzero_pd()));
    StoreTail(out + 3 * plane + i, m, _mm512_fnmadd_pd(xy, Ix, _mm512_mul_pd(neg_Y, Iy)));
    StoreTail(out + 4 * plane + i, m,
              _mm512_fmadd_pd(_mm512_fmadd_pd(xv, xv, one), Ix, _mm512_mul_pd(xy, Iy)));
    StoreTail(out + 5 * plane + i, m, _mm512_fmsub_pd(xv, Iy, _mm512_mul_pd(yv, Ix)));
  }
}

void LiftColumnsSymmetricTwice(double* t0, const double* s0, const double* s1, double a0,
                               double* t1, const double* u0, const double* u1, double a1,
                               int width) {
  // kernels_avx2.cc's operations, eight columns at a time: the same bits. Only the tail is masked:
  // t1's sources may be t0, and a masked store does not forward to the load that follows.
  const __m512d A0 = _mm512_set1_pd(a0), A1 = _mm512_set1_pd(a1);
  int c = 0;
  for (; c + 8 <= width; c += 8) {
    _mm512_storeu_pd(
        t0 + c, _mm512_fmadd_pd(A0, _mm512_add_pd(_mm512_loadu_pd(s0 + c), _mm512_loadu_pd(s1 + c)),
                                _mm512_loadu_pd(t0 + c)));
    _mm512_storeu_pd(
        t1 + c, _mm512_fmadd_pd(A1, _mm512_add_pd(_mm512_loadu_pd(u0 + c), _mm512_loadu_pd(u1 + c)),
                                _mm512_loadu_pd(t1 + c)));
  }
  for (; c < width; ++c) {
    t0[c] = __builtin_fma(a0, s0[c] + s1[c], t0[c]);
    t1[c] = __builtin_fma(a1, u0[c] + u1[c], t1[c]);
  }
}

void LiftRowSymmetricOddFirst(double a0, double a1, double* e, int ne, double* o, int no) {
  // kernels_avx2.cc's operations, eight samples at a time: the same bits.
  const int k_max = no < ne - 1 ? no : ne - 1;  // o[k] with both even neighbours inside
  const double a1_twice = a1 + a1;
  int k = 0;
  if (k_max > 0) {
    o[0] = __builtin_fma(a0, e[0] + e[1], o[0]);
    e[0] = __builtin_fma(a1_twice, o[0], e[0]);
    k = 1;
    const __m512d A0 = _mm512_set1_pd(a0), A1 = _mm512_set1_pd(a1);
    const __m512i shift = _mm512_set_epi64(14, 13, 12, 11, 10, 9, 8, 7);  // prev[7], cur[0..6]
    __m512d previous = _mm512_set1_pd(o[0]);                              // lane 7: o[k − 1]
    for (; k + 8 <= k_max; k += 8) {
      const __m512d ev = _mm512_loadu_pd(e + k);
      const __m512d ov = _mm512_fmadd_pd(A0, _mm512_add_pd(ev, _mm512_loadu_pd(e + k + 1)),
                                         _mm512_loadu_pd(o + k));
      _mm512_storeu_pd(o + k, ov);
      const __m512d shifted = _mm512_permutex2var_pd(previous, shift, ov);
      _mm512_storeu_pd(e + k, _mm512_fmadd_pd(A1, _mm512_add_pd(shifted, ov), ev));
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

void AccumulatePlanes(const double* column0, Eigen::Index plane, const double* e, int n, double* H,
                      double* g) {
  AccumulatePass<0, 2>(column0, plane, e, n, H, g);
  AccumulatePass<2, 6>(column0, plane, e, n, H, g);
}

}  // namespace pvsim::vision::kernels::avx512

#pragma GCC pop_options

#endif  // x86
