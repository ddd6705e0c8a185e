// Two-lane double vectors (GCC/Clang vector extensions) for the hot loops; lowered to SSE2 on
// x86-64.
#pragma once

#include <cstring>

namespace pvsim::vision::simd {

/// Two doubles; the compiler maps it to one SSE2 register on x86-64 and to NEON or scalars
/// elsewhere.
typedef double Double2 __attribute__((vector_size(16)));

/// Loads two consecutive doubles from any address.
inline Double2 Load(const double* p) {
  Double2 v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}

/// Stores two doubles to any address.
inline void Store(double* p, Double2 v) { std::memcpy(p, &v, sizeof(v)); }

/// Both lanes set to x.
inline Double2 Splat(double x) { return Double2{x, x}; }

/// The two lanes swapped.
inline Double2 Swap(Double2 v) { return __builtin_shufflevector(v, v, 1, 0); }

}  // namespace pvsim::vision::simd
