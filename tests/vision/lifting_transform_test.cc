// Tests of the lifting transform: perfect reconstruction, linearity, vanishing moments, the thesis
// filter.
#include "vision/lifting_transform.h"

#include <gtest/gtest.h>

#include "core/errors.h"
#include "vision/simd.h"

#include <cmath>
#include <random>
#include <tuple>
#include <vector>

namespace pvsim::vision {
namespace {

constexpr LiftingFilter kFilters[] = {LiftingFilter::kHaar, LiftingFilter::kCdf53,
                                      LiftingFilter::kCdf97, LiftingFilter::kThesis};

Image RandomImage(int rows, int cols, unsigned seed) {
  std::mt19937 generator(seed);
  std::uniform_real_distribution<double> gray(0.0, 255.0);
  Image image(rows, cols);
  for (Eigen::Index i = 0; i < image.size(); ++i) image.data()[i] = gray(generator);
  return image;
}

Image BlockOf(const Image& transformed, const SubbandBlock& block) {
  return transformed.block(block.row, block.col, block.rows, block.cols);
}

using ReconstructionParam = std::tuple<LiftingFilter, int, int, int>;  // filter, J, rows, cols

class LiftingTransformReconstructionTest : public ::testing::TestWithParam<ReconstructionParam> {};

TEST_P(LiftingTransformReconstructionTest, InverseRecoversTheImage) {
  const auto [filter, levels, rows, cols] = GetParam();
  LiftingTransform transform(rows, cols, levels, filter);
  const Image original = RandomImage(rows, cols, 7u + rows * 31u + cols + levels);
  Image image = original;
  transform.Forward(image);
  EXPECT_GT((image - original).norm(), 1.0);  // it did transform
  transform.Inverse(image);
  EXPECT_LE((image - original).norm() / original.norm(), 1e-12);
}

// ForwardSplit on the image stored in its split layout gives exactly Forward's coefficients.
TEST_P(LiftingTransformReconstructionTest, ForwardSplitEqualsForward) {
  const auto [filter, levels, rows, cols] = GetParam();
  LiftingTransform transform(rows, cols, levels, filter);
  Image image = RandomImage(rows, cols, 11u + rows + cols * 7u + levels);
  Image split(rows, cols);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      split(transform.SplitPosition(r, rows), transform.SplitPosition(c, cols)) = image(r, c);
    }
  }
  Image streamed = Image::Zero(rows, cols);
  transform.Forward(image);
  // Row by row, as a producer feeds it: lift each row and advance the column sweep as it arrives.
  int sweep_time = 0;
  for (int r = 0; r < rows; ++r) {
    const int row = transform.SplitPosition(r, rows);
    streamed.row(row) = split.row(row);
    transform.LiftSplitRow(streamed.data() + row * streamed.outerStride());
    transform.AdvanceSplitColumns(streamed.data(), streamed.outerStride(), r + 1, &sweep_time);
  }
  transform.FinishSplit(streamed.data(), streamed.outerStride());
  transform.ForwardSplit(split.data(), split.outerStride());
  EXPECT_EQ(split, image);
  EXPECT_EQ(streamed, image);
}

// Writes the rows a LiftingStream hands out into one Mallat-layout image per plane, scaled, and
// counts them.
class MallatSink : public LiftingRowSink {
 public:
  MallatSink(const LiftingTransform& transform, int planes)
      : transform_(transform),
        images_(planes, Image::Constant(transform.rows(), transform.cols(), std::nan(""))) {}

  void OnRow(int level, bool detail, int index, const double* row, int width,
             double scale) override {
    EXPECT_EQ(width, transform_.LevelCols(level));
    const int approx_rows = transform_.LevelRows(level + 1);
    const int mallat_row = detail ? approx_rows + index : index;
    ASSERT_LT(mallat_row, transform_.LevelRows(level));
    // The approximation rows of every level but the last are transformed further: only their
    // detail columns (V_j) are final.
    const bool last = level == transform_.levels();
    const int first_col = detail || last ? 0 : transform_.LevelCols(level + 1);
    for (std::size_t p = 0; p < images_.size(); ++p) {
      for (int c = first_col; c < width; ++c) {
        EXPECT_TRUE(std::isnan(images_[p](mallat_row, c))) << "level " << level << " row " << index;
        images_[p](mallat_row, c) = scale * row[p * width + c];
      }
    }
    ++rows_;
  }

