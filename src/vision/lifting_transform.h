// Separable multi-level 2-D lifting wavelet transform (haar, cdf53, cdf97, thesis), forward and
// inverse.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/types.h"

namespace pvsim::vision {

/// The lifting filters of SPEC §3.
enum class LiftingFilter {
  kHaar,    ///< d = o − e, s = e + d/2
  kCdf53,   ///< LeGall 5/3: d = o − (e₀ + e₁)/2, s = e + (d₋₁ + d₀)/4
  kCdf97,   ///< CDF 9/7: four lifting steps, then s /= K, d *= K (unit DC gain of s)
  kThesis,  ///< thesis eqs. 3.13–3.14 and 3.60–3.61 as printed: d = e − (o₋₁ + o₀)/4, s = o + (d₀ +
            ///< d₁)/2
};

/// Parses "haar", "cdf53", "cdf97" or "thesis"; returns false for anything else.
bool ParseLiftingFilter(const std::string& name, LiftingFilter* filter);

/// The name of a filter as written in specs.
const char* LiftingFilterName(LiftingFilter filter);

/// One subband kind of a 2-D level: A (low x, low y), H (low x, high y: responds to horizontal
/// edges), V (high x, low y: vertical edges), D (high x, high y).
enum class SubbandKind { kA, kH, kV, kD };

/// A subband at level j (1 = finest); A is only kept at the coarsest level J.
struct Subband {
  SubbandKind kind = SubbandKind::kA;
  int level = 1;
};

/// The rectangle a subband occupies in the transformed image (Mallat layout), in px.
struct SubbandBlock {
  int row = 0;
  int col = 0;
  int rows = 0;
  int cols = 0;
};

/// A J-level separable 2-D lifting transform of a fixed-size image, in place, in the Mallat layout:
/// at each level the rows are lifted (approximation left, detail right), then the columns
/// (approximation on top, detail below), then the top-left approximation is transformed again.
/// Boundaries use whole-sample symmetric extension; any size works as long as every level has at
/// least 2 samples in each direction (odd lengths give the approximation one sample more, or one
/// fewer for `thesis`, whose approximation is the odd channel). All scratch is allocated by the
/// constructor; Forward and Inverse do not allocate.
class LiftingTransform {
 public:
  /// Prepares the transform of rows×cols images with `levels` levels (1–5).
  /// @throws InternalError if a level would have fewer than 2 rows or columns.
  LiftingTransform(int rows, int cols, int levels, LiftingFilter filter);

  int rows() const { return rows_; }
  int cols() const { return cols_; }
  int levels() const { return levels_; }
  LiftingFilter filter() const { return filter_; }

  /// Transforms `image` (rows×cols) in place into its subbands.
  void Forward(Eigen::Ref<Image> image);

  /// Inverts Forward in place.
  void Inverse(Eigen::Ref<Image> image);

  /// Transforms rows×cols values stored row-major with the given row stride (in doubles), in place.
  void Forward(double* data, Eigen::Index row_stride);

  /// Inverts Forward(data, row_stride) in place.
  void Inverse(double* data, Eigen::Index row_stride);

  /// Where sample i of an n-sample signal (n = rows() or cols()) is stored for ForwardSplit: the
  /// first level's approximation channel first, in order, then its detail channel.
  int SplitPosition(int i, int n) const;

  /// The same result as Forward(data, row_stride), for an image whose pixel (r, c) the caller has
  /// stored at (SplitPosition(r, rows()), SplitPosition(c, cols())): the first level then lifts in
  /// place without splitting or copying (for producers that can write that layout for free).
  void ForwardSplit(double* data, Eigen::Index row_stride);

  /// The first-level row lifting of ForwardSplit for one split row (cols() doubles), in place: a
  /// producer calls it on each row it has just written, while the row is in cache.
  void LiftSplitRow(double* row) const;

  /// The rest of ForwardSplit once LiftSplitRow has run on every row: the first level's columns,
  /// then the other levels.
  void ForwardSplitColumns(double* data, Eigen::Index row_stride);

  /// ForwardSplitColumns for a producer that writes the split image row by row in image-row order:
  /// after image row r is written (at SplitPosition(r, rows())) and lifted by LiftSplitRow, call
  /// AdvanceSplitColumns(data, row_stride, r + 1, &sweep_time) (sweep_time starts at 0), so that
  /// the first level's column steps run on rows still in cache; after the last row, FinishSplit.
  void AdvanceSplitColumns(double* data, Eigen::Index row_stride, int rows_ready,
                           int* sweep_time) const;

  /// Ends a transform fed through AdvanceSplitColumns: first-level scaling and the other levels.
  void FinishSplit(double* data, Eigen::Index row_stride);

  /// Where a subband lies in the transformed image.
  /// @throws InternalError for A below the coarsest level or a level outside 1..levels().
  SubbandBlock Block(const Subband& subband) const;

 private:
  struct Step {
    bool on_odd;  // true: o[k] += a·e[k] + b·e[k+1]; false: e[k] += a·o[k−1] + b·o[k]
    double a;
    double b;
  };

  void ForwardRows(double* data, Eigen::Index stride, int rows, int cols);
  void InverseRows(double* data, Eigen::Index stride, int rows, int cols);
  void ForwardColumns(double* data, Eigen::Index stride, int rows, int cols);
  void InverseColumns(double* data, Eigen::Index stride, int rows, int cols);
  // How many samples step s runs behind step 0 in a sweep.
  int Lag(int s) const;
  // Number of times in a sweep of channels of ne and no samples.
  int SweepEnd(int ne, int no) const;
  // Time t of a sweep: each step on its sample t − Lag(step).
  void SweepTime(double* e, int ne, double* o, int no, int width, Eigen::Index spacing,
                 int t) const;
  // Every lifting step, then the scaling, on channels of `width`-sample rows (sample k of a channel
  // at k·spacing), in one sweep.
  void LiftColumns(double* e, int ne, double* o, int no, int width, Eigen::Index spacing) const;
  // Length of the approximation channel of an n-sample signal.
  int ApproxLength(int n) const;

  int rows_;
  int cols_;
  int levels_;
  LiftingFilter filter_;
  std::array<Step, 4> steps_{};
  int step_count_ = 0;
  double even_scale_ = 1.0;  // applied to the even channel after the steps
  double odd_scale_ = 1.0;   // applied to the odd channel after the steps
  bool approx_is_odd_ = false;
  std::vector<int>
      level_rows_;  // levels+1: rows of the approximation entering each level, then A_J
  std::vector<int> level_cols_;  // levels+1: the same for columns
  std::vector<double> even_;     // max(rows, cols)/2 + 1 samples × cols: even channel scratch
  std::vector<double> odd_;      // the same for the odd channel
};

}  // namespace pvsim::vision
