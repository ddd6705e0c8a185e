// AVX-512F versions of the vision kernels that are bound by arithmetic throughput (8 doubles per
// register, masked tails): vector_kernels.h's, instantiated here for eight lanes and compiled for
// that target only; vision/kernels.cc and the lifting stream call them when the CPU has it.
#include "vision/kernels.h"

#if defined(__x86_64__) || defined(__i386__)

#include <immintrin.h>

// As in kernels_avx2.cc: everything below is compiled for AVX-512F (with AVX2 + FMA) and nothing
// from a header is instantiated after this point.
#pragma GCC push_options
#pragma GCC target("avx512f,avx2,fma")

#include "vision/vector_kernels.h"

namespace pvsim::vision::kernels::avx512 {

namespace {

// The operations vector_kernels.h is written over, eight doubles a register.
struct Avx512Ops {
  using Vector = __m512d;
  using Mask = __mmask8;
  static constexpr int kLanes = 8;
  static constexpr bool kMaskedTail = true;
  static Vector Load(const double* p) { return _mm512_loadu_pd(p); }
  static void Store(double* p, Vector v) { _mm512_storeu_pd(p, v); }
  static Vector Splat(double x) { return _mm512_set1_pd(x); }
  static Vector Zero() { return _mm512_setzero_pd(); }
  static Vector Add(Vector a, Vector b) { return _mm512_add_pd(a, b); }
  static Vector Mul(Vector a, Vector b) { return _mm512_mul_pd(a, b); }
  static Vector MulAdd(Vector a, Vector b, Vector c) { return _mm512_fmadd_pd(a, b, c); }
  static Vector NegMulAdd(Vector a, Vector b, Vector c) { return _mm512_fnmadd_pd(a, b, c); }
  static Vector MulSub(Vector a, Vector b, Vector c) { return _mm512_fmsub_pd(a, b, c); }
  // ((v0 + v4) + (v2 + v6)) + ((v1 + v5) + (v3 + v7)), a fixed order so that sums are
  // reproducible (through memory: GCC 12's 256-bit extracts trip -Wuninitialized on their
  // undefined operand).
  static double Sum(Vector v) {
    alignas(64) double l[8];
    _mm512_store_pd(l, v);
    return ((l[0] + l[4]) + (l[2] + l[6])) + ((l[1] + l[5]) + (l[3] + l[7]));
  }
  static Vector ShiftIn(Vector previous, Vector current) {
    const __m512i shift = _mm512_set_epi64(14, 13, 12, 11, 10, 9, 8, 7);  // prev[7], cur[0..6]
    return _mm512_permutex2var_pd(previous, shift, current);
  }
  // Lanes [0, left) of eight.
  static Mask TailMask(int left) {
    return left >= 8 ? static_cast<Mask>(0xff) : static_cast<Mask>((1u << left) - 1u);
  }
  // Masked only in a loop's last, partial step: on AMD a masked store does not forward to a load
  // that follows it, and a full one is cheaper.
  static Vector LoadTail(Mask m, const double* p) {
    return m == 0xff ? _mm512_loadu_pd(p) : _mm512_maskz_loadu_pd(m, p);
  }
  static void StoreTail(double* p, Mask m, Vector v) {
    if (m == 0xff) {
      _mm512_storeu_pd(p, v);
    } else {
      _mm512_mask_storeu_pd(p, m, v);
    }
  }
};

}  // namespace

void LuminanceRowsPlanar(const double* ix, const double* iy, const double* x,
                         const double* inverse_depth, double c, double y, int n, double* out,
                         Eigen::Index plane) {
  wide::LuminanceRowsPlanar<Avx512Ops>(ix, iy, x, inverse_depth, c, y, n, out, plane);
}

void LiftColumnsSymmetricTwice(double* t0, const double* s0, const double* s1, double a0,
                               double* t1, const double* u0, const double* u1, double a1,
                               int width) {
  wide::LiftColumnsSymmetricTwice<Avx512Ops>(t0, s0, s1, a0, t1, u0, u1, a1, width);
}

void LiftRowSymmetricOddFirst(double a0, double a1, double* e, int ne, double* o, int no) {
  wide::LiftRowSymmetricOddFirst<Avx512Ops>(a0, a1, e, ne, o, no);
}

void AccumulatePlanes(const double* column0, Eigen::Index plane, const double* e, int n, double* H,
                      double* g) {
  // Two passes keep each within the 32 registers.
  wide::AccumulatePlanes<Avx512Ops, 0, 2, 6>(column0, plane, e, n, H, g);
}

}  // namespace pvsim::vision::kernels::avx512

#pragma GCC pop_options

#endif  // x86
