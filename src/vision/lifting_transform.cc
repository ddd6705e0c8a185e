// Lifting steps of each filter and the separable multi-level transform with symmetric extension.
#include "vision/lifting_transform.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "core/errors.h"
#include "vision/kernels.h"
#include "vision/simd.h"

namespace pvsim::vision {

namespace {

// CDF 9/7 lifting coefficients and scaling (Daubechies & Sweldens 1998, as in JPEG 2000).
constexpr double kCdf97Alpha = -1.586134342059924;
constexpr double kCdf97Beta = -0.052980118572961;
constexpr double kCdf97Gamma = 0.882911075530934;
constexpr double kCdf97Delta = 0.443506852043971;
constexpr double kCdf97K = 1.230174104914001;

// t[c] += a·s0[c] + b·s1[c] for c < width. Every filter's steps have a = b (one product: a·(s0 +
// s1)) or one zero weight, so the general form is kept only for completeness.
PVSIM_CLONES_AVX2 void AddTwo(double* __restrict t, const double* s0, const double* s1, double a,
                              double b, int width) {
  if (a == b) {
    for (int c = 0; c < width; ++c) t[c] += a * (s0[c] + s1[c]);
  } else if (b == 0.0) {
    for (int c = 0; c < width; ++c) t[c] += a * s0[c];
  } else if (a == 0.0) {
    for (int c = 0; c < width; ++c) t[c] += b * s1[c];
  } else {
    for (int c = 0; c < width; ++c) t[c] += a * s0[c] + b * s1[c];
  }
}

// One lifting step on a pair of channels whose samples are `width` contiguous doubles (width 1 for
// the row pass, a whole image row for the column pass), sample k of a channel starting at
// k·spacing. Neighbours beyond either end are mirrored, which is whole-sample symmetric extension
// of the interleaved signal: e[ne] = e[ne−1] (n even), o[−1] = o[0], o[no] = o[no−1] (n odd).
// The channels may be the two halves of one row (width 1); each output sample depends only on the
// other channel, so that is safe.
PVSIM_CLONES_AVX2 void ApplyStep(bool on_odd, double a, double b, double* e, int ne, double* o,
                                 int no, int width, Eigen::Index spacing) {
  if (width == 1) {
    // The channels may share one row here (no restrict); the same weight rule as AddTwo.
    if (on_odd) {
      const int k_max = std::min(no, ne - 1);
      if (a == b) {
        for (int k = 0; k < k_max; ++k) o[k] += a * (e[k] + e[k + 1]);
      } else {
        for (int k = 0; k < k_max; ++k) o[k] += a * e[k] + b * e[k + 1];
      }
      for (int k = k_max; k < no; ++k) o[k] += (a + b) * e[ne - 1];
    } else {
      e[0] += (a + b) * o[0];
      const int k_max = std::min(ne, no);
      if (a == b) {
        for (int k = 1; k < k_max; ++k) e[k] += a * (o[k - 1] + o[k]);
      } else {
        for (int k = 1; k < k_max; ++k) e[k] += a * o[k - 1] + b * o[k];
      }
      for (int k = k_max; k < ne; ++k) e[k] += (a + b) * o[no - 1];
    }
    return;
  }
  const Eigen::Index w = spacing;
  if (on_odd) {
    for (int k = 0; k < no; ++k) {
      AddTwo(o + k * w, e + k * w, e + std::min(k + 1, ne - 1) * w, a, b, width);
    }
  } else {
    for (int k = 0; k < ne; ++k) {
      AddTwo(e + k * w, o + std::max(k - 1, 0) * w, o + std::min(k, no - 1) * w, a, b, width);
    }
  }
}

// Four doubles (GCC/Clang vector extension): one AVX register in the avx2 clones, two SSE2 ones in
// the baseline clones. The helpers taking and returning them are always inlined into the clones, so
// the ABI note of -Wpsabi (how a 32-byte vector is passed without AVX) concerns no real call; GCC
// reports it at the end of the file, so it is silenced for this file.
#pragma GCC diagnostic ignored "-Wpsabi"
typedef double Double4 __attribute__((vector_size(32)));

__attribute__((always_inline)) inline Double4 Load4(const double* p) {
  Double4 v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}

__attribute__((always_inline)) inline void Store4(double* p, Double4 v) {
  std::memcpy(p, &v, sizeof(v));
}

// The weighted sum of one step, a·(s0 + s1) or its one- or two-weight forms, as AddTwo rounds it.
inline double StepTerm(double s0, double s1, double a, double b) {
  if (a == b) return a * (s0 + s1);
  if (b == 0.0) return a * s0;
  if (a == 0.0) return b * s1;
  return a * s0 + b * s1;
}

__attribute__((always_inline)) inline Double4 StepTerm4(Double4 s0, Double4 s1, double a,
                                                        double b) {
  if (a == b) return a * (s0 + s1);
  if (b == 0.0) return a * s0;
  if (a == 0.0) return b * s1;
  return a * s0 + b * s1;
}

// Both steps of a two-step filter whose first step is on the odd channel (haar, cdf53) on one
// split row (e: ne samples, o: no samples), in one pass: o[k] is final before e[k] needs it, and
// e[k + 1] is still unchanged when o[k] reads it. Each sample gets ApplyStep's operations, so the
// same bits as the two ApplyStep calls.
PVSIM_CLONES_AVX2 void LiftRowOddFirst(double a0, double b0, double a1, double b1, double* e,
                                       int ne, double* o, int no) {
  const int k_max = std::min(no, ne - 1);  // o[k] with both even neighbours inside
  int k = 0;
  if (k_max > 0) {
    o[0] += StepTerm(e[0], e[1], a0, b0);
    e[0] += (a1 + b1) * o[0];
    k = 1;
    Double4 previous = {o[0], o[0], o[0], o[0]};  // lane 3: o[k − 1]
    for (; k + 4 <= k_max; k += 4) {
      const Double4 ev = Load4(e + k);
      const Double4 ov = Load4(o + k) + StepTerm4(ev, Load4(e + k + 1), a0, b0);
      Store4(o + k, ov);
      const Double4 shifted = __builtin_shufflevector(previous, ov, 3, 4, 5, 6);
      Store4(e + k, ev + StepTerm4(shifted, ov, a1, b1));
      previous = ov;
    }
  }
  // The rest, sample by sample as in ApplyStep.
  for (; k < ne; ++k) {
    if (k < no) o[k] += k < k_max ? StepTerm(e[k], e[k + 1], a0, b0) : (a0 + b0) * e[ne - 1];
    if (k == 0) {
      e[0] += (a1 + b1) * o[0];
    } else if (k < std::min(ne, no)) {
      e[k] += StepTerm(o[k - 1], o[k], a1, b1);
    } else {
      e[k] += (a1 + b1) * o[no - 1];
    }
  }
}

// Two lifting steps on rows of `width` samples at once, the second after the first column by
// column, so that the second may read the first's target (t1's sources may be t0; t1 may be one of
// t0's sources): t0 += a0·s0 + b0·s1, then t1 += a1·u0 + b1·u1, each rounded as AddTwo.
PVSIM_CLONES_AVX2 void AddTwoTwice(double* t0, const double* s0, const double* s1, double a0,
                                   double b0, double* t1, const double* u0, const double* u1,
                                   double a1, double b1, int width) {
  int c = 0;
  for (; c + 4 <= width; c += 4) {
    Store4(t0 + c, Load4(t0 + c) + StepTerm4(Load4(s0 + c), Load4(s1 + c), a0, b0));
    Store4(t1 + c, Load4(t1 + c) + StepTerm4(Load4(u0 + c), Load4(u1 + c), a1, b1));
  }
  for (; c < width; ++c) {
    t0[c] += StepTerm(s0[c], s1[c], a0, b0);
    t1[c] += StepTerm(u0[c], u1[c], a1, b1);
  }
}

// Copies the first n samples of src into dst in the split layout (the approximation channel first:
// the even samples, or the odd ones when `approx_is_odd`), times `scale`.
PVSIM_CLONES_AVX2 void SplitCopy(const double* __restrict src, int n, bool approx_is_odd,
                                 double scale, double* __restrict dst) {
  const int n_even = (n + 1) / 2, n_odd = n / 2;
  double* __restrict even = dst + (approx_is_odd ? n_odd : 0);
  double* __restrict odd = dst + (approx_is_odd ? 0 : n_even);
  if (scale == 1.0) {
    for (int i = 0; i < n_odd; ++i) {
      even[i] = src[2 * i];
      odd[i] = src[2 * i + 1];
    }
    if (n_even > n_odd) even[n_even - 1] = src[n - 1];
  } else {
    for (int i = 0; i < n_odd; ++i) {
      even[i] = src[2 * i] * scale;
      odd[i] = src[2 * i + 1] * scale;
    }
    if (n_even > n_odd) even[n_even - 1] = src[n - 1] * scale;
  }
}

inline void Scale(double* x, Eigen::Index n, double factor) {
  if (factor == 1.0) return;
  for (Eigen::Index i = 0; i < n; ++i) x[i] *= factor;
}

}  // namespace

bool operator==(const Subband& a, const Subband& b) {
  return a.kind == b.kind && a.level == b.level;
}

std::vector<Subband> AllSubbands(int levels) {
  std::vector<Subband> all;
  if (levels < 1) return all;
  all.push_back({SubbandKind::kA, levels});
  for (int j = levels; j >= 1; --j) {
    for (const SubbandKind kind : {SubbandKind::kH, SubbandKind::kV, SubbandKind::kD}) {
      all.push_back({kind, j});
    }
  }
  return all;
}

std::string SubbandName(const Subband& subband) {
  return ToString(subband.kind) + std::to_string(subband.level);
}

LiftingTransform::LiftingTransform(int rows, int cols, int levels, LiftingFilter filter)
    : rows_(rows), cols_(cols), levels_(levels), filter_(filter) {
  PVSIM_THROW_UNLESS(levels >= 1 && levels <= 5, levels);
  switch (filter) {
    case LiftingFilter::kHaar:
      steps_ = {Step{true, -1.0, 0.0}, Step{false, 0.0, 0.5}};
      step_count_ = 2;
      break;
    case LiftingFilter::kCdf53:
      steps_ = {Step{true, -0.5, -0.5}, Step{false, 0.25, 0.25}};
      step_count_ = 2;
      break;
    case LiftingFilter::kCdf97:
      steps_ = {Step{true, kCdf97Alpha, kCdf97Alpha}, Step{false, kCdf97Beta, kCdf97Beta},
                Step{true, kCdf97Gamma, kCdf97Gamma}, Step{false, kCdf97Delta, kCdf97Delta}};
      step_count_ = 4;
      even_scale_ = 1.0 / kCdf97K;
      odd_scale_ = kCdf97K;
      break;
    case LiftingFilter::kThesis:
      // Eq. 3.13 with p = [1/4 1/4] (3.61): the even samples are predicted from their odd
      // neighbours, D' = I_e − P(I_o); eq. 3.14 with u = [1/2 1/2] (3.60): A' = I_o + U(D').
      // Approximation = odd.
      steps_ = {Step{false, -0.25, -0.25}, Step{true, 0.5, 0.5}};
      step_count_ = 2;
      approx_is_odd_ = true;
      break;
  }
  level_rows_.assign(levels + 1, rows);
  level_cols_.assign(levels + 1, cols);
  for (int j = 1; j <= levels; ++j) {
    PVSIM_THROW_UNLESS(level_rows_[j - 1] >= 2 && level_cols_[j - 1] >= 2, rows, cols, levels, j);
    level_rows_[j] = ApproxLength(level_rows_[j - 1]);
    level_cols_[j] = ApproxLength(level_cols_[j - 1]);
  }
  const std::size_t channel = static_cast<std::size_t>((rows + 1) / 2) * cols + cols;
  even_.assign(channel, 0.0);
  odd_.assign(channel, 0.0);
}

int LiftingTransform::ApproxLength(int n) const { return approx_is_odd_ ? n / 2 : (n + 1) / 2; }

void LiftingTransform::Forward(Eigen::Ref<Image> image) {
  PVSIM_THROW_UNLESS(image.rows() == rows_ && image.cols() == cols_, image.rows(), image.cols(),
                     rows_, cols_);
  Forward(image.data(), image.outerStride());
}

void LiftingTransform::Inverse(Eigen::Ref<Image> image) {
  PVSIM_THROW_UNLESS(image.rows() == rows_ && image.cols() == cols_, image.rows(), image.cols(),
                     rows_, cols_);
  Inverse(image.data(), image.outerStride());
}

void LiftingTransform::Forward(double* data, Eigen::Index row_stride) {
  for (int j = 1; j <= levels_; ++j) {
    ForwardRows(data, row_stride, level_rows_[j - 1], level_cols_[j - 1]);
    ForwardColumns(data, row_stride, level_rows_[j - 1], level_cols_[j - 1]);
  }
}

void LiftingTransform::Inverse(double* data, Eigen::Index row_stride) {
  for (int j = levels_; j >= 1; --j) {
    InverseColumns(data, row_stride, level_rows_[j - 1], level_cols_[j - 1]);
    InverseRows(data, row_stride, level_rows_[j - 1], level_cols_[j - 1]);
  }
}

int LiftingTransform::SplitPosition(int i, int n) const {
  const int na = ApproxLength(n);
  const bool in_approx = (i % 2 == 1) == approx_is_odd_;
  return in_approx ? i / 2 : na + i / 2;
}

void LiftingTransform::LiftSplitRow(double* row) const { LiftRow(row, cols_); }

void LiftingTransform::LiftRow(double* row, int n) const {
  const int ne = (n + 1) / 2, no = n / 2;
  double* e = row + (approx_is_odd_ ? no : 0);
  double* o = row + (approx_is_odd_ ? 0 : ne);
  if (step_count_ == 2 && steps_[0].on_odd && !steps_[1].on_odd) {
    LiftRowOddFirst(steps_[0].a, steps_[0].b, steps_[1].a, steps_[1].b, e, ne, o, no);
  } else {
    for (int s = 0; s < step_count_; ++s) {
      ApplyStep(steps_[s].on_odd, steps_[s].a, steps_[s].b, e, ne, o, no, 1, 1);
    }
  }
  Scale(e, ne, even_scale_);
  Scale(o, no, odd_scale_);
}

void LiftingTransform::AdvanceSplitColumns(double* data, Eigen::Index row_stride, int rows_ready,
                                           int* sweep_time) const {
  const int ne = (rows_ + 1) / 2, no = rows_ / 2;
  double* e = data + (approx_is_odd_ ? no : 0) * row_stride;
  double* o = data + (approx_is_odd_ ? 0 : ne) * row_stride;
  const int t_end = SweepEnd(ne, no);
  // Time t reads image rows up to 2t + 2 (its first step reads e[t + 1] or o[t]); the later steps
  // lag behind and read fewer.
  while (*sweep_time < t_end && (rows_ready >= rows_ || 2 * *sweep_time + 3 <= rows_ready)) {
    SweepTime(e, ne, o, no, cols_, row_stride, *sweep_time);
    ++*sweep_time;
  }
}

void LiftingTransform::FinishSplit(double* data, Eigen::Index row_stride) {
  const int ne = (rows_ + 1) / 2, no = rows_ / 2;
  double* e = data + (approx_is_odd_ ? no : 0) * row_stride;
  double* o = data + (approx_is_odd_ ? 0 : ne) * row_stride;
  if (even_scale_ != 1.0) {
    for (int k = 0; k < ne; ++k) Scale(e + k * row_stride, cols_, even_scale_);
  }
  if (odd_scale_ != 1.0) {
    for (int k = 0; k < no; ++k) Scale(o + k * row_stride, cols_, odd_scale_);
  }
  for (int j = 2; j <= levels_; ++j) {
    ForwardRows(data, row_stride, level_rows_[j - 1], level_cols_[j - 1]);
    ForwardColumns(data, row_stride, level_rows_[j - 1], level_cols_[j - 1]);
  }
}

void LiftingTransform::ForwardSplitColumns(double* data, Eigen::Index row_stride) {
  int sweep_time = 0;
  AdvanceSplitColumns(data, row_stride, rows_, &sweep_time);
  FinishSplit(data, row_stride);
}

void LiftingTransform::ForwardSplit(double* data, Eigen::Index row_stride) {
  for (int r = 0; r < rows_; ++r) LiftSplitRow(data + r * row_stride);
  ForwardSplitColumns(data, row_stride);
}

// All steps run in one sweep down the rows, so each row is read and written once while in cache
// rather than once per step. Step s handles sample k = t − lag(s) at time t. A step on the odd
// channel reads e[k], e[k+1], so it lags the previous step by one; a step on the even channel reads
// o[k−1], o[k] and may run at the same k. Within a time the steps run in order, so a step never
// reads a sample that a later step has already changed (the later step is at least one sample
// behind what the earlier one reads). Each sample sees the same operations in the same order as
// step-by-step lifting, hence the same bits.
int LiftingTransform::Lag(int s) const {
  int lag = 0;
  for (int i = 1; i <= s; ++i) lag += steps_[i].on_odd ? 1 : 0;
  return lag;
}

int LiftingTransform::SweepEnd(int ne, int no) const {
  int t_end = 0;
  for (int s = 0; s < step_count_; ++s) {
    t_end = std::max(t_end, (steps_[s].on_odd ? no : ne) + Lag(s));
  }
  return t_end;
}

void LiftingTransform::SweepTime(double* e, int ne, double* o, int no, int width,
                                 Eigen::Index spacing, int t) const {
  for (int s = 0; s < step_count_; ++s) {
    const int k = t - Lag(s);
    const Step& step = steps_[s];
    if (k < 0 || k >= (step.on_odd ? no : ne)) continue;
    if (step.on_odd) {
      AddTwo(o + k * spacing, e + k * spacing, e + std::min(k + 1, ne - 1) * spacing, step.a,
             step.b, width);
    } else {
      AddTwo(e + k * spacing, o + std::max(k - 1, 0) * spacing, o + std::min(k, no - 1) * spacing,
             step.a, step.b, width);
    }
  }
}

void LiftingTransform::LiftColumns(double* e, int ne, double* o, int no, int width,
                                   Eigen::Index spacing) const {
  const int t_end = SweepEnd(ne, no);
  for (int t = 0; t < t_end; ++t) SweepTime(e, ne, o, no, width, spacing, t);
  if (even_scale_ != 1.0) {
    for (int k = 0; k < ne; ++k) Scale(e + k * spacing, width, even_scale_);
  }
  if (odd_scale_ != 1.0) {
    for (int k = 0; k < no; ++k) Scale(o + k * spacing, width, odd_scale_);
  }
}

void LiftingTransform::ForwardRows(double* data, Eigen::Index stride, int rows, int cols) {
  const int ne = (cols + 1) / 2, no = cols / 2;
  double* e = even_.data();
  double* o = odd_.data();
  const double* approx = approx_is_odd_ ? o : e;
  const double* detail = approx_is_odd_ ? e : o;
  const int na = approx_is_odd_ ? no : ne;
  for (int r = 0; r < rows; ++r) {
    double* row = data + r * stride;
    for (int k = 0; k < no; ++k) {
      e[k] = row[2 * k];
      o[k] = row[2 * k + 1];
    }
    if (ne > no) e[ne - 1] = row[cols - 1];
    for (int s = 0; s < step_count_; ++s) {
      ApplyStep(steps_[s].on_odd, steps_[s].a, steps_[s].b, e, ne, o, no, 1, 1);
    }
    Scale(e, ne, even_scale_);
    Scale(o, no, odd_scale_);
    std::memcpy(row, approx, sizeof(double) * na);
    std::memcpy(row + na, detail, sizeof(double) * (cols - na));
  }
}

void LiftingTransform::InverseRows(double* data, Eigen::Index stride, int rows, int cols) {
  const int ne = (cols + 1) / 2, no = cols / 2;
  double* e = even_.data();
  double* o = odd_.data();
  double* approx = approx_is_odd_ ? o : e;
  double* detail = approx_is_odd_ ? e : o;
  const int na = approx_is_odd_ ? no : ne;
  for (int r = 0; r < rows; ++r) {
    double* row = data + r * stride;
    std::memcpy(approx, row, sizeof(double) * na);
    std::memcpy(detail, row + na, sizeof(double) * (cols - na));
    Scale(e, ne, 1.0 / even_scale_);
    Scale(o, no, 1.0 / odd_scale_);
    for (int s = step_count_ - 1; s >= 0; --s) {
      ApplyStep(steps_[s].on_odd, -steps_[s].a, -steps_[s].b, e, ne, o, no, 1, 1);
    }
    for (int k = 0; k < no; ++k) {
      row[2 * k] = e[k];
      row[2 * k + 1] = o[k];
    }
    if (ne > no) row[cols - 1] = e[ne - 1];
  }
}

void LiftingTransform::ForwardColumns(double* data, Eigen::Index stride, int rows, int cols) {
  const int ne = (rows + 1) / 2, no = rows / 2;
  const Eigen::Index w = cols;
  double* e = even_.data();
  double* o = odd_.data();
  for (int k = 0; k < ne; ++k) std::memcpy(e + k * w, data + (2 * k) * stride, sizeof(double) * w);
  for (int k = 0; k < no; ++k) {
    std::memcpy(o + k * w, data + (2 * k + 1) * stride, sizeof(double) * w);
  }
  LiftColumns(e, ne, o, no, cols, w);
  const double* approx = approx_is_odd_ ? o : e;
  const double* detail = approx_is_odd_ ? e : o;
  const int na = approx_is_odd_ ? no : ne;
  for (int k = 0; k < na; ++k) std::memcpy(data + k * stride, approx + k * w, sizeof(double) * w);
  for (int k = 0; k < rows - na; ++k) {
    std::memcpy(data + (na + k) * stride, detail + k * w, sizeof(double) * w);
  }
}

void LiftingTransform::InverseColumns(double* data, Eigen::Index stride, int rows, int cols) {
  const int ne = (rows + 1) / 2, no = rows / 2;
  const Eigen::Index w = cols;
  double* e = even_.data();
  double* o = odd_.data();
  double* approx = approx_is_odd_ ? o : e;
  double* detail = approx_is_odd_ ? e : o;
  const int na = approx_is_odd_ ? no : ne;
  for (int k = 0; k < na; ++k) std::memcpy(approx + k * w, data + k * stride, sizeof(double) * w);
  for (int k = 0; k < rows - na; ++k) {
    std::memcpy(detail + k * w, data + (na + k) * stride, sizeof(double) * w);
  }
  Scale(e, ne * w, 1.0 / even_scale_);
  Scale(o, no * w, 1.0 / odd_scale_);
  for (int s = step_count_ - 1; s >= 0; --s) {
    ApplyStep(steps_[s].on_odd, -steps_[s].a, -steps_[s].b, e, ne, o, no, cols, w);
  }
  for (int k = 0; k < ne; ++k) std::memcpy(data + (2 * k) * stride, e + k * w, sizeof(double) * w);
  for (int k = 0; k < no; ++k) {
    std::memcpy(data + (2 * k + 1) * stride, o + k * w, sizeof(double) * w);
  }
}

SubbandBlock LiftingTransform::Block(const Subband& subband) const {
  const int j = subband.level;
  PVSIM_THROW_UNLESS(j >= 1 && j <= levels_, j, levels_);
  PVSIM_THROW_UNLESS(subband.kind != SubbandKind::kA || j == levels_, j, levels_);
  const int r_in = level_rows_[j - 1], c_in = level_cols_[j - 1];
  const int r_a = level_rows_[j], c_a = level_cols_[j];
  switch (subband.kind) {
    case SubbandKind::kA:
      return {0, 0, r_a, c_a};
    case SubbandKind::kH:
      return {r_a, 0, r_in - r_a, c_a};
    case SubbandKind::kV:
      return {0, c_a, r_a, c_in - c_a};
    case SubbandKind::kD:
      return {r_a, c_a, r_in - r_a, c_in - c_a};
  }
  return {};
}

LiftingStream::LiftingStream(int rows, int cols, int levels, LiftingFilter filter, int planes)
    : transform_(rows, cols, levels, filter), planes_(planes) {
  PVSIM_THROW_UNLESS(planes >= 1, planes);
  int max_lag = 0;
  for (int s = 0; s < transform_.step_count_; ++s) {
    const int lag = transform_.Lag(s);
    max_lag = std::max(max_lag, lag);
    (transform_.steps_[s].on_odd ? last_odd_lag_ : last_even_lag_) = lag;
  }
  // Before image row r is written, every sweep time t with 2t + 3 <= r has run; the next time
  // reads no row below 2t − 2·max_lag − 1 >= r − 2·max_lag − 3, so a ring of 2·max_lag + 4 rows
  // never overwrites a row still needed.
  ring_rows_ = 2 * max_lag + 4;
  const auto& steps = transform_.steps_;
  // A power-of-two weight makes a·(s0 + s1) exact, so the FMA kernels give LiftingTransform's bits.
  const auto power_of_two = [](double a) {
    int exponent = 0;
    return std::fabs(std::frexp(a, &exponent)) == 0.5;
  };
  symmetric_odd_first_ = transform_.step_count_ == 2 && steps[0].on_odd && !steps[1].on_odd &&
                         steps[0].a == steps[0].b && steps[1].a == steps[1].b &&
                         power_of_two(steps[0].a) && power_of_two(steps[1].a) &&
                         transform_.even_scale_ == 1.0 && transform_.odd_scale_ == 1.0 &&
                         !transform_.approx_is_odd_;
  levels_.resize(levels);
  for (int j = 1; j <= levels; ++j) {
    Level& level = levels_[j - 1];
    level.rows = transform_.LevelRows(j);
    level.cols = transform_.LevelCols(j);
    level.ne = (level.rows + 1) / 2;
    level.no = level.rows / 2;
    level.t_end = transform_.SweepEnd(level.ne, level.no);
    // Each slot starts on a 64-byte line, so that the column steps' loads split no cache line.
    level.slot_stride = (static_cast<std::size_t>(planes) * level.cols + 7) / 8 * 8;
    level.ring.assign(static_cast<std::size_t>(ring_rows_) * level.slot_stride + 8, 0.0);
    const std::size_t misalignment = reinterpret_cast<std::uintptr_t>(level.ring.data()) % 64;
    level.first_slot = misalignment == 0 ? 0 : (64 - misalignment) / sizeof(double);
  }
}

void LiftingStream::LiftRow(double* row, int n) const {
  if (!fma_) {
    transform_.LiftRow(row, n);
    return;
  }
#if defined(__x86_64__) || defined(__i386__)
  const double a0 = transform_.steps_[0].a, a1 = transform_.steps_[1].a;
  if (avx512_) {
    kernels::avx512::LiftRowSymmetricOddFirst(a0, a1, row, (n + 1) / 2, row + (n + 1) / 2, n / 2);
  } else {
    kernels::avx2::LiftRowSymmetricOddFirst(a0, a1, row, (n + 1) / 2, row + (n + 1) / 2, n / 2);
  }
#endif
}

void LiftingStream::Begin() {
#if defined(__x86_64__) || defined(__i386__)
  fma_ = symmetric_odd_first_ && simd::ActiveLevel() != simd::Level::kBaseline;
  avx512_ = fma_ && simd::ActiveLevel() == simd::Level::kAvx512;
#endif
  for (Level& level : levels_) {
    level.rows_ready = 0;
    level.sweep_time = 0;
  }
}

double* LiftingStream::Slot(Level& level, int image_row) const {
  return level.ring.data() + level.first_slot +
         static_cast<std::size_t>(image_row % ring_rows_) * level.slot_stride;
}

double* LiftingStream::InputRow() {
  Level& level = levels_[0];
  PVSIM_THROW_UNLESS(level.rows_ready < level.rows, level.rows_ready, level.rows);
  return Slot(level, level.rows_ready);
}

void LiftingStream::PushRow(LiftingRowSink* sink) {
  PVSIM_THROW_UNLESS(levels_[0].rows_ready < levels_[0].rows, levels_[0].rows_ready);
  Take(1, sink);
}

void LiftingStream::Take(int j, LiftingRowSink* sink) {
  Level& level = levels_[j - 1];
  double* row = Slot(level, level.rows_ready);
  for (int p = 0; p < planes_; ++p) LiftRow(row + p * level.cols, level.cols);
  ++level.rows_ready;
  Advance(j, sink);
}

void LiftingStream::Advance(int j, LiftingRowSink* sink) {
  Level& level = levels_[j - 1];
  const int ne = level.ne, no = level.no;
  const int width = planes_ * level.cols;
  const bool approx_is_odd = transform_.approx_is_odd_;
  while (level.sweep_time < level.t_end &&
         (level.rows_ready >= level.rows || 2 * level.sweep_time + 3 <= level.rows_ready)) {
    const int t = level.sweep_time;
    // SweepTime of LiftingTransform, with even sample k at image row 2k and odd sample k at 2k + 1;
    // with two steps both active, in one pass over the row (AddTwoTwice).
    double* targets[4];
    const double* first[4];
    const double* second[4];
    int active = 0;
    int step_of[4];
    for (int s = 0; s < transform_.step_count_; ++s) {
      const LiftingTransform::Step& step = transform_.steps_[s];
      const int k = t - transform_.Lag(s);
      if (k < 0 || k >= (step.on_odd ? no : ne)) continue;
      if (step.on_odd) {
        targets[active] = Slot(level, 2 * k + 1);
        first[active] = Slot(level, 2 * k);
        second[active] = Slot(level, 2 * std::min(k + 1, ne - 1));
      } else {
        targets[active] = Slot(level, 2 * k);
        first[active] = Slot(level, 2 * std::max(k - 1, 0) + 1);
        second[active] = Slot(level, 2 * std::min(k, no - 1) + 1);
      }
      step_of[active++] = s;
    }
    int i = 0;
    if (active == 2 && transform_.step_count_ == 2) {
      const LiftingTransform::Step& s0 = transform_.steps_[step_of[0]];
      const LiftingTransform::Step& s1 = transform_.steps_[step_of[1]];
      if (fma_) {
#if defined(__x86_64__) || defined(__i386__)
        if (avx512_) {
          kernels::avx512::LiftColumnsSymmetricTwice(targets[0], first[0], second[0], s0.a,
                                                     targets[1], first[1], second[1], s1.a, width);
        } else {
          kernels::avx2::LiftColumnsSymmetricTwice(targets[0], first[0], second[0], s0.a,
                                                   targets[1], first[1], second[1], s1.a, width);
        }
#endif
      } else {
        AddTwoTwice(targets[0], first[0], second[0], s0.a, s0.b, targets[1], first[1], second[1],
                    s1.a, s1.b, width);
      }
      i = 2;
    }
    for (; i < active; ++i) {
      const LiftingTransform::Step& step = transform_.steps_[step_of[i]];
      AddTwo(targets[i], first[i], second[i], step.a, step.b, width);
    }
    ++level.sweep_time;
    // The samples whose last step has just run.
    for (int channel = 0; channel < 2; ++channel) {
      const bool odd = channel == 1;
      const int k = t - (odd ? last_odd_lag_ : last_even_lag_);
      if (k < 0 || k >= (odd ? no : ne)) continue;
      const bool detail = odd != approx_is_odd;
      const double scale = odd ? transform_.odd_scale_ : transform_.even_scale_;
      const double* row = Slot(level, odd ? 2 * k + 1 : 2 * k);
      sink->OnRow(j, detail, k, row, level.cols, scale);
      if (detail || j == static_cast<int>(levels_.size())) continue;
      // The approximation row (its first LevelCols(j + 1) columns, scaled) is the next level's
      // image row k, written in that level's split layout.
      Level& next = levels_[j];
      double* in = Slot(next, next.rows_ready);
      for (int p = 0; p < planes_; ++p) {
        SplitCopy(row + p * level.cols, next.cols, approx_is_odd, scale, in + p * next.cols);
      }
      Take(j + 1, sink);
    }
  }
}

}  // namespace pvsim::vision
