// Two-lane double vectors (GCC/Clang vector extensions) for the hot loops, and the choice of the
// instruction set the vision kernels run with (baseline, AVX2 + FMA or AVX-512F, picked once at run
// time).
#pragma once

#include <cstring>

/// Compiles a function of plain element-wise loops twice, for AVX2 and for the baseline, with the
/// loader picking one by CPU (GCC/Clang ifunc). Element-wise IEEE operations give the same bits in
/// either clone, so results do not depend on the choice.
#if defined(__x86_64__) && defined(__linux__)
#define PVSIM_CLONES_AVX2 __attribute__((target_clones("avx2", "default")))
#else
#define PVSIM_CLONES_AVX2
#endif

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

/// The instruction sets the vision kernels are written for. The build targets the x86-64 baseline
/// (SSE2); the AVX2 + FMA kernels are compiled with function target attributes and chosen at run
/// time when the CPU has both (and the AVX-512F ones when it has that too), so results are
/// deterministic on a given machine but may differ in the last bits between machines of different
/// levels (FMA rounds once; wider registers sum in another order).
enum class Level {
  kBaseline,  ///< portable C++ (SSE2 on x86-64)
  kAvx2,      ///< AVX2 + FMA, 4 doubles per register
  kAvx512,    ///< kAvx2, plus AVX-512F (8 doubles per register) for the plane sums of H and g, the
              ///< planar L_I rows and the cdf53 stream lifting
};

/// The best level this CPU supports.
Level DetectedLevel();

/// The level the kernels use: DetectedLevel() unless ForceLevel was called.
Level ActiveLevel();

/// Makes the kernels use `level` (clamped to DetectedLevel()); for tests that compare the paths.
/// Not thread-safe with respect to features computing at the same time.
void ForceLevel(Level level);

/// Returns to DetectedLevel().
void ResetLevel();

/// The name of a level: "baseline", "avx2" or "avx512".
const char* LevelName(Level level);

}  // namespace pvsim::vision::simd