  const Image& image(int p) const { return images_[p]; }
  int rows() const { return rows_; }

 private:
  const LiftingTransform& transform_;
  std::vector<Image> images_;
  int rows_ = 0;
};

// A LiftingStream of three planes, fed row by row in the split layout, hands out every row of
// every level once, and together they are exactly Forward's coefficients of each plane, on every
// kernel level (the AVX2 and AVX-512 cdf53 steps are FMAs with power-of-two weights).
TEST_P(LiftingTransformReconstructionTest, StreamEqualsForward) {
  const auto [filter, levels, rows, cols] = GetParam();
  constexpr int kPlanes = 3;
  LiftingStream stream(rows, cols, levels, filter, kPlanes);
  const LiftingTransform& transform = stream.transform();
  LiftingTransform reference(rows, cols, levels, filter);
  std::vector<Image> images, expected;
  for (int p = 0; p < kPlanes; ++p) {
    images.push_back(RandomImage(rows, cols, 13u + rows + cols * 3u + levels * 5u + p));
    expected.push_back(images.back());
    reference.Forward(expected.back());
  }
  // Each kernel level (clamped to the CPU's); every set after the first reuses the stream.
  for (simd::Level level : {simd::Level::kBaseline, simd::Level::kAvx2, simd::Level::kAvx512}) {
    simd::ForceLevel(level);
    MallatSink sink(transform, kPlanes);
    stream.Begin();
    for (int r = 0; r < rows; ++r) {
      double* in = stream.InputRow();
      for (int p = 0; p < kPlanes; ++p) {
        for (int c = 0; c < cols; ++c)
          in[p * cols + transform.SplitPosition(c, cols)] = images[p](r, c);
      }
      stream.PushRow(&sink);
    }
    simd::ResetLevel();
    int expected_rows = 0;
    for (int j = 1; j <= levels; ++j) expected_rows += transform.LevelRows(j);
    EXPECT_EQ(sink.rows(), expected_rows);
    for (int p = 0; p < kPlanes; ++p) {
      EXPECT_EQ(sink.image(p), expected[p]) << "plane " << p << " " << simd::LevelName(level);
    }
  }
  EXPECT_THROW(stream.InputRow(), InternalError);  // every row was taken
}

INSTANTIATE_TEST_SUITE_P(EveryFilterLevelAndParity, LiftingTransformReconstructionTest,
                         ::testing::Combine(::testing::ValuesIn(kFilters),
                                            ::testing::Values(1, 2, 3, 4),
                                            ::testing::Values(48, 37), ::testing::Values(64, 53)),
                         [](const ::testing::TestParamInfo<ReconstructionParam>& info) {
                           return std::string(ToString(std::get<0>(info.param))) + "_J" +
                                  std::to_string(std::get<1>(info.param)) + "_" +
                                  std::to_string(std::get<2>(info.param)) + "x" +
                                  std::to_string(std::get<3>(info.param));
                         });

class LiftingTransformFilterTest : public ::testing::TestWithParam<LiftingFilter> {};

TEST_P(LiftingTransformFilterTest, IsLinear) {
  LiftingTransform transform(40, 51, 3, GetParam());
  Image x = RandomImage(40, 51, 1), y = RandomImage(40, 51, 2);
  Image combination = 2.5 * x - 0.75 * y;
  transform.Forward(x);
  transform.Forward(y);
  transform.Forward(combination);
  EXPECT_LE((combination - (2.5 * x - 0.75 * y)).norm() / combination.norm(), 1e-13);
}

TEST_P(LiftingTransformFilterTest, InverseWorksOnABlockWithAStride) {
  Image big = RandomImage(30, 40, 3);
  const Image original = big;
  LiftingTransform transform(20, 22, 2, GetParam());
  transform.Forward(big.block(5, 7, 20, 22));
  EXPECT_EQ(big.leftCols(7), original.leftCols(7));  // nothing outside the block is touched
  EXPECT_EQ(big.rightCols(11), original.rightCols(11));
  transform.Inverse(big.block(5, 7, 20, 22));
  EXPECT_LE((big - original).norm() / original.norm(), 1e-12);
}

INSTANTIATE_TEST_SUITE_P(EveryFilter, LiftingTransformFilterTest, ::testing::ValuesIn(kFilters),
                         [](const ::testing::TestParamInfo<LiftingFilter>& info) {
                           return std::string(ToString(info.param));
                         });

