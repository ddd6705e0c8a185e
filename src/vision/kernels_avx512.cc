// AVX-512F versions of the vision kernels that are bound by multiply-add throughput (8 doubles per
// register), compiled for that target only; vision/kernels.cc calls them when the CPU has it.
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
    const __mmask8 mask = n - i >= 8 ? 0xff : static_cast<__mmask8>((1u << (n - i)) - 1u);
    __m512d col[6];
#pragma GCC unroll 6
    for (int k = J0; k < 6; ++k) col[k] = _mm512_maskz_loadu_pd(mask, column0 + k * plane + i);
    const __m512d ev = _mm512_maskz_loadu_pd(mask, e + i);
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

void AccumulatePlanes(const double* column0, Eigen::Index plane, const double* e, int n, double* H,
                      double* g) {
  AccumulatePass<0, 2>(column0, plane, e, n, H, g);
  AccumulatePass<2, 6>(column0, plane, e, n, H, g);
}

}  // namespace pvsim::vision::kernels::avx512

#pragma GCC pop_options

#endif  // x86
