// Normal equations of the control law: H = LᵀL and g = Lᵀe accumulated row by row, never larger
// than L.
#pragma once

#include <Eigen/Core>

#include "core/types.h"

namespace pvsim::vision {

/// Accumulates H = Σ lᵢᵀlᵢ and g = Σ lᵢᵀeᵢ over rows lᵢ of a row-major N×6 matrix, touching only
/// the 21 unique entries of H; blocks of rows can be added in any number of calls (e.g. one image
/// row at a time).
class NormalEquationsAccumulator {
 public:
  NormalEquationsAccumulator() { Reset(); }

  /// Clears H and g.
  void Reset();

  /// Adds `count` rows of L (row-major, 6 doubles per row, `L_rows` 16-byte aligned) and their
  /// errors e.
  void AddRows(const double* L_rows, const double* e, Eigen::Index count);

  /// Adds `count` rows of L to H only.
  void AddHessianRows(const double* L_rows, Eigen::Index count);

  /// Adds `count` rows of L and errors e to g only.
  void AddGradientRows(const double* L_rows, const double* e, Eigen::Index count);

  /// Writes the accumulated H (symmetric 6×6) and g (6).
  void Finish(Matrix6d* H, Vector6d* g) const;

 private:
  // H in column pairs: h_[k] holds two entries of H as listed in normal_equations.cc; g_ holds (g0
  // g1), (g2 g3), (g4 g5).
  alignas(16) double h_[24];
  alignas(16) double g_[6];
};

/// H = LᵀL and g = Lᵀe of an N×6 interaction matrix and an N-vector error.
void ComputeNormalEquations(const Eigen::Ref<const InteractionMatrix>& L,
                            const Eigen::Ref<const Eigen::VectorXd>& e, Matrix6d* H, Vector6d* g);

/// g = Lᵀe only, for when H is fixed (interaction at the desired image).
void ComputeGradient(const Eigen::Ref<const InteractionMatrix>& L,
                     const Eigen::Ref<const Eigen::VectorXd>& e, Vector6d* g);

}  // namespace pvsim::vision
