// The vision kernels that run at more than one vector width, written once over the width's
// operations. kernels_avx2.cc and kernels_avx512.cc include this file after their `#pragma GCC
// target`, each with its own `Ops`, so every instance is compiled for its width and stays inside
// that file (an anonymous namespace): nothing here includes a header.
//
// An `Ops` gives:
//   Vector, kLanes                  the register type and its doubles
//   kMaskedTail                     true: a row's last partial step runs masked (LoadTail,
//                                   StoreTail, TailMask); false: its last n mod kLanes elements
//                                   run through the scalar loop
//   Load, Store, Splat, Zero, Add, Mul
//   MulAdd(a, b, c) = a·b + c, NegMulAdd(a, b, c) = c − a·b, MulSub(a, b, c) = a·b − c, each
//   rounded once (FMA)
//   Sum(v)                          the lanes' sum in the width's fixed order
//   ShiftIn(previous, current)      (previous[kLanes − 1], current[0], …, current[kLanes − 2])
// Results depend on the width only through the order Sum adds the lanes and through which
// elements a tail adds in a lane or in the scalar loop; every other operation is element-wise, so
// a pixel's L_I row and a lifting step give the same bits at every width.
//
// The including file must have included vision/kernels.h first (Eigen::Index).

namespace pvsim::vision::kernels::wide {
namespace {

// Index of H(j, k), j ≤ k, in the row-by-row upper triangle.
constexpr int Upper(int j, int k) { return j * 6 - j * (j - 1) / 2 + (k - j); }

// One step of kLanes elements at p, of which `left` (≥ 1) are inside the row: masked when the
// width masks its tail, else whole (the caller keeps partial steps for the scalar loop). Each load
// checks for a whole step, which the compiler takes out of the loop.
template <class Ops>
inline typename Ops::Vector LoadStep(const double* p, int left) {
  if constexpr (Ops::kMaskedTail) {
    return Ops::LoadTail(Ops::TailMask(left), p);
  } else {
    return Ops::Load(p);
  }
}

template <class Ops>
inline void StoreStep(double* p, int left, typename Ops::Vector v) {
  if constexpr (Ops::kMaskedTail) {
    Ops::StoreTail(p, Ops::TailMask(left), v);
  } else {
    Ops::Store(p, v);
  }
}

// The elements [0, returned) that the vector loop covers: all of them when the tail is masked,
// else the whole steps.
template <class Ops>
inline int VectorEnd(int n) {
  return Ops::kMaskedTail ? n : n - n % Ops::kLanes;
}

// The six L_I columns of kLanes pixels (docs/method.md#features), shared by the row-major and
// planar writers so that both give the same bits.
template <class Ops>
struct Rows {
  typename Ops::Vector l[6];
};

template <class Ops>
inline Rows<Ops> BuildRows(typename Ops::Vector Ix, typename Ops::Vector Iy, typename Ops::Vector x,
                           typename Ops::Vector c, typename Ops::Vector y,
                           typename Ops::Vector neg_Y) {
  const typename Ops::Vector xy = Ops::Mul(x, y);
  Rows<Ops> r;
  r.l[0] = Ops::Mul(Ix, c);
  r.l[1] = Ops::Mul(Iy, c);
  r.l[2] = Ops::NegMulAdd(Ops::MulAdd(x, Ix, Ops::Mul(y, Iy)), c, Ops::Zero());
  r.l[3] = Ops::NegMulAdd(xy, Ix, Ops::Mul(neg_Y, Iy));
  r.l[4] = Ops::MulAdd(Ops::MulAdd(x, x, Ops::Splat(1.0)), Ix, Ops::Mul(xy, Iy));
  r.l[5] = Ops::MulSub(x, Iy, Ops::Mul(y, Ix));
  return r;
}

// The scalar form of BuildRows for the elements of a tail, with the same roundings.
inline void BuildRow1(double Ix, double Iy, double x, double c, double y, double neg_Y, double* l) {
  const double xy = x * y;
  l[0] = Ix * c;
  l[1] = Iy * c;
  l[2] = -(__builtin_fma(x, Ix, y * Iy) * c);
  l[3] = __builtin_fma(-xy, Ix, neg_Y * Iy);
  l[4] = __builtin_fma(__builtin_fma(x, x, 1.0), Ix, xy * Iy);
  l[5] = __builtin_fma(x, Iy, -(y * Ix));
}

// The loads and stores of a whole step.
template <class Ops>
struct WholeLanes {
  typename Ops::Vector Load(const double* p) const { return Ops::Load(p); }
  void Store(double* p, typename Ops::Vector v) const { Ops::Store(p, v); }
};

// The loads and stores of a row's last, partial step (the lanes outside load as zeros and are not
// stored).
template <class Ops>
struct MaskedLanes {
  typename Ops::Mask mask;
  typename Ops::Vector Load(const double* p) const { return Ops::LoadTail(mask, p); }
  void Store(double* p, typename Ops::Vector v) const { Ops::StoreTail(p, mask, v); }
};

// The L_I rows of the kLanes pixels from i, through `lanes`' loads and stores.
template <class Ops, class Lanes>
inline void PlanarRowsStep(const Lanes& lanes, int i, const double* ix, const double* iy,
                           const double* x, const double* inverse_depth, typename Ops::Vector cv,
                           typename Ops::Vector yv, typename Ops::Vector neg_Y, double* out,
                           Eigen::Index plane) {
  const typename Ops::Vector ci = inverse_depth != nullptr ? lanes.Load(inverse_depth + i) : cv;
  const Rows<Ops> r =
      BuildRows<Ops>(lanes.Load(ix + i), lanes.Load(iy + i), lanes.Load(x + i), ci, yv, neg_Y);
  for (int k = 0; k < 6; ++k) lanes.Store(out + k * plane + i, r.l[k]);
}

template <class Ops>
void LuminanceRowsPlanar(const double* ix, const double* iy, const double* x,
                         const double* inverse_depth, double c, double y, int n, double* out,
                         Eigen::Index plane) {
  using Vector = typename Ops::Vector;
  const Vector yv = Ops::Splat(y), neg_Y = Ops::Splat(-(1.0 + y * y));
  const Vector cv = Ops::Splat(c);
  int i = 0;
  for (; i + Ops::kLanes <= n; i += Ops::kLanes) {
    PlanarRowsStep<Ops>(WholeLanes<Ops>{}, i, ix, iy, x, inverse_depth, cv, yv, neg_Y, out, plane);
  }
  if constexpr (Ops::kMaskedTail) {
    if (i < n) {
      const MaskedLanes<Ops> last{Ops::TailMask(n - i)};
      PlanarRowsStep<Ops>(last, i, ix, iy, x, inverse_depth, cv, yv, neg_Y, out, plane);
      i = n;
    }
  }
  for (; i < n; ++i) {
    double l[6];
    BuildRow1(ix[i], iy[i], x[i], inverse_depth != nullptr ? inverse_depth[i] : c, y,
              -(1.0 + y * y), l);
    for (int k = 0; k < 6; ++k) out[k * plane + i] = l[k];
  }
}

// Sums of rows j ∈ [J0, J1) of H and g over the plane rows [0, end), kLanes at a time; a masked
// last step loads its outside lanes as zeros, which add nothing. Passes over a few rows each keep
// the accumulators within the width's registers.
template <class Ops, int J0, int J1>
void AccumulatePass(const double* column0, Eigen::Index plane, const double* e, int end, double* H,
                    double* g) {
  using Vector = typename Ops::Vector;
  Vector acc[21];
  Vector acc_g[6];
#pragma GCC unroll 21
  for (int k = 0; k < 21; ++k) acc[k] = Ops::Zero();
#pragma GCC unroll 6
  for (int k = 0; k < 6; ++k) acc_g[k] = Ops::Zero();
  for (int i = 0; i < end; i += Ops::kLanes) {
    const int left = end - i;
    Vector col[6];
#pragma GCC unroll 6
    for (int k = J0; k < 6; ++k) col[k] = LoadStep<Ops>(column0 + k * plane + i, left);
    const Vector ev = LoadStep<Ops>(e + i, left);
#pragma GCC unroll 6
    for (int j = J0; j < J1; ++j) {
#pragma GCC unroll 6
      for (int k = j; k < 6; ++k) acc[Upper(j, k)] = Ops::MulAdd(col[j], col[k], acc[Upper(j, k)]);
      acc_g[j] = Ops::MulAdd(col[j], ev, acc_g[j]);
    }
  }
#pragma GCC unroll 6
  for (int j = J0; j < J1; ++j) {
#pragma GCC unroll 6
    for (int k = j; k < 6; ++k) H[Upper(j, k)] += Ops::Sum(acc[Upper(j, k)]);
    g[j] += Ops::Sum(acc_g[j]);
  }
}

// The passes [J0, J1), [J1, next), … up to row 6.
template <class Ops, int J0, int J1, int... Rest>
void AccumulatePasses(const double* column0, Eigen::Index plane, const double* e, int end,
                      double* H, double* g) {
  AccumulatePass<Ops, J0, J1>(column0, plane, e, end, H, g);
  if constexpr (sizeof...(Rest) > 0)
    AccumulatePasses<Ops, J1, Rest...>(column0, plane, e, end, H, g);
}

// AccumulatePlanes in passes split at Bounds (0, …, 6); a scalar tail adds its rows after them.
template <class Ops, int... Bounds>
void AccumulatePlanes(const double* column0, Eigen::Index plane, const double* e, int n, double* H,
                      double* g) {
  const int end = VectorEnd<Ops>(n);
  AccumulatePasses<Ops, Bounds...>(column0, plane, e, end, H, g);
  for (int i = end; i < n; ++i) {
    double l[6];
    for (int k = 0; k < 6; ++k) l[k] = column0[k * plane + i];
    for (int j = 0; j < 6; ++j) {
      for (int k = j; k < 6; ++k) H[Upper(j, k)] += l[j] * l[k];
      g[j] += l[j] * e[i];
    }
  }
}

template <class Ops>
void LiftRowSymmetricOddFirst(double a0, double a1, double* e, int ne, double* o, int no) {
  using Vector = typename Ops::Vector;
  const int k_max = no < ne - 1 ? no : ne - 1;  // o[k] with both even neighbours inside
  const double a1_twice = a1 + a1;
  int k = 0;
  if (k_max > 0) {
    o[0] = __builtin_fma(a0, e[0] + e[1], o[0]);
    e[0] = __builtin_fma(a1_twice, o[0], e[0]);
    k = 1;
    const Vector A0 = Ops::Splat(a0), A1 = Ops::Splat(a1);
    Vector previous = Ops::Splat(o[0]);  // last lane: o[k − 1]
    for (; k + Ops::kLanes <= k_max; k += Ops::kLanes) {
      const Vector ev = Ops::Load(e + k);
      const Vector ov = Ops::MulAdd(A0, Ops::Add(ev, Ops::Load(e + k + 1)), Ops::Load(o + k));
      Ops::Store(o + k, ov);
      // (o[k − 1], o[k], …) from the previous vector's last lane and this one.
      Ops::Store(e + k, Ops::MulAdd(A1, Ops::Add(Ops::ShiftIn(previous, ov), ov), ev));
      previous = ov;
    }
  }
  for (; k < ne; ++k) {
    if (k < no) {
      o[k] = k < k_max ? __builtin_fma(a0, e[k] + e[k + 1], o[k])
                       : __builtin_fma(a0 + a0, e[ne - 1], o[k]);
    }
    if (k == 0) {
      e[0] = __builtin_fma(a1_twice, o[0], e[0]);
    } else if (k < ne && k < no) {
      e[k] = __builtin_fma(a1, o[k - 1] + o[k], e[k]);
    } else {
      e[k] = __builtin_fma(a1_twice, o[no - 1], e[k]);
    }
  }
}

// Whole steps only (a scalar tail at every width): t1's sources may be t0, and a masked store does
// not forward to the load that follows it.
template <class Ops>
void LiftColumnsSymmetricTwice(double* t0, const double* s0, const double* s1, double a0,
                               double* t1, const double* u0, const double* u1, double a1,
                               int width) {
  using Vector = typename Ops::Vector;
  const Vector A0 = Ops::Splat(a0), A1 = Ops::Splat(a1);
  int c = 0;
  for (; c + Ops::kLanes <= width; c += Ops::kLanes) {
    Ops::Store(t0 + c,
               Ops::MulAdd(A0, Ops::Add(Ops::Load(s0 + c), Ops::Load(s1 + c)), Ops::Load(t0 + c)));
    Ops::Store(t1 + c,
               Ops::MulAdd(A1, Ops::Add(Ops::Load(u0 + c), Ops::Load(u1 + c)), Ops::Load(t1 + c)));
  }
  for (; c < width; ++c) {
    t0[c] = __builtin_fma(a0, s0[c] + s1[c], t0[c]);
    t1[c] = __builtin_fma(a1, u0[c] + u1[c], t1[c]);
  }
}

}  // namespace
}  // namespace pvsim::vision::kernels::wide
