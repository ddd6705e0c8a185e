// Illumination compensation: an image lit by a polynomial gain field is restored to the reference
// exactly, a gain the model cannot represent is reduced, and the per-frame call allocates nothing.
#include "vision/illumination_compensation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

#include "support/allocation_guard.h"

PVSIM_INSTALL_ALLOCATION_COUNTER();

namespace pvsim::vision {
namespace {

Intrinsics TestCamera() { return Intrinsics::FromFovy(80, 60, 0.5); }

GrayImage RandomTexture(const Intrinsics& k, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> gray(20.0, 200.0);
  GrayImage image(k.height, k.width);
  for (Eigen::Index i = 0; i < image.size(); ++i) image.data()[i] = gray(rng);
  return image;
}

// I = g ⊙ I* for a gain field g given as a function of normalised coordinates.
template <typename Gain>
GrayImage Relit(const GrayImage& reference, const Intrinsics& k, Gain gain) {
  GrayImage lit = reference;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) lit(v, u) *= gain((u - k.cx) / k.fx, (v - k.cy) / k.fy);
  }
  return lit;
}

double RmsDifference(const GrayImage& a, const GrayImage& b, int border) {
  const Eigen::Index rows = a.rows() - 2 * border, cols = a.cols() - 2 * border;
  return std::sqrt(
      (a.block(border, border, rows, cols) - b.block(border, border, rows, cols)).squaredNorm() /
      static_cast<double>(rows * cols));
}

TEST(IlluminationCompensationTest, EachDegreeUndoesItsOwnGainField) {
  const Intrinsics k = TestCamera();
  const GrayImage reference = RandomTexture(k, 1);
  const std::vector<std::function<double(double, double)>> gains = {
      [](double, double) { return 1.3; },
      [](double x, double y) { return 1.2 + 0.8 * x - 0.5 * y; },
      [](double x, double y) {
        return 1.1 + 0.3 * x + 0.2 * y + 2.0 * x * x - 1.0 * x * y + 1.5 * y * y;
      },
      [](double x, double y) {
        return 1.0 + 0.2 * x + 3.0 * x * x * y - 4.0 * y * y * y + 2.0 * x * y * y;
      },
      [](double x, double y) {
        return 1.0 - 0.3 * y + 1.5 * x * x - 6.0 * x * x * x * y + 8.0 * y * y * y * y;
      },
      [](double x, double y) {
        return 1.1 + 0.4 * x * y + 20.0 * std::pow(x, 5) - 12.0 * x * x * std::pow(y, 3) +
               9.0 * x * std::pow(y, 4);
      }};
  for (int degree = 0; degree <= IlluminationCompensation::kMaxDegree; ++degree) {
    IlluminationCompensation compensation(k, degree, 4);
    GrayImage compensated(k.height, k.width);
    compensation.Compensate(Relit(reference, k, gains[degree]), reference, compensated);
    EXPECT_LT(RmsDifference(compensated, reference, 0), 1e-9) << "degree " << degree;
  }
}

TEST(IlluminationCompensationTest, UnchangedLightingIsLeftAlone) {
  const Intrinsics k = TestCamera();
  const GrayImage reference = RandomTexture(k, 2);
  IlluminationCompensation compensation(k, 3, 4);
  GrayImage compensated(k.height, k.width);
  compensation.Compensate(reference, reference, compensated);
  EXPECT_LT(RmsDifference(compensated, reference, 0), 1e-9);
  EXPECT_NEAR(compensation.coefficients()[0], 1.0, 1e-12);
}

TEST(IlluminationCompensationTest, HigherDegreesTrackASpotLikeBumpBetter) {
  const Intrinsics k = TestCamera();
  const GrayImage reference = RandomTexture(k, 3);
  const auto spot = [](double x, double y) {
    return 1.0 + 0.3 * std::exp(-((x - 0.05) * (x - 0.05) + y * y) / (2 * 0.1 * 0.1));
  };
  const GrayImage lit = Relit(reference, k, spot);
  double previous = RmsDifference(lit, reference, 4);
  for (int degree = 0; degree <= IlluminationCompensation::kMaxDegree; ++degree) {
    IlluminationCompensation compensation(k, degree, 4);
    GrayImage compensated(k.height, k.width);
    compensation.Compensate(lit, reference, compensated);
    const double residual = RmsDifference(compensated, reference, 4);
    EXPECT_LT(residual, previous) << "degree " << degree;
    previous = residual;
  }
}

