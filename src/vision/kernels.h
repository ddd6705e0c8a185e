// The per-pixel kernels of the vision features (L_I rows, row moments, normal-equation sums,
// plane-to-row gathers), each with a baseline and an AVX2 + FMA version chosen by
// simd::ActiveLevel (and an AVX-512F one of the plane sums).
#pragma once

#include <Eigen/Core>

#include "core/types.h"

namespace pvsim::vision::kernels {

/// Sums over one image row of constant-depth pixels that give that row's H and g in closed form
/// (see AddRowMoments): with Ix, Iy the scaled gradient (gray levels), e the error (gray levels)
/// and x the normalised column coordinate, p[k] = Σ Ix²·xᵏ, q[k] = Σ Ix·Iy·xᵏ, r[k] = Σ Iy²·xᵏ,
/// ex[k] = Σ e·Ix·xᵏ, ey[k] = Σ e·Iy·xᵏ.
struct RowMoments {
  double p[5];
  double q[4];
  double r[3];
  double ex[3];
  double ey[2];
};

/// Per-column powers of the normalised coordinate x (each `n` doubles).
struct ColumnPowers {
  const double* x;
  const double* x2;
  const double* x3;
  const double* x4;
};

/// Writes Ix = fx·∂I/∂u and Iy = fy·∂I/∂v (gray levels) of n pixels with ViSP's 7-tap filter
/// (docs/method.md#features), the first centred at `first`, in an image of row stride `stride`
/// (doubles); every pixel must be at least 3 px from the border.
void Visp7GradientRow(const double* first, Eigen::Index stride, int n, double fx, double fy,
                      double* ix, double* iy);

/// Computes the moments of n pixels of one row from ix, iy, e (n each).
void LuminanceRowMoments(const double* ix, const double* iy, const double* e,
                         const ColumnPowers& powers, int n, RowMoments* moments);

/// Adds to H (upper triangle, 21 entries row by row) and g (6) the contribution of a row at
/// normalised y whose L_I rows all have inverse depth c (1/m): the moments are exact polynomials
/// of x, so H = Σ lᵢᵀlᵢ needs no L.
void AddRowMoments(const RowMoments& moments, double y, double c, double* H_upper, double* g);

/// Writes n rows of L_I (docs/method.md#features) at normalised y: entry (pixel i, column k) goes
/// to out[i·pixel_stride + k·column_stride]. inverse_depth (n values, 1/m) may be null: then every
/// pixel uses c. AVX2 is used for the row-major (6, 1) and planar (1, any) layouts.
void LuminanceRows(const double* ix, const double* iy, const double* x, const double* inverse_depth,
                   double c, double y, int n, double* out, Eigen::Index pixel_stride,
                   Eigen::Index column_stride);

/// Adds Σ cᵢᵀcᵢ to H (upper triangle, 21) and Σ cᵢᵀeᵢ to g (6), where cᵢ = (column0[i],
/// column0[plane + i], …, column0[5·plane + i]) are n rows stored as six planes.
void AccumulatePlanes(const double* column0, Eigen::Index plane, const double* e, int n,
                      double* H_upper, double* g);

/// Writes weight·cᵢ (cᵢ as in AccumulatePlanes) as n row-major rows of 6 to out.
void GatherPlanes(const double* column0, Eigen::Index plane, int n, double weight, double* out);

/// Fills the symmetric H from its upper triangle (21) and g from its 6 values.
void Unpack(const double* H_upper, const double* g_values, Matrix6d* H, Vector6d* g);

namespace avx2 {
// The AVX2 + FMA versions (kernels_avx2.cc); call only when simd::ActiveLevel() says so.
void Visp7GradientRow(const double* first, Eigen::Index stride, int n, double fx, double fy,
                      double* ix, double* iy);
void LuminanceRowMoments(const double* ix, const double* iy, const double* e,
                         const ColumnPowers& powers, int n, RowMoments* moments);
void LuminanceRowsRowMajor(const double* ix, const double* iy, const double* x,
                           const double* inverse_depth, double c, double y, int n, double* out);
void LuminanceRowsPlanar(const double* ix, const double* iy, const double* x,
                         const double* inverse_depth, double c, double y, int n, double* out,
                         Eigen::Index plane);
void AccumulatePlanes(const double* column0, Eigen::Index plane, const double* e, int n,
                      double* H_upper, double* g);
void GatherPlanes(const double* column0, Eigen::Index plane, int n, double weight, double* out);
// Both steps of a two-step lifting filter with symmetric weights whose first step is on the odd
// channel (cdf53): o[k] += a0·(e[k] + e[k+1]), then e[k] += a1·(o[k−1] + o[k]), mirrored at the
// ends, on one split row in one pass, each step one FMA (the same bits as LiftingTransform's
// multiply and add when a0 and a1 are powers of two).
void LiftRowSymmetricOddFirst(double a0, double a1, double* e, int ne, double* o, int no);
// t0 += a0·(s0 + s1), then t1 += a1·(u0 + u1), column by column over `width` samples (t1's sources
// may be t0, t1 may be one of t0's), each with one FMA.
void LiftColumnsSymmetricTwice(double* t0, const double* s0, const double* s1, double a0,
                               double* t1, const double* u0, const double* u1, double a1,
                               int width);
}  // namespace avx2

namespace avx512 {
// The AVX-512F versions (kernels_avx512.cc; vector_kernels.h's, as the AVX2 versions of the same
// four); call only when simd::ActiveLevel() is kAvx512. All but AccumulatePlanes give the AVX2
// versions' bits. (The 7-tap gradient and the gather stay on AVX2:
// 512-bit versions measured slower, from loads at ±1..3 px that split cache lines and from the
// permutes of an 8 × 6 transposition.)
void LuminanceRowsPlanar(const double* ix, const double* iy, const double* x,
                         const double* inverse_depth, double c, double y, int n, double* out,
                         Eigen::Index plane);
void AccumulatePlanes(const double* column0, Eigen::Index plane, const double* e, int n,
                      double* H_upper, double* g);
void LiftRowSymmetricOddFirst(double a0, double a1, double* e, int ne, double* o, int no);
void LiftColumnsSymmetricTwice(double* t0, const double* s0, const double* s1, double a0,
                               double* t1, const double* u0, const double* u1, double a1,
                               int width);
}  // namespace avx512

}  // namespace pvsim::vision::kernels
