// Tests of the normal equations H = LᵀL, g = Lᵀe against Eigen's dense products.
#include "vision/normal_equations.h"

#include <gtest/gtest.h>

#include "core/errors.h"

#include <random>

namespace pvsim::vision {
namespace {

InteractionMatrix RandomL(int rows, unsigned seed) {
  std::mt19937 generator(seed);
  std::normal_distribution<double> normal(0.0, 100.0);
  InteractionMatrix L(rows, 6);
  for (Eigen::Index i = 0; i < L.size(); ++i) L.data()[i] = normal(generator);
  return L;
}

TEST(NormalEquationsTest, MatchesDenseProducts) {
  for (int rows : {1, 2, 7, 1001}) {
    const InteractionMatrix L = RandomL(rows, 5u + rows);
    const Eigen::VectorXd e = RandomL(rows, 99u).col(2);
    Matrix6d H;
    Vector6d g;
    ComputeNormalEquations(L, e, &H, &g);
    const Matrix6d H_ref = L.transpose() * L;
    const Vector6d g_ref = L.transpose() * e;
    EXPECT_LE((H - H_ref).norm() / H_ref.norm(), 1e-14) << rows;
    EXPECT_LE((g - g_ref).norm() / g_ref.norm(), 1e-14) << rows;
    EXPECT_EQ(H, H.transpose());
    Vector6d g_only;
    ComputeGradient(L, e, &g_only);
    EXPECT_LE((g_only - g_ref).norm() / g_ref.norm(), 1e-14);
  }
}

TEST(NormalEquationsTest, BlocksAddUpToTheWhole) {
  const InteractionMatrix L = RandomL(300, 1);
  const Eigen::VectorXd e = RandomL(300, 2).col(0);
  NormalEquationsAccumulator accumulator;
  for (int first = 0; first < 300; first += 37) {
    const int count = std::min(37, 300 - first);
    accumulator.AddRows(L.data() + 6 * first, e.data() + first, count);
  }
  Matrix6d H;
  Vector6d g;
  accumulator.Finish(&H, &g);
  const Matrix6d H_ref = L.transpose() * L;
  EXPECT_LE((H - H_ref).norm() / H_ref.norm(), 1e-14);
  EXPECT_LE((g - L.transpose() * e).norm() / (L.transpose() * e).norm(), 1e-14);
  accumulator.Reset();
  accumulator.Finish(&H, &g);
  EXPECT_EQ(H, Matrix6d::Zero());
  EXPECT_EQ(g, Vector6d::Zero());
}

TEST(NormalEquationsTest, AcceptsAStridedView) {
  const InteractionMatrix L = RandomL(40, 3);
  const Eigen::VectorXd e = RandomL(40, 4).col(1);
  Matrix6d H;
  Vector6d g;
  ComputeNormalEquations(L.middleRows(10, 20), e.segment(10, 20), &H, &g);
  const Matrix6d H_ref = L.middleRows(10, 20).transpose() * L.middleRows(10, 20);
  EXPECT_LE((H - H_ref).norm() / H_ref.norm(), 1e-14);
}

TEST(NormalEquationsTest, RejectsMismatchedSizes) {
  const InteractionMatrix L = RandomL(10, 3);
  const Eigen::VectorXd e = Eigen::VectorXd::Zero(9);
  Matrix6d H;
  Vector6d g;
  EXPECT_THROW(ComputeNormalEquations(L, e, &H, &g), InternalError);
}

}  // namespace
}  // namespace pvsim::vision
