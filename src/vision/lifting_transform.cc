// Lifting steps of each filter and the separable multi-level transform with symmetric extension.
#include "vision/lifting_transform.h"

#include <algorithm>
#include <cstring>

#include "core/errors.h"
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

inline void Scale(double* x, Eigen::Index n, double factor) {
  if (factor == 1.0) return;
  for (Eigen::Index i = 0; i < n; ++i) x[i] *= factor;
}

}  // namespace

bool ParseLiftingFilter(const std::string& name, LiftingFilter* filter) {
  if (name == "haar") {
    *filter = LiftingFilter::kHaar;
  } else if (name == "cdf53") {
    *filter = LiftingFilter::kCdf53;
  } else if (name == "cdf97") {
    *filter = LiftingFilter::kCdf97;
  } else if (name == "thesis") {
    *filter = LiftingFilter::kThesis;
  } else {
    return false;
  }
  return true;
}

const char* LiftingFilterName(LiftingFilter filter) {
  switch (filter) {
    case LiftingFilter::kHaar:
      return "haar";
    case LiftingFilter::kCdf53:
      return "cdf53";
    case LiftingFilter::kCdf97:
      return "cdf97";
    case LiftingFilter::kThesis:
      return "thesis";
  }
  return "unknown";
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

void LiftingTransform::LiftSplitRow(double* row) const {
  const int ne = (cols_ + 1) / 2, no = cols_ / 2;
  double* e = row + (approx_is_odd_ ? no : 0);
  double* o = row + (approx_is_odd_ ? 0 : ne);
  for (int s = 0; s < step_count_; ++s) {
    ApplyStep(steps_[s].on_odd, steps_[s].a, steps_[s].b, e, ne, o, no, 1, 1);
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

}  // namespace pvsim::vision
