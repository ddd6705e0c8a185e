// Separable multi-level 2-D lifting wavelet transform (haar, cdf53, cdf97, thesis), forward and
// inverse.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/enum_names.h"
#include "core/types.h"

namespace pvsim::vision {

/// The lifting filters of docs/method.md#features.
enum class LiftingFilter {
  kHaar,    ///< d = o − e, s = e + d/2
  kCdf53,   ///< LeGall 5/3: d = o − (e₀ + e₁)/2, s = e + (d₋₁ + d₀)/4
  kCdf97,   ///< CDF 9/7: four lifting steps, then s /= K, d *= K (unit DC gain of s)
  kThesis,  ///< thesis eqs. 3.13–3.14 and 3.60–3.61 as printed: d = e − (o₋₁ + o₀)/4, s = o + (d₀ +
            ///< d₁)/2
};

/// One subband kind of a 2-D level: A (low x, low y), H (low x, high y: responds to horizontal
/// edges), V (high x, low y: vertical edges), D (high x, high y).
enum class SubbandKind { kA, kH, kV, kD };

/// A subband at level j (1 = finest); A is only kept at the coarsest level J.
struct Subband {
  SubbandKind kind = SubbandKind::kA;
  int level = 1;
};
bool operator==(const Subband& a, const Subband& b);
inline bool operator!=(const Subband& a, const Subband& b) { return !(a == b); }

/// Every subband of a J-level transform, coarse to fine: A_J, then H_j, V_j, D_j from j = J down
/// to 1.
std::vector<Subband> AllSubbands(int levels);

/// The name of a subband as specs write it, e.g. "A2", "H1".
std::string SubbandName(const Subband& subband);

}  // namespace pvsim::vision

/// The filters as specs name them (features.filter).
template <>
struct pvsim::EnumNames<pvsim::vision::LiftingFilter> {
  static constexpr std::array<const char*, 4> kNames = {"haar", "cdf53", "cdf97", "thesis"};
};
/// The subband kinds as subband names begin (features.subbands: "A2", "H1", ...).
template <>
struct pvsim::EnumNames<pvsim::vision::SubbandKind> {
  static constexpr std::array<const char*, 4> kNames = {"A", "H", "V", "D"};
};

namespace pvsim::vision {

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

  /// Rows of the approximation entering level j (j = 1..levels()), or of A_J for j = levels() + 1.
  int LevelRows(int j) const { return level_rows_[j - 1]; }
  /// Columns of the approximation entering level j, as LevelRows.
  int LevelCols(int j) const { return level_cols_[j - 1]; }

 private:
  friend class LiftingStream;

  struct Step {
    bool on_odd;  // true: o[k] += a·e[k] + b·e[k+1]; false: e[k] += a·o[k−1] + b·o[k]
    double a;
    double b;
  };

  // LiftSplitRow for a split row of n samples.
  void LiftRow(double* row, int n) const;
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

/// Receives the finished rows of a LiftingStream.
class LiftingRowSink {
 public:
  virtual ~LiftingRowSink() = default;

  /// Row `index` of the approximation (`detail` false) or detail channel of level `level`'s column
  /// lifting, i.e. Mallat row `index` of that level's A_j/V_j rows or of its H_j/D_j rows: `planes`
  /// rows of `width` doubles (plane p at row + p·width), each with the level's row approximation
  /// first, then its row detail. The transform's coefficients are `scale` times these values (the
  /// column channel's scaling, 1 for every filter but cdf97). Valid during the call only.
  virtual void OnRow(int level, bool detail, int index, const double* row, int width,
                     double scale) = 0;
};

/// The J-level transform of LiftingTransform computed as a stream, for `planes` images of the same
/// size at once: the producer writes one image row of every plane at a time (in the split layout of
/// LiftingTransform::SplitPosition) and each level lifts it across, runs the column steps it makes
/// possible and hands every finished row to a sink (the approximation rows also feed the next
/// level). Only a few rows per level are kept (a ring), so the whole transform works within the
/// caches and never stores a transformed image. Every coefficient gets the same operations in the
/// same order as LiftingTransform::Forward, hence the same bits (with the AVX2 + FMA kernels
/// active at Begin, cdf53's steps are single FMAs, but its weights are powers of two, so a·(s0 +
/// s1) is exact and the FMA rounds as the multiply-add does). Allocates in the constructor only.
class LiftingStream {
 public:
  /// Prepares the stream of `planes` rows×cols images with `levels` levels (1–5).
  /// @throws InternalError as LiftingTransform's constructor, or for planes < 1.
  LiftingStream(int rows, int cols, int levels, LiftingFilter filter, int planes);

  /// The transform that is streamed (sizes, blocks, split positions).
  const LiftingTransform& transform() const { return transform_; }
  int planes() const { return planes_; }

  /// Starts a new set of images: the next input row is image row 0.
  void Begin();

  /// Where the producer writes the next image row: planes() rows of cols() doubles (plane p at
  /// +p·cols()), pixel c of each at SplitPosition(c, cols()).
  double* InputRow();

  /// Takes the row written at InputRow(): lifts it across, runs the column steps it allows and
  /// passes every row that is finished to `sink`; after the last image row, every remaining row of
  /// every level.
  void PushRow(LiftingRowSink* sink);

 private:
  struct Level {
    int rows = 0;
    int cols = 0;
    int ne = 0;  // even rows
    int no = 0;  // odd rows
    int t_end = 0;
    int rows_ready = 0;
    int sweep_time = 0;
    std::vector<double>
        ring;  // ring_rows slots of planes × cols: image row i in slot i mod ring_rows
    std::size_t slot_stride = 0;  // doubles from one slot to the next (a multiple of 8)
    std::size_t first_slot = 0;   // where slot 0 starts in `ring` (a 64-byte boundary)
  };

  double* Slot(Level& level, int image_row) const;
  // Lifts the newest row of level j across, then advances its column sweep.
  void Take(int j, LiftingRowSink* sink);
  // Runs every sweep time of level j that its rows allow, handing out the finished rows.
  void Advance(int j, LiftingRowSink* sink);

  // Lifts one split row of n samples across: LiftingTransform::LiftRow, or the FMA kernel.
  void LiftRow(double* row, int n) const;

  LiftingTransform transform_;
  int planes_;
  int ring_rows_;
  bool symmetric_odd_first_ = false;  // two symmetric power-of-two steps, odd first (cdf53)
  bool fma_ = false;                  // this set of images uses the AVX2 + FMA kernels
  bool avx512_ = false;               // … in their AVX-512F versions
  int last_even_lag_ = 0;             // lag of the last step on the even channel
  int last_odd_lag_ = 0;              // lag of the last step on the odd channel
  std::vector<Level> levels_;
};

}  // namespace pvsim::vision