// The detail subbands of every level of a transformed image.
std::vector<Subband> Details(int levels) {
  std::vector<Subband> details;
  for (int j = 1; j <= levels; ++j) {
    for (SubbandKind kind : {SubbandKind::kH, SubbandKind::kV, SubbandKind::kD}) {
      details.push_back({kind, j});
    }
  }
  return details;
}

TEST(LiftingTransformTest, HaarAndCdf53DetailsAreExactlyZeroOnAConstant) {
  for (LiftingFilter filter : {LiftingFilter::kHaar, LiftingFilter::kCdf53}) {
    LiftingTransform transform(36, 45, 3, filter);
    Image image = Image::Constant(36, 45, 117.3);
    transform.Forward(image);
    for (const Subband& subband : Details(3)) {
      EXPECT_EQ(BlockOf(image, transform.Block(subband)).cwiseAbs().maxCoeff(), 0.0)
          << ToString(filter) << " level " << subband.level;
    }
    EXPECT_EQ(
        (BlockOf(image, transform.Block({SubbandKind::kA, 3})).array() - 117.3).abs().maxCoeff(),
        0.0);
  }
}

TEST(LiftingTransformTest, Cdf97ApproximationHasUnitGainAndDetailsVanishOnAConstant) {
  LiftingTransform transform(32, 32, 2, LiftingFilter::kCdf97);
  Image image = Image::Constant(32, 32, 80.0);
  transform.Forward(image);
  // The published coefficients have 16 digits, so the gain is 1 to about 1e-14.
  for (const Subband& subband : Details(2)) {
    EXPECT_LE(BlockOf(image, transform.Block(subband)).cwiseAbs().maxCoeff(), 1e-10);
  }
  EXPECT_LE((BlockOf(image, transform.Block({SubbandKind::kA, 2})).array() - 80.0).abs().maxCoeff(),
            1e-10);
}

TEST(LiftingTransformTest, HaarAndCdf53DetailsAreUnchangedByAnAddedConstant) {
  for (LiftingFilter filter : {LiftingFilter::kHaar, LiftingFilter::kCdf53}) {
    LiftingTransform transform(44, 38, 3, filter);
    Image image = RandomImage(44, 38, 11);
    Image shifted = image.array() + 42.0;
    transform.Forward(image);
    transform.Forward(shifted);
    for (const Subband& subband : Details(3)) {
      EXPECT_LE(
          (BlockOf(image, transform.Block(subband)) - BlockOf(shifted, transform.Block(subband)))
              .cwiseAbs()
              .maxCoeff(),
          1e-11)
          << ToString(filter);
    }
  }
}

TEST(LiftingTransformTest, Cdf53DetailsVanishOnARampAwayFromTheBorders) {
  const int rows = 48, cols = 64, levels = 3;
  Image ramp(rows, cols);
  for (int v = 0; v < rows; ++v) {
    for (int u = 0; u < cols; ++u) ramp(v, u) = 12.0 + 1.7 * u - 0.9 * v;
  }
  LiftingTransform transform(rows, cols, levels, LiftingFilter::kCdf53);
  transform.Forward(ramp);
  for (const Subband& subband : Details(levels)) {
    const Image block = BlockOf(ramp, transform.Block(subband));
    // Symmetric extension bends the ramp at the last samples only: skip two of them each way.
    const Image interior = block.block(0, 0, block.rows() - 2, block.cols() - 2);
    EXPECT_LE(interior.cwiseAbs().maxCoeff(), 1e-11)
        << static_cast<int>(subband.kind) << subband.level;
    if (subband.kind != SubbandKind::kD) {
      EXPECT_GT(block.cwiseAbs().maxCoeff(), 1e-3);  // the border samples do see the bend
    }
  }
}

TEST(LiftingTransformTest, HaarOfATwoByTwoImageMatchesHandComputation) {
  Image image(2, 2);
  image << 1.0, 3.0, 7.0, 13.0;
  LiftingTransform transform(2, 2, 1, LiftingFilter::kHaar);
  transform.Forward(image);
  // Rows: (1, 3) → s = 2, d = 2; (7, 13) → s = 10, d = 6. Columns: (2, 10) → A = 6, H = 8;
  // (2, 6) → V = 4, D = 4.
  Image expected(2, 2);
  expected << 6.0, 4.0, 8.0, 4.0;
  EXPECT_EQ(image, expected);
}