// The scenes' wrist camera: 320 × 240 px over 15.7° vertically, where the normalised coordinates
// span only ±0.18 and x⁵ ≈ 2e-4 at the edges. The field is recovered term by term all the same, and
// a new I* replaces the old one's factorisation.
TEST(IlluminationCompensationTest, AQuinticFieldIsRecoveredOverANarrowFieldOfView) {
  const Intrinsics k = Intrinsics::FromFovy(320, 240, 15.70662660395644 * M_PI / 180.0);
  const auto quintic = [](double x, double y) {
    return 1.2 + 0.5 * x - 0.7 * y + 3.0 * x * y + 40.0 * std::pow(x, 3) +
           2000.0 * std::pow(x, 4) * y - 1500.0 * std::pow(y, 5);
  };
  IlluminationCompensation compensation(k, 5, 10);
  GrayImage compensated(k.height, k.width);
  for (unsigned seed : {7u, 8u}) {
    const GrayImage reference = RandomTexture(k, seed);
    compensation.Compensate(Relit(reference, k, quintic), reference, compensated);
    EXPECT_LT(RmsDifference(compensated, reference, 0), 1e-8) << "I* of seed " << seed;
    const IlluminationCompensation::GainVector c = compensation.coefficients();
    EXPECT_NEAR(c[0], 1.2, 1e-9);
    EXPECT_NEAR(c[1], 0.5, 1e-7);   // x
    EXPECT_NEAR(c[2], -0.7, 1e-7);  // y
    EXPECT_NEAR(c[4], 3.0, 1e-5);   // x·y
    EXPECT_NEAR(c[6], 40.0, 1e-3);  // x³
    EXPECT_NEAR(c[16], 2000.0, 1.0);   // x⁴y
    EXPECT_NEAR(c[20], -1500.0, 1.0);  // y⁵
    EXPECT_NEAR(c[3], 0.0, 1e-5);      // x², absent
  }
}

TEST(IlluminationCompensationTest, CompensateAllocatesNothing) {
  const Intrinsics k = TestCamera();
  const GrayImage reference = RandomTexture(k, 4);
  const GrayImage lit = Relit(reference, k, [](double x, double) { return 1.2 + x; });
  IlluminationCompensation compensation(k, 5, 4);
  GrayImage compensated(k.height, k.width);
  ASSERT_TRUE(testing::AllocationGuard::counter_installed());
  // The first call takes the new I* and factors its normal matrix, the second reuses them: neither
  // allocates, as the servo's first frame and every later one do not.
  testing::AllocationGuard guard;
  compensation.Compensate(lit, reference, compensated);
  compensation.Compensate(lit, reference, compensated);
  EXPECT_EQ(guard.allocations(), 0);
}

// A global gain of 1.3 over a view whose left 30 % an occluder of constant gray covers: the plain
// fit is pulled off by the plate's pixels, the robust refits find the gain of the rest of the view.
GrayImage Occluded(const GrayImage& lit, double share, double gray) {
  GrayImage occluded = lit;
  const auto columns = static_cast<Eigen::Index>(share * static_cast<double>(lit.cols()));
  occluded.leftCols(columns).setConstant(gray);
  return occluded;
}

TEST(IlluminationCompensationTest, RobustRefitsIgnoreAnOccludersPixels) {
  const Intrinsics k = TestCamera();
  const GrayImage reference = RandomTexture(k, 5);
  const double gain = 1.3;
  const GrayImage current =
      Occluded(Relit(reference, k, [gain](double, double) { return gain; }), 0.3, 60.0);
  GrayImage compensated(k.height, k.width);
  IlluminationCompensation plain(k, 0, 4);
  plain.Compensate(current, reference, compensated);
  EXPECT_GT(std::abs(plain.coefficients()[0] - gain), 0.05);
  IlluminationCompensation robust(k, 0, 4, 3, 0.1);
  robust.Compensate(current, reference, compensated);
  EXPECT_NEAR(robust.coefficients()[0], gain, 1e-4);
  // The uncovered part is the reference again.
  const Eigen::Index covered = static_cast<Eigen::Index>(0.3 * k.width);
  EXPECT_LT((compensated.rightCols(k.width - covered) - reference.rightCols(k.width - covered))
                .cwiseAbs()
                .maxCoeff(),
            1e-3);
  // A planar field under the same plate, refitted the same way.
  const GrayImage sloped = Occluded(
      Relit(reference, k, [](double x, double y) { return 1.2 + 0.8 * x - 0.5 * y; }), 0.3, 60.0);
  IlluminationCompensation planar(k, 1, 4, 10, 0.1);
  planar.Compensate(sloped, reference, compensated);
  EXPECT_NEAR(planar.coefficients()[0], 1.2, 1e-4);
  EXPECT_NEAR(planar.coefficients()[1], 0.8, 1e-3);
  EXPECT_NEAR(planar.coefficients()[2], -0.5, 1e-3);
  // Unchanged light and no occluder: the refits keep the plain answer.
  robust.Compensate(reference, reference, compensated);
  EXPECT_NEAR(robust.coefficients()[0], 1.0, 1e-12);
}

TEST(IlluminationCompensationTest, RobustRefitsAllocateNothing) {
  const Intrinsics k = TestCamera();
  const GrayImage reference = RandomTexture(k, 6);
  const GrayImage current =
      Occluded(Relit(reference, k, [](double x, double) { return 1.2 + x; }), 0.3, 60.0);
  IlluminationCompensation compensation(k, 3, 4, 3, 0.1);
  GrayImage compensated(k.height, k.width);
  compensation.Compensate(current, reference, compensated);
  ASSERT_TRUE(testing::AllocationGuard::counter_installed());
  testing::AllocationGuard guard;
  compensation.Compensate(current, reference, compensated);
  EXPECT_EQ(guard.allocations(), 0);
}

}  // namespace
}  // namespace pvsim::vision
