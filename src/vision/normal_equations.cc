// Normal equations H = LᵀL, g = Lᵀe by two-lane products of row pairs (21 unique entries of H).
#include "vision/normal_equations.h"

#include "core/errors.h"
#include "vision/simd.h"

namespace pvsim::vision {

using simd::Double2;
using simd::Load;
using simd::Store;
using simd::Swap;

void NormalEquationsAccumulator::Reset() {
  for (double& h : h_) h = 0.0;
  for (double& g : g_) g = 0.0;
}

// With l01 = (L0, L1), l23, l45 and their swaps s10, s32, s54, the twelve products below hold all
// 21 unique entries of H (three of them twice):
//   0 l01·l01 (H00 H11)  1 l01·s10 (H01 H10)  2 l01·l23 (H02 H13)  3 l01·s32 (H03 H12)
//   4 l01·l45 (H04 H15)  5 l01·s54 (H05 H14)  6 l23·l23 (H22 H33)  7 l23·s32 (H23 H32)
//   8 l23·l45 (H24 H35)  9 l23·s54 (H25 H34) 10 l45·l45 (H44 H55) 11 l45·s54 (H45 H54)
void NormalEquationsAccumulator::AddHessianRows(const double* L_rows, Eigen::Index count) {
  Double2 a0 = Load(h_ + 0), a1 = Load(h_ + 2), a2 = Load(h_ + 4), a3 = Load(h_ + 6);
  Double2 a4 = Load(h_ + 8), a5 = Load(h_ + 10), a6 = Load(h_ + 12), a7 = Load(h_ + 14);
  Double2 a8 = Load(h_ + 16), a9 = Load(h_ + 18), a10 = Load(h_ + 20), a11 = Load(h_ + 22);
  for (Eigen::Index i = 0; i < count; ++i) {
    const double* row = L_rows + 6 * i;
    const Double2 l01 = Load(row), l23 = Load(row + 2), l45 = Load(row + 4);
    const Double2 s10 = Swap(l01), s32 = Swap(l23), s54 = Swap(l45);
    a0 += l01 * l01;
    a1 += l01 * s10;
    a2 += l01 * l23;
    a3 += l01 * s32;
    a4 += l01 * l45;
    a5 += l01 * s54;
    a6 += l23 * l23;
    a7 += l23 * s32;
    a8 += l23 * l45;
    a9 += l23 * s54;
    a10 += l45 * l45;
    a11 += l45 * s54;
  }
  Store(h_ + 0, a0), Store(h_ + 2, a1), Store(h_ + 4, a2), Store(h_ + 6, a3);
  Store(h_ + 8, a4), Store(h_ + 10, a5), Store(h_ + 12, a6), Store(h_ + 14, a7);
  Store(h_ + 16, a8), Store(h_ + 18, a9), Store(h_ + 20, a10), Store(h_ + 22, a11);
}

void NormalEquationsAccumulator::AddGradientRows(const double* L_rows, const double* e,
                                                 Eigen::Index count) {
  // Two independent accumulator sets halve the dependency chains of the additions.
  Double2 g01 = Load(g_), g23 = Load(g_ + 2), g45 = Load(g_ + 4);
  Double2 k01 = simd::Splat(0.0), k23 = k01, k45 = k01;
  Eigen::Index i = 0;
  for (; i + 1 < count; i += 2) {
    const double* row = L_rows + 6 * i;
    const Double2 e0 = simd::Splat(e[i]), e1 = simd::Splat(e[i + 1]);
    g01 += Load(row) * e0;
    g23 += Load(row + 2) * e0;
    g45 += Load(row + 4) * e0;
    k01 += Load(row + 6) * e1;
    k23 += Load(row + 8) * e1;
    k45 += Load(row + 10) * e1;
  }
  if (i < count) {
    const double* row = L_rows + 6 * i;
    const Double2 e0 = simd::Splat(e[i]);
    g01 += Load(row) * e0;
    g23 += Load(row + 2) * e0;
    g45 += Load(row + 4) * e0;
  }
  Store(g_, g01 + k01), Store(g_ + 2, g23 + k23), Store(g_ + 4, g45 + k45);
}

void NormalEquationsAccumulator::AddRows(const double* L_rows, const double* e,
                                         Eigen::Index count) {
  AddHessianRows(L_rows, count);
  AddGradientRows(L_rows, e, count);
}

void NormalEquationsAccumulator::Finish(Matrix6d* H, Vector6d* g) const {
  if (H != nullptr) {
    Matrix6d& h = *H;
    h(0, 0) = h_[0], h(1, 1) = h_[1];
    h(0, 1) = h_[2];
    h(0, 2) = h_[4], h(1, 3) = h_[5];
    h(0, 3) = h_[6], h(1, 2) = h_[7];
    h(0, 4) = h_[8], h(1, 5) = h_[9];
    h(0, 5) = h_[10], h(1, 4) = h_[11];
    h(2, 2) = h_[12], h(3, 3) = h_[13];
    h(2, 3) = h_[14];
    h(2, 4) = h_[16], h(3, 5) = h_[17];
    h(2, 5) = h_[18], h(3, 4) = h_[19];
    h(4, 4) = h_[20], h(5, 5) = h_[21];
    h(4, 5) = h_[22];
    for (int r = 0; r < 6; ++r) {
      for (int c = 0; c < r; ++c) h(r, c) = h(c, r);
    }
  }
  if (g != nullptr) {
    for (int k = 0; k < 6; ++k) (*g)(k) = g_[k];
  }
}

namespace {

// Calls `add(rows, e, count)` on contiguous runs of L's rows (all of them when L is densely
// stored).
template <typename Add>
void ForEachDenseRun(const Eigen::Ref<const InteractionMatrix>& L, Add add) {
  if (L.outerStride() == 6) {
    add(L.data(), Eigen::Index{0}, L.rows());
  } else {
    for (Eigen::Index i = 0; i < L.rows(); ++i)
      add(L.data() + i * L.outerStride(), i, Eigen::Index{1});
  }
}

}  // namespace

void ComputeNormalEquations(const Eigen::Ref<const InteractionMatrix>& L,
                            const Eigen::Ref<const Eigen::VectorXd>& e, Matrix6d* H, Vector6d* g) {
  PVSIM_THROW_UNLESS(L.rows() == e.size(), L.rows(), e.size());
  NormalEquationsAccumulator accumulator;
  ForEachDenseRun(L, [&](const double* rows, Eigen::Index first, Eigen::Index count) {
    accumulator.AddRows(rows, e.data() + first, count);
  });
  accumulator.Finish(H, g);
}

void ComputeGradient(const Eigen::Ref<const InteractionMatrix>& L,
                     const Eigen::Ref<const Eigen::VectorXd>& e, Vector6d* g) {
  PVSIM_THROW_UNLESS(L.rows() == e.size(), L.rows(), e.size());
  NormalEquationsAccumulator accumulator;
  ForEachDenseRun(L, [&](const double* rows, Eigen::Index first, Eigen::Index count) {
    accumulator.AddGradientRows(rows, e.data() + first, count);
  });
  accumulator.Finish(nullptr, g);
}

}  // namespace pvsim::vision