TEST(LiftingTransformTest, ThesisFilterIsAsPrintedAndDoesNotCancelAConstant) {
  // Eqs. 3.13–3.14 with (3.60)–(3.61) on a constant c: D' = c − (c + c)/4 = c/2, A' = c + (c/2 +
  // c/2)/2 = 3c/2; then H = A'_e − P*(A'_o) = 3c/4, A = A'_o + U*(H) = 9c/4, D = c/4, V = D'_o +
  // U*(D) = 3c/4.
  const double c = 40.0;
  LiftingTransform transform(8, 10, 1, LiftingFilter::kThesis);
  Image image = Image::Constant(8, 10, c);
  transform.Forward(image);
  const auto block_equals = [&](SubbandKind kind, double value) {
    const Image block = BlockOf(image, transform.Block({kind, 1}));
    EXPECT_LE((block.array() - value).abs().maxCoeff(), 1e-12) << static_cast<int>(kind);
  };
  block_equals(SubbandKind::kA, 2.25 * c);
  block_equals(SubbandKind::kH, 0.75 * c);
  block_equals(SubbandKind::kV, 0.75 * c);
  block_equals(SubbandKind::kD, 0.25 * c);
}

TEST(LiftingTransformTest, ThesisFilterPredictsEvenSamplesFromOddNeighbours) {
  // One row of 6 samples, one level, rows only visible through a 2-row image of identical rows.
  Image image(2, 6);
  image.row(0) << 4.0, 8.0, 2.0, 6.0, 10.0, 0.0;
  image.row(1) = image.row(0);
  LiftingTransform transform(2, 6, 1, LiftingFilter::kThesis);
  transform.Forward(image);
  // Even e = (4, 2, 10), odd o = (8, 6, 0); d_k = e_k − (o_{k−1} + o_k)/4 with o_{−1} = o_0:
  // d = (4 − 4, 2 − 3.5, 10 − 1.5) = (0, −1.5, 8.5); s_k = o_k + (d_k + d_{k+1})/2 with d_3 = d_2:
  // s = (8 − 0.75, 6 + 3.5, 0 + 8.5) = (7.25, 9.5, 8.5). Columns of two equal rows: approximation
  // (odd row) + (detail + detail)/2 where detail = even − (odd + odd)/4 = x/2, so A = 1.5·s, V
  // = 1.5·d.
  Eigen::RowVectorXd expected(6);
  expected << 1.5 * 7.25, 1.5 * 9.5, 1.5 * 8.5, 0.0, 1.5 * -1.5, 1.5 * 8.5;
  EXPECT_LE((image.row(0) - expected).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(LiftingTransformTest, BlocksTileTheImageInMallatLayout) {
  LiftingTransform transform(40, 56, 2, LiftingFilter::kCdf53);
  const SubbandBlock a2 = transform.Block({SubbandKind::kA, 2});
  EXPECT_EQ(a2.rows, 10);
  EXPECT_EQ(a2.cols, 14);
  const SubbandBlock v1 = transform.Block({SubbandKind::kV, 1});
  EXPECT_EQ(v1.row, 0);
  EXPECT_EQ(v1.col, 28);
  EXPECT_EQ(v1.rows, 20);
  EXPECT_EQ(v1.cols, 28);
  const SubbandBlock h2 = transform.Block({SubbandKind::kH, 2});
  EXPECT_EQ(h2.row, 10);
  EXPECT_EQ(h2.col, 0);
  int area = a2.rows * a2.cols;
  for (int j = 1; j <= 2; ++j) {
    for (SubbandKind kind : {SubbandKind::kH, SubbandKind::kV, SubbandKind::kD}) {
      const SubbandBlock block = transform.Block({kind, j});
      area += block.rows * block.cols;
    }
  }
  EXPECT_EQ(area, 40 * 56);
  EXPECT_THROW(transform.Block({SubbandKind::kA, 1}), InternalError);
  EXPECT_THROW(transform.Block({SubbandKind::kH, 3}), InternalError);
}

TEST(LiftingTransformTest, RejectsTooManyLevelsForTheSize) {
  EXPECT_THROW(LiftingTransform(4, 64, 3, LiftingFilter::kCdf53), InternalError);
  EXPECT_THROW(LiftingTransform(64, 64, 6, LiftingFilter::kCdf53), InternalError);
}

}  // namespace
}  // namespace pvsim::vision
