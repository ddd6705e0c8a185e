// Tests of the vision kernels: the closed-form row moments against Σ lᵀl of the written L_I rows,
// and the AVX2 + FMA kernels against the baseline ones.
#include "vision/kernels.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "vision/image_gradient.h"
#include "vision/simd.h"

namespace pvsim::vision::kernels {
namespace {

struct Row {
  std::vector<double> ix, iy, e, x, x2, x3, x4, inverse_depth;
  ColumnPowers powers() const { return {x.data(), x2.data(), x3.data(), x4.data()}; }
};

// n pixels of one row with thesis-like magnitudes: gradients of hundreds of gray levels, |x| < 0.2.
Row RandomRow(int n, unsigned seed) {
  std::mt19937 generator(seed);
  std::normal_distribution<double> gradient(0.0, 400.0), error(0.0, 30.0);
  std::uniform_real_distribution<double> depth(0.5, 1.5);
  Row row;
  for (int i = 0; i < n; ++i) {
    const double x = -0.17 + 0.34 * i / n;
    row.ix.push_back(gradient(generator));
    row.iy.push_back(gradient(generator));
    row.e.push_back(error(generator));
    row.x.push_back(x);
    row.x2.push_back(x * x);
    row.x3.push_back(x * x * x);
    row.x4.push_back(x * x * x * x);
    row.inverse_depth.push_back(1.0 / depth(generator));
  }
  return row;
}

// Every level this CPU has.
std::vector<simd::Level> Levels() {
  std::vector<simd::Level> levels = {simd::Level::kBaseline};
  for (simd::Level level : {simd::Level::kAvx2, simd::Level::kAvx512}) {
    if (static_cast<int>(level) <= static_cast<int>(simd::DetectedLevel())) levels.push_back(level);
  }
  return levels;
}

class KernelsTest : public ::testing::TestWithParam<int> {  // the row length
 protected:
  void TearDown() override { simd::ResetLevel(); }
};

TEST_P(KernelsTest, RowMomentsGiveTheNormalEquationsOfTheRowsOfL) {
  const int n = GetParam();
  const Row row = RandomRow(n, 3u + n);
  const double y = 0.11, c = 1.0 / 0.8;
  for (simd::Level level : Levels()) {
    simd::ForceLevel(level);
    InteractionMatrix L(n, 6);
    LuminanceRows(row.ix.data(), row.iy.data(), row.x.data(), nullptr, c, y, n, L.data(), 6, 1);
    const Eigen::Map<const Eigen::VectorXd> e(row.e.data(), n);
    const Matrix6d H_ref = L.transpose() * L;
    const Vector6d g_ref = L.transpose() * e;
    RowMoments moments;
    LuminanceRowMoments(row.ix.data(), row.iy.data(), row.e.data(), row.powers(), n, &moments);
    double H_upper[21] = {}, g_values[6] = {};
    AddRowMoments(moments, y, c, H_upper, g_values);
    Matrix6d H;
    Vector6d g;
    Unpack(H_upper, g_values, &H, &g);
    EXPECT_LE((H - H_ref).norm(), 1e-13 * H_ref.norm()) << simd::LevelName(level);
    EXPECT_LE((g - g_ref).norm(), 1e-13 * g_ref.norm()) << simd::LevelName(level);
    // Every entry, small ones included, to 1e-12 of the matching diagonal scale.
    for (int j = 0; j < 6; ++j) {
      for (int k = 0; k < 6; ++k) {
        EXPECT_NEAR(H(j, k), H_ref(j, k), 1e-12 * std::sqrt(H_ref(j, j) * H_ref(k, k)))
            << j << "," << k << " " << simd::LevelName(level);
      }
    }
  }
}

TEST_P(KernelsTest, RowMajorPlanarAndGatheredRowsAreTheSameBits) {
  const int n = GetParam();
  const Row row = RandomRow(n, 5u + n);
  for (simd::Level level : Levels()) {
    simd::ForceLevel(level);
    for (const double* inverse_depth :
         {static_cast<const double*>(nullptr), row.inverse_depth.data()}) {
      InteractionMatrix L(n, 6);
      LuminanceRows(row.ix.data(), row.iy.data(), row.x.data(), inverse_depth, 1.25, -0.07, n,
                    L.data(), 6, 1);
      std::vector<double> planes(6 * n);
      LuminanceRows(row.ix.data(), row.iy.data(), row.x.data(), inverse_depth, 1.25, -0.07, n,
                    planes.data(), 1, n);
      InteractionMatrix gathered(n, 6);
      GatherPlanes(planes.data(), n, n, 1.0, gathered.data());
      EXPECT_EQ(gathered, L) << simd::LevelName(level);
      GatherPlanes(planes.data(), n, n, 2.0, gathered.data());
      EXPECT_EQ(gathered, InteractionMatrix(2.0 * L)) << simd::LevelName(level);
      // The same rows as the scalar formula of docs/method.md#features.
      for (int i = 0; i < n; ++i) {
        const double Ix = row.ix[i], Iy = row.iy[i], x = row.x[i], y = -0.07;
        const double c = inverse_depth != nullptr ? inverse_depth[i] : 1.25;
        Vector6d ref;
        ref << Ix * c, Iy * c, -(x * Ix + y * Iy) * c, -x * y * Ix - (1.0 + y * y) * Iy,
            (1.0 + x * x) * Ix + x * y * Iy, x * Iy - y * Ix;
        EXPECT_LE((L.row(i).transpose() - ref).cwiseAbs().maxCoeff(),
                  1e-12 * ref.cwiseAbs().maxCoeff())
            << i;
      }
      double H_upper[21] = {}, g_values[6] = {};
      AccumulatePlanes(planes.data(), n, row.e.data(), n, H_upper, g_values);
      Matrix6d H;
      Vector6d g;
      Unpack(H_upper, g_values, &H, &g);
      const Matrix6d H_ref = L.transpose() * L;
      const Vector6d g_ref = L.transpose() * Eigen::Map<const Eigen::VectorXd>(row.e.data(), n);
      EXPECT_LE((H - H_ref).norm(), 1e-13 * H_ref.norm()) << simd::LevelName(level);
      EXPECT_LE((g - g_ref).norm(), 1e-13 * g_ref.norm()) << simd::LevelName(level);
    }
  }
}

TEST_P(KernelsTest, SevenTapGradientIsTheScaledFilterOfImageGradient) {
  const int n = GetParam();
  std::mt19937 generator(9u + n);
  std::uniform_real_distribution<double> gray(0.0, 255.0);
  GrayImage image(12, n + 8);
  for (Eigen::Index i = 0; i < image.size(); ++i) image.data()[i] = gray(generator);
  std::vector<double> du(n), dv(n), ix(n), iy(n);
  ComputeGradientRow(image, GradientFilter::kVisp7, 5, 4, n, du.data(), dv.data());
  for (simd::Level level : Levels()) {
    simd::ForceLevel(level);
    Visp7GradientRow(image.data() + 5 * image.outerStride() + 4, image.outerStride(), n, 870.0,
                     860.0, ix.data(), iy.data());
    for (int i = 0; i < n; ++i) {
      EXPECT_NEAR(ix[i], 870.0 * du[i], 1e-12 * 870.0 * 255.0) << i << simd::LevelName(level);
      EXPECT_NEAR(iy[i], 860.0 * dv[i], 1e-12 * 860.0 * 255.0) << i << simd::LevelName(level);
    }
  }
}

// Row lengths around the 4-wide vectors: tails of 0 to 3 pixels.
INSTANTIATE_TEST_SUITE_P(RowLengths, KernelsTest, ::testing::Values(1, 3, 4, 7, 300, 301, 303));

TEST(SimdTest, ForcedLevelIsClampedToTheCpu) {
  simd::ForceLevel(simd::Level::kAvx512);
  EXPECT_EQ(simd::ActiveLevel(), simd::DetectedLevel());
  simd::ForceLevel(simd::Level::kAvx2);
  EXPECT_EQ(simd::ActiveLevel(), simd::DetectedLevel() == simd::Level::kBaseline
                                     ? simd::Level::kBaseline
                                     : simd::Level::kAvx2);
  simd::ForceLevel(simd::Level::kBaseline);
  EXPECT_EQ(simd::ActiveLevel(), simd::Level::kBaseline);
  simd::ResetLevel();
  EXPECT_EQ(simd::ActiveLevel(), simd::DetectedLevel());
}

}  // namespace
}  // namespace pvsim::vision::kernels
